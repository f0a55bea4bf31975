"""The worker side of a campaign: run sampled stops under ABS modes, one result row each.

A task is plain data: one sampled scenario (:func:`frabs.campaign.sampler.sample_one`)
and the ABS modes still to run on it. Controllers are built once by the
caller (:func:`build_controllers`) and shipped to the workers as arrays, so a
worker needs neither the ABS parameter file nor the trained road models.

Within a task the modes can run on several threads: the compiled loop
releases the GIL (``frabs.sim.loop.run`` is ``nogil``), so one worker
process can use several cores (``benchmarks/bench_campaign.py`` measures
whether it pays).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from frabs.campaign.brakings import COLUMNS as BRAKING_COLUMNS
from frabs.campaign.plants import COLUMNS as PLANT_COLUMNS
from frabs.campaign.plants import build_plant, nominal_draw
from frabs.errors import FrabsError

#: Columns of a result row, in order, with their Arrow types (``pyarrow`` names).
COLUMNS: dict[str, str] = {
    "scenario_id": "string",
    "index": "int64",
    "mode": "string",
    "seed": "int64",  # sensor-noise seed of the run
    "kind": "string",  # friction-profile kind
    "friction": "string",  # one-line description of the road
    "mu_before": "float64",  # [-] friction scale before a change (mean of both sides)
    "mu_after": "float64",  # [-] after it
    "mu_onset": "float64",  # [-] friction scale at the brake onset (mean of both sides)
    "mu_peak": "float64",  # [-] peak friction of the car's tire there (before any draw)
    "slope": "float64",  # [rad]
    "pedal": "float64",  # [-]
    "v0": "float64",  # [m/s] true speed at brake onset
    "distance_m": "float64",  # [m] total braking distance (sum over events)
    "event_distances_m": "list<float64>",  # [m] per braking event
    "events": "int64",
    "stopped": "bool",  # the last event ended at standstill
    "max_slip": "float64",  # [-] largest braking slip above 15 km/h
    "wheel_lock": "bool",  # a braking slip passed 0.95 above 15 km/h
    "longest_lock_s": "float64",  # [s] longest continuous lock above 15 km/h (R13-H: <= 0.1)
    "eps": "float64",  # [-] adhesion utilisation z / mu_peak, z = v0^2 / (2 g d) [g]
    "switches": "int64",  # changes of the ABS parameter set in use (adaptive, oracle)
    "max_lateral_m": "float64",  # [m] largest |y| (split-mu stops drift: no steering driver)
    "max_yaw_rate": "float64",  # [rad/s]
    "sim_s": "float64",  # [s] simulated time
    "wall_s": "float64",  # [s] wall time of the run (not reproducible)
    **BRAKING_COLUMNS,  # what the first braking starts with (frabs.campaign.brakings)
    **PLANT_COLUMNS,  # the stop's plant (frabs.campaign.plants; NaN: the nominal car)
}
#: Columns that differ between two runs of the same campaign.
NONDETERMINISTIC = ("wall_s",)


def build_controllers(
    modes: Sequence[str],
    *,
    abs_params: Path | None = None,
    models: Sequence[Path] | None = None,
    estimator: dict[str, Any] | None = None,
    dt: float = 1e-3,
    car=None,
) -> dict[str, Any]:
    """The loop controller of each ABS mode (``None`` for ``off``).

    Parameters
    ----------
    modes
        ABS modes (``off``, a road of the parameter file, ``oracle``, ``adaptive``).
    abs_params
        ABS parameter file (``frabs.abs.params``; default: the shipped table).
    models
        Trained road models for ``adaptive``, driest first (dry, wet, snow, ice).
    estimator
        Estimator options for ``adaptive`` (``sigma``, ``window``, ``threshold``).
    dt
        Loop step [s].
    car
        The car the controllers are calibrated for (:class:`frabs.vehicle.car.Car`;
        default today's); a car other than today's needs ``abs_params`` for the modes
        that brake with a beta table.
    """
    from frabs.abs import params as abs_params_module
    from frabs.abs.knowledge import ControllerKnowledge
    from frabs.sim.controllers import is_estimating

    knowledge = ControllerKnowledge.of_car(car, dt=dt)
    params = abs_params_module.table_for(car, abs_params, [m for m in modes if m != "off"])
    estimating = [m for m in modes if is_estimating(m)]
    if models and not estimating:
        raise FrabsError("--models is for a friction-aware mode (add adaptive or paper to --modes)")
    if estimator and not estimating:
        raise FrabsError(
            "estimator parameters are for a friction-aware mode (add adaptive or paper to --modes)"
        )
    loaded = _load_models(models, estimating[0]) if estimating else None
    out: dict[str, Any] = {}
    for mode in modes:
        out[mode] = controller(mode, knowledge, params, loaded, estimator or {})
    return out


def _load_models(models: Sequence[Path] | None, mode: str = "adaptive") -> list:
    """The road models, loaded once for every friction-aware mode (``mode``: the first)."""
    if not models:
        raise FrabsError(
            f"mode '{mode}' needs the trained road models: --models DRY WET SNOW ICE "
            "(or leave it out: --modes dry,wet,snow,ice,oracle)"
        )
    from frabs.msnn import load_model

    for path in models:
        if not Path(path).exists():
            raise FrabsError(f"--models {path}: no such model directory")
    return [load_model(Path(p)) for p in models]


def controller(mode: str, knowledge, params, models, estimator: dict[str, Any]):
    """The controller of ABS mode ``mode`` (:func:`frabs.sim.controllers.make_controller`)."""
    from frabs.sim.controllers import is_estimating, make_controller

    if not is_estimating(mode):
        return make_controller(mode, knowledge, params)
    try:
        return make_controller(mode, knowledge, params, models=models, **estimator)
    except TypeError as exc:  # an estimator option the controller does not take
        raise FrabsError(f"{mode} ABS: {exc}") from None


def peak_friction(mu: float, tire=None) -> float:
    """Peak friction coefficient [-] of ``tire`` (a :class:`frabs.vehicle.tire.TireSet`,
    default Table A3.1) on a road of friction scale ``mu`` at its nominal load."""
    key = None if tire is None else (tire.name, tuple(sorted(tire.coefficients.items())))
    return _peak_friction(mu, key)


@lru_cache(maxsize=4096)
def _peak_friction(mu: float, key: tuple | None) -> float:
    from frabs.vehicle.tire import Tire

    return Tire(None if key is None else dict(key[1])).braking_characteristics(mu)["mu_peak"]


def _switches(beta: np.ndarray) -> int:
    valid = beta[beta >= 0]
    return int(np.count_nonzero(np.diff(valid))) if valid.size > 1 else 0


def run_one(
    item: dict[str, Any], scenario, mode: str, controller, car=None, plant=None
) -> dict[str, Any]:
    """Simulate one sampled scenario under one ABS mode on the plant of ``car`` (a
    :class:`frabs.vehicle.car.Car`, default today's) and the item's draw; returns its row.

    ``plant``: that plant, if the caller built it already (:func:`stop_plant`).
    """
    from frabs.campaign.brakings import braking_starts, first_braking_columns, slip_peak_of
    from frabs.sim.simulator import simulate
    from frabs.vehicle.params import G

    draw = item.get("plant") or nominal_draw()
    plant = plant if plant is not None else stop_plant(item, car)
    start = time.perf_counter()
    result = simulate(scenario, plant, controller=controller, seed=int(item["seed"]))
    wall = time.perf_counter() - start
    events = result.events
    tel = result.columns  # the log's columns: a row needs a few, not the frame
    row: dict[str, Any] = {
        "scenario_id": item["id"],
        "index": int(item["index"]),
        "mode": mode,
        "seed": int(item["seed"]),
        "kind": item["kind"],
        "friction": item["friction"],
        "mu_before": float(item["mu_before"]),
        "mu_after": float(item["mu_after"]),
        "slope": float(item["slope"]),
        "pedal": float(item["pedal"]),
        "event_distances_m": [float(e.distance_m) for e in events],
        "events": len(events),
        "max_slip": float(result.max_slip),
        "wheel_lock": bool(result.wheel_lock),
        "longest_lock_s": float(result.longest_lock_s),
        "switches": _switches(tel["abs_beta"]),
        "max_lateral_m": float(np.abs(tel["y"]).max()) if result.samples else 0.0,
        "max_yaw_rate": float(np.abs(tel["yaw_rate"]).max()) if result.samples else 0.0,
        "sim_s": float(result.duration_s),
        "wall_s": wall,
        **draw,
    }
    rows = controller.rows if controller is not None else ()
    starts = []
    if rows:
        names, mus = zip(*rows, strict=True)
        starts = braking_starts(tel, events[:1], names, mus, scenario, slip_peak_of(plant))
    row.update(first_braking_columns(starts))
    if events:
        first = events[0]
        left, right = scenario.friction_at(first.start_x)
        tire = None if car is None else car.tire  # the car's own tire, not a stop's draw
        mu_peak = 0.5 * (
            peak_friction(round(left, 12), tire) + peak_friction(round(right, 12), tire)
        )
        distance = float(sum(e.distance_m for e in events))
        z = first.v0**2 / (2.0 * G * first.distance_m) if first.distance_m > 0 else math.nan
        row.update(
            mu_onset=0.5 * (left + right),
            mu_peak=mu_peak,
            v0=float(first.v0),
            distance_m=distance,
            stopped=bool(events[-1].stopped),
            eps=z / mu_peak,
        )
    else:  # no braking event (cannot happen with the sampler's pedals; kept explicit)
        row.update(
            mu_onset=math.nan,
            mu_peak=math.nan,
            v0=math.nan,
            distance_m=math.nan,
            stopped=False,
            eps=math.nan,
        )
    return {name: row[name] for name in COLUMNS}


def run_task(
    task: dict[str, Any], controllers: dict[str, Any], threads: int = 1
) -> list[dict[str, Any]]:
    """Run one task (a sampled scenario, its pending modes and optionally the plant's
    ``car``); returns its rows in mode order.

    ``threads`` > 1 runs the modes concurrently (the compiled loop releases the GIL).
    """
    from frabs.campaign.sampler import resolve

    item = task["item"]
    car = task.get("car")
    scenario = resolve(item)
    modes = list(task["modes"])
    missing = [m for m in modes if m not in controllers]
    if missing:
        raise FrabsError(f"no controller for ABS mode '{missing[0]}'")
    plant = stop_plant(item, car)  # one plant for all the modes (the loop never writes it)

    def one(mode: str) -> dict[str, Any]:
        return run_one(item, scenario, mode, controllers[mode], car, plant)

    if threads <= 1 or len(modes) == 1:
        return [one(m) for m in modes]
    with ThreadPoolExecutor(max_workers=min(threads, len(modes))) as pool:
        return list(pool.map(one, modes))


def stop_plant(item: dict[str, Any], car=None):
    """The plant a sampled stop runs on: ``car`` (default today's) with the item's draw."""
    return build_plant(item.get("plant") or nominal_draw(), car)


def warm_up(controllers: dict | None = None) -> None:
    """Load (or compile, on a cold cache) the simulation loop, the entries of the
    ``controllers`` (mode -> Controller) and the tire curve here."""
    from frabs.sim.simulator import is_compiled
    from frabs.sim.simulator import warm_up as load_loop

    if not is_compiled():
        load_loop()
    for controller in (controllers or {}).values():
        controller.hook()  # its entry: compiled once per process, then cached
    peak_friction(1.0)
