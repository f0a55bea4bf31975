"""Stage 3: the ABS table of the run, the equilibrium manifolds (Fig. 6b), the limit cycle
(Fig. 6a), Table 3 and emergency stops with each road's ABS."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

from frabs import scenarios
from frabs.paper import published
from frabs.paper.pool import save_figure
from frabs.paper.settings import Settings
from frabs.road import road_classes, road_names
from frabs.sim.simulator import simulate
from frabs.vehicle.params import G


def table(
    settings: Settings, out: Path, progress: Callable[[int, int], None] | None = None
) -> tuple[Any, dict[str, Any] | None]:
    """The ABS parameters of the run: the shipped table, or for a car run the beta search
    of :mod:`frabs.tuning.beta_maneuver` on that car (written to ``abs_params.json``;
    ``progress(done, total)`` after each of its runs). Returns the table and the search's
    summary (None without a search)."""
    from frabs.abs import params as abs_params

    if not settings.for_car:
        return abs_params.load(), None
    from frabs.tuning import beta_maneuver

    grid = beta_maneuver.GRIDS[settings.tuning_grid]
    found, searched = beta_maneuver.tune(
        settings.the_car, grid, seed=settings.seed, progress=progress, workers=settings.workers
    )
    found.save(out / "abs_params.json")
    rate = found.rate_front
    return found, {
        "grid_name": settings.tuning_grid,
        "grid": {k: list(v) for k, v in grid.items()},
        "runs": len(searched),
        "rates": beta_maneuver.rate_table(searched, grid),
        "chosen_rate": rate,
        "feasible_at_rate": {
            road: sum(s.feasible for s in searched if s.road == road and s.rate == rate)
            for road in road_names()
        },
    }


def run(settings: Settings, out: Path, abs_table) -> dict[str, Any]:
    """Manifolds (Fig. 6b), the limit cycle (Fig. 6a), ``abs_table`` as Table 3, and
    emergency stops with each road's ABS, on the run's car."""
    from frabs.abs.knowledge import ControllerKnowledge

    the_car = settings.the_car
    knowledge = ControllerKnowledge.of_car(the_car)
    _figures(settings, out, abs_table, knowledge)
    beta_rows = [
        {
            "road": r.road,
            **{f"front_{k}": v for k, v in dataclasses.asdict(r.front).items()},
            **{f"rear_{k}": v for k, v in dataclasses.asdict(r.rear).items()},
        }
        for r in abs_table.roads
    ]
    return {
        "manifolds": _manifold_rows(the_car),
        "table3": beta_rows,
        "paper_table3": published.TABLE3,
        "rate_front": abs_table.rate_front,
        "release_speed": abs_table.release_speed,
        "rate_rear": abs_table.rate_rear,
        "stops": _stops(settings, abs_table, knowledge),
    }


def _figures(settings: Settings, out: Path, abs_table, knowledge) -> None:
    """Fig. 6b (the manifolds of every road) and Fig. 6a (the wet ABS's limit cycle)."""
    from frabs import plots
    from frabs.abs.manifold import axle_manifolds
    from frabs.sim.controllers import make_controller

    car, tire_set = settings.the_car.vehicle, settings.the_car.tire
    save_figure(plots.manifolds(car, tire_set), out / "figures" / "fig6b_manifolds", ("png", "svg"))
    stop = dataclasses.replace(
        scenarios.load("straight-brake", road="wet", v0=30.0), log_rate_hz=1000.0
    )
    run_ = simulate(
        stop,
        settings.the_car.plant(),
        controller=make_controller("wet", knowledge, abs_table),
        seed=settings.seed,
    )
    fig = plots.limit_cycle(
        run_.telemetry,
        axle_manifolds(0.75, car, tire_set)[0],
        abs_table.road("wet").front,
        title="Standard ABS of wet road on wet road, front-left wheel",
        release_speed=abs_table.release_speed,
    )
    save_figure(fig, out / "figures" / "fig6a_limit_cycle", ("png", "svg"))


def _manifold_rows(the_car) -> list[dict[str, Any]]:
    """Peak torque and slip at the peak per road and axle."""
    from frabs.abs.manifold import axle_manifolds

    rows = []
    for road, mu in ((c.name, c.mu) for c in road_classes()):
        front, rear = axle_manifolds(mu, the_car.vehicle, the_car.tire)
        rows.append(
            {
                "road": road,
                "front_peak_torque_nm": front.peak_torque,
                "front_slip_peak": front.slip_at_peak,
                "rear_peak_torque_nm": rear.peak_torque,
                "rear_slip_peak": rear.slip_at_peak,
            }
        )
    return rows


def _stops(settings: Settings, abs_table, knowledge) -> list[dict[str, Any]]:
    """Emergency stops from 30 m/s on every road, without ABS and with the road's own: the
    distance, the adhesion utilisation (UN ECE R13-H), max slip and lock."""
    from frabs.sim.controllers import make_controller
    from frabs.vehicle.tire import Tire

    plant = settings.the_car.plant()
    stops = []
    for road, mu in ((c.name, c.mu) for c in road_classes()):
        for mode in ("off", road):
            result = simulate(
                scenarios.load("straight-brake", road=road, v0=30.0),
                plant,
                controller=make_controller(mode, knowledge, abs_table),
                seed=settings.seed,
            )
            event = result.events[0]
            z = event.v0**2 / (2.0 * G * event.distance_m)
            stops.append(
                {
                    "road": road,
                    "abs": mode,
                    "distance_m": event.distance_m,
                    "adhesion_utilisation": z
                    / Tire(settings.the_car.tire).braking_characteristics(mu)["mu_peak"],
                    "max_slip": result.max_slip,
                    "wheel_lock": result.wheel_lock,
                }
            )
    return stops
