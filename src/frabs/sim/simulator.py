"""Run a scenario on the simulated car: ``simulate(scenario, plant, ...) -> SimResult``.

The work happens in one compiled loop (:mod:`frabs.sim.loop`) at a fixed
step of 1 ms: road, driver, actuators, sensors, the controller hook, the
vehicle step, braking events and the telemetry log at the scenario's rate.
The plant (:class:`frabs.vehicle.plant.Plant`) is what the loop integrates;
the controller carries its own knowledge of the car
(:mod:`frabs.sim.controllers`).
"""

from __future__ import annotations

import functools
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from frabs.driver import PidGains, program_arrays
from frabs.errors import FrabsError
from frabs.scenarios import Scenario
from frabs.sim import loop as _loop
from frabs.sim.hooks import Controller, HookRecord
from frabs.sim.loop import (
    MAX_EVENTS,
    EventField,
    LoopOptions,
    LoopState,
    Outputs,
    Program,
    Road,
    RunState,
    Scene,
    SummaryField,
    Table,
    ring_size,
)
from frabs.vehicle.dynamics import initial_state
from frabs.vehicle.params import sensor_array
from frabs.vehicle.plant import Plant
from frabs.vehicle.sensors import rng_state

#: Default integration step [s]; see :func:`frabs.vehicle.dynamics.step` for the scheme.
DEFAULT_DT = 1e-3
#: Speed above which slip statistics count [m/s]: 15 km/h, under which brake
#: regulations (UN ECE R13-H, Annex 6) tolerate wheel lock.
LOCK_SPEED = 15.0 / 3.6
#: A braking event ends (the car is at standstill) below this speed [m/s].
STANDSTILL_SPEED = 0.01
#: Columns of the telemetry frame that hold integers (flags, indices).
INTEGER_COLUMNS = ("ABS_FRONT_ON_OFF", "ABS_REAR_ON_OFF", "abs_beta", "selected")


@dataclass(frozen=True)
class BrakingEvent:
    """One braking event: from the pedal passing the scenario's threshold to standstill
    (or to the pedal's release)."""

    start_s: float  # [s] time of brake onset
    v0: float  # [m/s] true speed at onset
    distance_m: float  # [m] path length from onset to the end
    duration_s: float  # [s]
    max_slip: float  # [-] largest braking slip (-kappa) above 15 km/h
    wheel_lock: bool  # a braking slip passed 0.95 above 15 km/h
    stopped: bool  # ended at standstill (else by pedal release)
    start_x: float  # [m] road position at onset

    def as_dict(self) -> dict:
        """The fields the command line reports."""
        return {
            "start_s": self.start_s,
            "v0": self.v0,
            "distance_m": self.distance_m,
            "max_slip": self.max_slip,
            "wheel_lock": self.wheel_lock,
            "stopped": self.stopped,
        }


@dataclass
class SimResult:
    """What a run produced: telemetry, braking events and summary figures.

    ``log`` is the loop's raw log (a row per sample, :data:`frabs.sim.loop.LOG_COLUMNS`);
    :attr:`telemetry` is that log as a frame, built when first read, and :attr:`columns`
    its columns as arrays, for callers that need a few columns and not the frame (a
    campaign's row).
    """

    scenario: Scenario
    log: np.ndarray = field(repr=False)
    events: list[BrakingEvent]
    max_slip: float  # [-] largest braking slip (-kappa, any wheel) above 15 km/h
    wheel_lock: bool  # any braking slip passed 0.95 above 15 km/h
    longest_lock_s: float  # [s] longest continuous lock above 15 km/h (R13-H allows <= 0.1)
    duration_s: float  # [s] simulated time
    wall_s: float  # [s] wall time of the compiled loop alone
    final_state: np.ndarray = field(repr=False)
    seed: int = 0
    hook_record: np.ndarray | None = field(default=None, repr=False)

    def hook_frame(self) -> pd.DataFrame:
        """The controller hook's record (``simulate(record_hook=True)``), one row per 1 ms
        step: the readings, the true friction, the request, the commands and the flags."""
        if self.hook_record is None:
            raise FrabsError("this run did not record its controller hook (record_hook=True)")
        return pd.DataFrame(self.hook_record, columns=hook_columns())

    @functools.cached_property
    def telemetry(self) -> pd.DataFrame:
        """The log as a frame, in telemetry names (``frabs.telemetry``), flags as integers."""
        frame = pd.DataFrame(self.log, columns=list(_loop.LOG_COLUMNS))
        for flag in INTEGER_COLUMNS:
            frame[flag] = frame[flag].astype(np.int64)
        return frame

    @functools.cached_property
    def columns(self) -> dict[str, np.ndarray]:
        """Each column of the log as an array (views of :attr:`log`; the flags' integer
        values as floats)."""
        return {name: self.log[:, j] for j, name in enumerate(_loop.LOG_COLUMNS)}

    @property
    def samples(self) -> int:
        """Telemetry rows."""
        return self.log.shape[0]

    @property
    def braking_distance_m(self) -> float | None:
        """Sum of the event distances [m]; ``None`` without a braking event."""
        if not self.events:
            return None
        return float(sum(e.distance_m for e in self.events))

    @property
    def speed_tracking_rmse(self) -> float | None:
        """RMS error [m/s] of the true speed against the driver's target where the PID
        tracks it; ``None`` if the scenario never tracks a speed."""
        tel = self.telemetry
        tracked = tel["target_speed"].notna()
        if not tracked.any():
            return None
        error = tel.loc[tracked, "target_speed"] - tel.loc[tracked, "vx"]
        return float(np.sqrt(np.mean(error.to_numpy() ** 2)))

    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall time of the loop."""
        return self.duration_s / self.wall_s if self.wall_s > 0 else math.inf


def simulate(
    scenario: Scenario,
    plant: Plant | None = None,
    *,
    controller: Controller | None = None,
    gains: PidGains | None = None,
    seed: int = 0,
    dt: float = DEFAULT_DT,
    progress: Callable[[float, float], None] | None = None,
    record_hook: bool = False,
) -> SimResult:
    """Simulate ``scenario`` on the car ``plant`` and return telemetry and events.

    Parameters
    ----------
    scenario
        A resolved scenario (``frabs.scenarios.load``).
    plant
        The simulated car: vehicle, tire and sensors (default: the documented car).
    controller
        What runs in the loop's controller hook (:func:`frabs.sim.controllers.make_controller`).
        Default: the ABS the scenario names, calibrated for ``plant``'s own description
        (``off`` leaves the brake torque following the pedal; ``adaptive`` needs an
        explicit controller built with its road models).
    gains
        The driver's PID gain schedule.
    seed
        Seed of the sensor noise; the physics does not depend on it.
    dt
        Integration step [s]; the log rate must divide 1/dt, and a controller must have
        been packed for it.
    progress
        Called as ``progress(simulated_s, total_s)`` about ten times a second
        while the loop runs (in a thread: the compiled loop releases the GIL).
    record_hook
        Record every step's controller inputs and outputs (:meth:`SimResult.hook_frame`).
    """
    plant = plant or Plant()
    _check_step(dt)
    if controller is None and scenario.abs != "off":
        from frabs.abs.knowledge import ControllerKnowledge
        from frabs.sim.controllers import abs_mode_of, make_controller

        knowledge = ControllerKnowledge.nominal(plant, dt=dt)
        controller = make_controller(abs_mode_of(scenario), knowledge)
    controller = controller or Controller(dt=dt)
    if abs(controller.dt - dt) > 1e-12:
        raise FrabsError(
            f"controller '{controller.label}' was built for a {controller.dt:g} s step, "
            f"the loop runs at {dt:g} s"
        )
    arrays = LoopArrays.build(
        scenario, plant, controller.kind, gains=gains, seed=seed, dt=dt, record_hook=record_hook
    )
    args = (arrays.scene, arrays.run_state, controller.hook(), arrays.out)
    _ensure_compiled(args)
    start = time.perf_counter()
    if progress is None:
        rows = _loop.run(*args)
    else:
        rows = _run_watched(args, arrays.out.summary, arrays.n_steps * dt, dt, progress)
    wall = time.perf_counter() - start
    return arrays.result(scenario, rows, wall, seed, record_hook=record_hook)


@dataclass
class LoopArrays:
    """The records of one run of the compiled loop (:mod:`frabs.sim.loop`): what it is
    given (:class:`~frabs.sim.loop.Scene`: the plant's and the scenario's arrays, the
    options), what moves (:class:`~frabs.sim.loop.RunState`) and what it writes
    (:class:`~frabs.sim.loop.Outputs`). Built by :meth:`build`; :func:`simulate` hands them
    to :func:`frabs.sim.loop.run`, :class:`frabs.sim.stepper.PlantStepper` steps them."""

    scene: Scene
    run_state: RunState
    out: Outputs
    dt: float
    n_steps: int

    @property
    def state(self) -> np.void:
        """The run's :data:`~frabs.sim.loop.LoopState` record (its fields are views)."""
        return self.run_state.state[0]

    @property
    def x(self) -> np.ndarray:
        """The car's 23 states, advanced in place (a view)."""
        return self.run_state.state["x"][0]

    @classmethod
    def build(
        cls,
        scenario: Scenario,
        plant: Plant,
        kind: int,
        *,
        gains: PidGains | None = None,
        seed: int = 0,
        dt: float = DEFAULT_DT,
        record_hook: bool = False,
    ) -> LoopArrays:
        """The records of ``scenario`` on ``plant`` with a controller of kind ``kind``
        (:mod:`frabs.sim.hooks`); the checks of :func:`simulate`'s step and log rate."""
        sensors = plant.sensors
        if not scenario.sensors:
            from dataclasses import replace

            sensors = replace(sensors, enabled=0.0)
        _check_step(dt)
        gains = gains or PidGains()
        log_every = round(1.0 / (scenario.log_rate_hz * dt))
        if log_every < 1 or abs(log_every * dt * scenario.log_rate_hz - 1.0) > 1e-9:
            raise FrabsError(
                f"log rate {scenario.log_rate_hz:g} Hz is not a whole divisor of the "
                f"{1.0 / dt:g} Hz loop"
            )
        n_steps = round(scenario.duration_s / dt)
        vp = plant.vehicle_array()
        steer = np.array(scenario.steer, dtype=np.float64)
        options = np.zeros(1, dtype=LoopOptions)
        opt = options[0]
        opt["dt"] = dt
        opt["n_steps"] = n_steps
        opt["log_every"] = log_every
        opt["driver_every"] = max(1, round(gains.period / dt))
        opt["stop_on_standstill"] = scenario.stop_on_standstill
        opt["hold_time"] = scenario.hold_s
        opt["event_pedal"] = scenario.event_pedal
        opt["lock_speed"] = LOCK_SPEED
        opt["standstill_speed"] = STANDSTILL_SPEED
        opt["brake_delay_steps"] = round(plant.vehicle.brake_delay / dt)
        opt["controller"] = kind
        opt["keep_lane"] = scenario.keep_lane
        scene = Scene(
            vp=vp,
            tp=plant.tire_array(),
            sp=sensor_array(sensors),
            road=Road(scenario.friction_x, scenario.friction_left, scenario.friction_right),
            slope=Table(scenario.slope_x, scenario.slope_theta),
            program=Program(*program_arrays(scenario.program)),
            steer=Table(np.ascontiguousarray(steer[:, 0]), np.ascontiguousarray(steer[:, 1])),
            gains=gains.table(),
            options=options,
        )
        state = np.zeros(1, dtype=LoopState)
        state["x"][0] = initial_state(vp, scenario.initial_speed, float(scenario.slope_theta[0]))
        run_state = RunState(
            state=state,
            ring=np.zeros(ring_size(opt["brake_delay_steps"])),
            rng=rng_state(seed),
        )
        out = Outputs(
            log=np.full((n_steps // log_every + 1, len(_loop.LOG_COLUMNS)), np.nan),
            events=np.zeros((MAX_EVENTS, EventField.N)),
            summary=np.zeros(SummaryField.N),
            record=np.zeros((n_steps if record_hook else 0, HookRecord.N)),
        )
        return cls(scene=scene, run_state=run_state, out=out, dt=dt, n_steps=n_steps)

    def result(
        self, scenario: Scenario, rows: int, wall: float, seed: int, *, record_hook: bool = False
    ) -> SimResult:
        """The :class:`SimResult` of a finished run that wrote ``rows`` log rows."""
        x, events, summary = self.x.copy(), self.out.events, self.out.summary
        if not np.all(np.isfinite(x)):
            raise FrabsError(f"simulation of '{scenario.name}' diverged (non-finite state)")
        found = [
            BrakingEvent(
                start_s=float(e[EventField.START_T]),
                v0=float(e[EventField.V0]),
                distance_m=float(e[EventField.END_S] - e[EventField.START_S]),
                duration_s=float(e[EventField.END_T] - e[EventField.START_T]),
                max_slip=float(e[EventField.MAX_SLIP]),
                wheel_lock=bool(e[EventField.LOCKED] > 0),
                stopped=bool(e[EventField.STOPPED] > 0),
                start_x=float(e[EventField.START_X]),
            )
            for e in events[: int(summary[SummaryField.EVENTS])]
        ]
        steps = int(summary[SummaryField.STEPS])
        return SimResult(
            scenario=scenario,
            log=self.out.log[:rows],
            events=found,
            max_slip=float(summary[SummaryField.MAX_SLIP]),
            wheel_lock=bool(summary[SummaryField.LOCKED] > 0),
            longest_lock_s=float(summary[SummaryField.LONGEST_LOCK]),
            duration_s=float(steps) * self.dt,
            wall_s=wall,
            final_state=x,
            seed=seed,
            hook_record=self.out.record[:steps] if record_hook else None,
        )


def _check_step(dt: float) -> None:
    if not (dt > 0 and math.isfinite(dt)):
        raise FrabsError(f"integration step must be positive, got {dt!r}")


def hook_columns() -> list[str]:
    """Column names of :meth:`SimResult.hook_frame`."""
    from frabs.abs.outputs import Flag
    from frabs.vehicle.measurements import Meas

    names = [f"meas_{m.lower()}" for m in Meas.__members__ if m != "N"]
    names += ["true_mu", *(f"requested_{w}" for w in ("fl", "fr", "rl", "rr"))]
    names += [f"command_{w}" for w in ("fl", "fr", "rl", "rr")]
    return names + [f"flag_{f.lower()}" for f in Flag.__members__ if f != "N"]


def _run_watched(args, summary, total_s, dt, progress) -> int:
    """Run the loop in a thread and report its progress from this one."""
    box: dict = {}

    def target() -> None:
        try:
            box["rows"] = _loop.run(*args)
        except BaseException as exc:  # re-raised in the caller's thread
            box["error"] = exc

    worker = threading.Thread(target=target, daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.1)
        progress(float(summary[SummaryField.STEPS]) * dt, total_s)
    if "error" in box:
        raise box["error"]
    return box["rows"]


def _ensure_compiled(args: tuple) -> None:
    """Compile or load the loop before it is timed (a zero-step call with the same types)."""
    if _loop.run.signatures:
        return
    dry = _copied(args)
    dry[0].options[0]["n_steps"] = 0
    _loop.run(*dry)


def _copied(value):
    """A deep copy of the loop's records (named tuples of arrays)."""
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, tuple):
        items = [_copied(v) for v in value]
        return type(value)(*items) if hasattr(value, "_fields") else tuple(items)
    return value


def is_compiled() -> bool:
    """Whether the loop is compiled (or loaded from the cache) in this process."""
    return bool(_loop.run.signatures)


def warm_up() -> float:
    """Compile (or load from the cache) the loop; returns the seconds it took."""
    from frabs import scenarios

    start = time.perf_counter()
    simulate(scenarios.load("straight-brake", v0=5.0, hold_s=0.0), seed=0)
    return time.perf_counter() - start
