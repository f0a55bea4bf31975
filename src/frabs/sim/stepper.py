"""frabs's car for co-simulation: one 1 ms step at a time, the brake commands from outside.

:class:`PlantStepper` runs a scenario on the simulated car the way
:func:`frabs.sim.simulator.simulate` does, the same compiled steps of
:mod:`frabs.sim.loop` (road, driver, motor, brake hydraulics, vehicle, sensors,
braking events, telemetry), but stops at each step's controller hook and lets
the caller answer it: an FMU (:mod:`frabs.deploy.fmu`), a learning agent
(:mod:`frabs.gym`) or any external controller closes the loop on frabs's car::

    plant = PlantStepper(scenarios.load("straight-brake", road="snow"))
    while not plant.done:
        command = my_abs(plant.readings, plant.requested)  # [N m] per wheel, FL FR RL RR
        plant.step(command)
    result = plant.result()  # a SimResult, as simulate's

At each step the caller sees what a controller sees in the loop: the sensor
readings (:data:`frabs.vehicle.measurements.Meas`) and the brake torque the
driver's pedal requests at each wheel. The scenario's driver still drives
(speed tracking, pedal program, steering); the caller only commands the brakes.
The readings are those of ``simulate`` with a controller in the loop (sensors
read at every step), so a controller that answers here as it does in the loop
gives the same run, bit for bit (tests/test_stepper.py).
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from frabs.errors import FrabsError
from frabs.scenarios import Scenario
from frabs.sim import loop as _loop
from frabs.sim.hooks import CTRL_EXTERNAL, Controller, hook_of
from frabs.sim.simulator import DEFAULT_DT, LoopArrays, SimResult
from frabs.vehicle.plant import Plant
from frabs.vehicle.states import KAPPA0, S

_NO_CONTROLLER = (np.zeros(1), np.zeros(1))


class LiveViews(NamedTuple):
    """Views into a stepper's state that move with it (no copies), for fast loops: read the
    due step's ``readings`` and ``requested``, write ``command`` (and ``flags``), then
    :meth:`PlantStepper.advance`. ``x`` is the car's true state (for judging a controller,
    never for feeding one)."""

    readings: np.ndarray
    requested: np.ndarray
    command: np.ndarray
    flags: np.ndarray
    x: np.ndarray


class PlantStepper:
    """A scenario on frabs's car, stepped from outside at the loop's step (1 ms).

    Parameters
    ----------
    scenario
        A resolved scenario (:func:`frabs.scenarios.load`, :func:`frabs.scenarios.resolve`).
    plant
        The simulated car (default: the documented car).
    gains
        The driver's PID gain schedule.
    seed
        Seed of the sensor noise.
    dt
        The loop's step [s].
    skip_to_braking
        Run the approach with the brake torque following the pedal and hand over at the
        first step in which the driver's program presses the brake pedal (an emergency
        stop begins; the speed tracker's light braking does not count).

    Notes
    -----
    After construction the first step is due: :attr:`readings` and :attr:`requested`
    hold its inputs. :meth:`step` applies commands and moves to the next due step;
    :attr:`done` tells when the run has ended (its duration, or standstill after a
    braking when the scenario stops there).
    """

    def __init__(
        self,
        scenario: Scenario,
        plant: Plant | None = None,
        *,
        gains=None,
        seed: int = 0,
        dt: float = DEFAULT_DT,
        skip_to_braking: bool = False,
    ):
        plant = plant or Plant()
        self.scenario = scenario
        self.seed = seed
        self.dt = dt
        self._arrays = arrays = LoopArrays.build(
            scenario, plant, CTRL_EXTERNAL, gains=gains, seed=seed, dt=dt
        )
        self._st = arrays.state  # the LoopState record: its fields are views that move
        self._wall = 0.0
        self._finished: SimResult | None = None
        start = time.perf_counter()
        _loop.start(arrays.scene, arrays.run_state)
        if skip_to_braking and not self.done and not self._direct_braking():
            self._drive(0, *_NO_CONTROLLER, arrays.n_steps, True)
        self._wall += time.perf_counter() - start

    # ---- what the controller sees -------------------------------------------------------

    @property
    def readings(self) -> np.ndarray:
        """The sensor readings of the due step (:data:`frabs.vehicle.measurements.Meas`)."""
        return self._st["meas"].copy()

    @property
    def requested(self) -> np.ndarray:
        """The brake torque the driver's pedal requests at each wheel [N m] (FL FR RL RR)."""
        return self._st["requested"].copy()

    @property
    def command(self) -> np.ndarray:
        """The brake torque commands of the last step [N m]."""
        return self._st["command"].copy()

    # ---- the truth (for judging, never for a controller) ---------------------------------

    @property
    def time_s(self) -> float:
        """Simulated time of the due step [s]."""
        return float(self._st["k"]) * self.dt

    @property
    def steps(self) -> int:
        """Steps made so far."""
        return int(self._st["k"])

    @property
    def done(self) -> bool:
        """Whether the run has ended."""
        return bool(self._st["done"])

    @property
    def odometer_m(self) -> float:
        """Path length travelled so far [m]."""
        return float(self._st["odometer"])

    @property
    def true_speed(self) -> float:
        """True longitudinal speed [m/s]."""
        return float(self._arrays.x[S.VX])

    @property
    def braking_slip(self) -> np.ndarray:
        """True braking slip of each wheel, ``-kappa`` [-] (FL FR RL RR)."""
        return -self._arrays.x[KAPPA0 : KAPPA0 + 4]

    @property
    def state(self) -> np.ndarray:
        """The car's 23 states (:data:`frabs.vehicle.states.S`), a copy."""
        return self._arrays.x.copy()

    # ---- stepping -------------------------------------------------------------------------

    def step(self, command, flags=None, steps: int = 1) -> bool:
        """Apply brake torque ``command`` [N m] (four values >= 0, FL FR RL RR) for ``steps``
        steps; returns :attr:`done`.

        ``flags`` (:data:`frabs.abs.outputs.Flag`, optional) are the controller's to log
        (the telemetry's ``ABS_FRONT_ON_OFF``, ``abs_beta``, ``selected``, ``mu_hat``).
        """
        if self.done:
            raise FrabsError("the run has ended: no step is due")
        values = np.asarray(command, dtype=np.float64).ravel().tolist()
        if len(values) != 4 or not all(0.0 <= v < math.inf for v in values):
            raise FrabsError(f"brake commands must be four finite torques >= 0 N m: {command!r}")
        self._st["command"][:] = values
        if flags is not None:
            self._st["flags"][:] = np.asarray(flags, dtype=np.float64)
        return self.advance(int(steps))

    @property
    def live(self) -> LiveViews:
        """Views into the state (:class:`LiveViews`), valid for this stepper's life."""
        st = self._st
        return LiveViews(st["meas"], st["requested"], st["command"], st["flags"], st["x"])

    def advance(self, steps: int = 1) -> bool:
        """Apply the commands and flags in :attr:`live` for ``steps`` steps, unchecked (the
        caller keeps them finite and >= 0); returns :attr:`done`."""
        if self._st["done"]:
            raise FrabsError("the run has ended: no step is due")
        start = time.perf_counter()
        self._drive(CTRL_EXTERNAL, *_NO_CONTROLLER, steps, False)
        self._wall += time.perf_counter() - start
        return bool(self._st["done"])

    def run_controller(self, controller: Controller, steps: int) -> int:
        """Let a loop controller (:mod:`frabs.sim.controllers`) answer the next ``steps``
        steps, in the compiled loop; returns the steps made. Its ``state`` array moves."""
        if abs(controller.dt - self.dt) > 1e-12:
            raise FrabsError(
                f"controller '{controller.label}' was built for a {controller.dt:g} s step, "
                f"the loop runs at {self.dt:g} s"
            )
        if self.done:
            return 0
        start = time.perf_counter()
        made = self._drive(controller.kind, controller.params, controller.state, int(steps), False)
        self._wall += time.perf_counter() - start
        return made

    def _drive(self, kind, params, state, steps, until_braking) -> int:
        a = self._arrays
        hook = hook_of(kind, params, state)
        return _loop.drive(a.scene, a.run_state, hook, a.out, steps, until_braking)

    def _direct_braking(self) -> bool:
        target = self._st["target"]
        return self._st["brake_pedal"] > 0.0 and target != target

    def result(self) -> SimResult:
        """The run as :func:`frabs.sim.simulator.simulate` reports it (telemetry at the
        scenario's rate, braking events, summary); ends the run."""
        if self._finished is None:
            self._st["done"] = True
            arrays = self._arrays
            rows = _loop.finish(arrays.scene, arrays.run_state, arrays.out)
            self._finished = arrays.result(self.scenario, int(rows), self._wall, self.seed)
        return self._finished
