"""The paper on the authors' car: identified from their logs, braked with their nets.

The authors published the training logs of their car, not the car. This
module turns the logs into one (:func:`identify_authors_car`: ``frabs
identify`` on the eight logs with the wheel radius and inertia of their
script; shipped as the preset ``authors-car`` with its TIR file and the fit
report, :func:`write_preset`), then runs the paper's comparison on it
(:func:`run`): the ``test`` drive on ``authors-car`` with the authors' four
imported nets, Table 2's MSPRT settings and the paper's Table 3 as the beta
table (``paper-table3``): the four fixed rows, ``paper``, ``paper-table2``,
the oracle and frabs's extension, beside the paper's Table 4 row for row.
Each difference of more than :data:`DIFFERENCE` from the paper's figure comes
with what was measured on the run (entry speed, mean deceleration against
the road's peak, wheel lock) and the paper's figure at frabs's entry speed.
Then beta is tuned on ``authors-car`` (``frabs tune --target abs``, the
quick grid unless told) and the same drive is braked with it, its beta set
beside the paper's Table 3.

``python -m frabs.paper.authors_car --write-preset [--authors DIR]``
rewrites the shipped preset from the logs (the same bytes for the same logs).
"""

from __future__ import annotations

import argparse
import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from frabs.paper import published
from frabs.paper.pool import save_figure
from frabs.road import PAPER_FRICTION, road_names
from frabs.vehicle.car import Car
from frabs.vehicle.params import G

#: The preset's name, its TIR file and its fit report in the package.
PRESET = "authors-car"
TIRE_FILE = "authors_car.tir"
REPORT_FILE = "authors_car_identification.json"
#: The authors' logs it is identified from, in this order.
LOGS = tuple(f"{road}_{kind}.csv" for kind in ("noise", "pedal_noise") for road in PAPER_FRICTION)
#: What their script fixes (train_MS_NN.py of tonegas/nnodely-applications: r1 = r2 = 0.2286 m,
#: Iw1 = Iw2 = 0.5225796 kg m^2 for the front and the rear wheel alike, so no rotor on top).
RADIUS_M = 0.2286
WHEEL_INERTIA = 0.5225796
ROTOR_INERTIA = 0.0
_SCRIPT = "the authors' script (train_MS_NN.py of tonegas/nnodely-applications)"
GIVEN = {
    "wheel_radius": f"{_SCRIPT}: r1 = r2 = 0.2286 m",
    "wheel_inertia": f"{_SCRIPT}: Iw1 = Iw2 = 0.5225796 kg m^2",
    "rotor_inertia": f"{_SCRIPT}: the rear wheels' inertia is the front ones', no rotor on top",
}
#: Relative difference from the paper's Table 4 that is explained by a measurement.
DIFFERENCE = 0.05
#: Table 4's rows on the authors' car: the four fixed rows, then the friction-aware schemes.
MODES = (*road_names(), "paper", "paper-table2", "oracle", "adaptive")
#: Which row of the paper's Table 4 each mode stands beside.
PAPER_ROW = {
    **{r: r for r in road_names()},
    "paper": "adaptive",
    "paper-table2": "adaptive",
    "adaptive": "adaptive",
}


def identify_authors_car(root: Path):
    """``frabs identify`` on the authors' eight logs (an :class:`Identification`)."""
    from frabs.identify.identification import identify
    from frabs.identify.signals import signals_of
    from frabs.telemetry import read_telemetry
    from frabs.vehicle.tire import DEFAULT_TIRE_SET
    from frabs.vehicle.vehicle_files import read_vehicle

    logs = [signals_of(read_telemetry(root / name), name.split("_")[0], RADIUS_M) for name in LOGS]
    return identify(
        logs,
        read_vehicle("compact-ev"),
        DEFAULT_TIRE_SET,
        radius=RADIUS_M,
        wheel_inertia=WHEEL_INERTIA,
        rotor_inertia=ROTOR_INERTIA,
        name=PRESET,
        given_sources=GIVEN,
    )


def _relative(report: dict) -> dict:
    """The report with the logs named by file, not by where they lay."""
    out = json.loads(json.dumps(report))
    for entry in out["logs"]:
        entry["file"] = Path(entry["file"]).name
    return out


def write_preset(root: Path, package: Path | None = None) -> dict[str, Path]:
    """Write the preset ``authors-car``: its vehicle file, TIR file and fit report."""
    package = package or Path(str(resources.files("frabs")))
    result = identify_authors_car(root)
    header = (
        "# The authors' car (Piccinini et al. 2025), identified by frabs identify from\n"
        "# their eight published logs (shared/data/authors). Fit report:\n"
        f"# frabs/data/{REPORT_FILE}; tire: frabs/tire_files/{TIRE_FILE}.\n"
        "# Rewrite: python -m frabs.paper.authors_car --write-preset\n"
    )
    toml = header + result.toml.split("\n", 1)[1]
    paths = {
        "vehicle": package / "vehicle_files" / f"{PRESET}.toml",
        "tire": package / "tire_files" / TIRE_FILE,
        "report": package / "data" / REPORT_FILE,
    }
    paths["vehicle"].write_text(toml)
    paths["tire"].write_text(result.tir)
    paths["report"].write_text(json.dumps(_relative(result.report), indent=2) + "\n")
    return paths


def authors_car() -> Car:
    """The shipped preset on its identified tire."""
    return Car.load(PRESET, PRESET)


def _row(mode: str, result, scen) -> dict[str, Any]:
    events = result.events
    row = {
        "abs": mode,
        "events": len(events),
        "total_m": result.braking_distance_m,
        "max_slip": result.max_slip,
        "wheel_lock": result.wheel_lock,
    }
    time = result.telemetry["time"].to_numpy()
    speed = result.telemetry["vx"].to_numpy()
    for i, event in enumerate(events[:2]):
        row[f"event{i + 1}_m"] = event.distance_m
        row[f"event{i + 1}_v0"] = event.v0
        end = event.start_s + event.duration_s
        row[f"event{i + 1}_v_end"] = 0.0 if event.stopped else float(np.interp(end, time, speed))
        row[f"event{i + 1}_lock"] = event.wheel_lock
        row[f"event{i + 1}_mu"] = scen.friction_at(event.start_x)[0]
    return row


def explain(row: dict, car: Car) -> list[dict]:
    """Each event or total of ``row`` more than :data:`DIFFERENCE` from the paper's figure,
    with what the run measured: entry speed, mean deceleration and its share of the road's
    peak on this car's tire, the paper's figure's mean deceleration at that entry speed,
    wheel lock."""
    from frabs.vehicle.tire import Tire

    target = published.TABLE4[PAPER_ROW.get(row["abs"], "adaptive")]
    tire = Tire(car.tire)
    load = car.vehicle.mass * G / 4.0  # a wheel's mean static load
    out = []
    for key in ("event1_m", "event2_m", "total_m", "max_slip"):
        ours, theirs = row.get(key), target[key]
        if ours is None or abs(ours - theirs) <= DIFFERENCE * abs(theirs):
            continue
        entry = {"figure": key, "frabs": ours, "paper": theirs, "difference": ours / theirs - 1}
        if key.startswith("event"):
            k = key[5]
            v0, v1, mu = row[f"event{k}_v0"], row[f"event{k}_v_end"], row[f"event{k}_mu"]
            peak = tire.braking_characteristics(mu, load)["mu_peak"]
            decel = (v0**2 - v1**2) / (2.0 * ours)
            decel_paper = (v0**2 - v1**2) / (2.0 * theirs)
            entry.update(
                v0_m_s=v0,
                v_end_m_s=v1,
                mu_road=mu,
                mu_peak=peak,
                decel_m_s2=decel,
                decel_share_of_peak=decel / (peak * G),
                paper_decel_m_s2=decel_paper,
                paper_decel_share_of_peak=decel_paper / (peak * G),
                wheel_lock=row[f"event{k}_lock"],
                measured=(
                    f"{v0:.1f} -> {v1:.1f} m/s on mu_road {mu:.2f} (this tire's peak "
                    f"{peak:.2f} at a wheel's static load): frabs's mean deceleration "
                    f"{decel:.2f} m/s^2 = {decel / (peak * G):.2f} of the peak; the paper's "
                    f"{theirs:.2f} m over the same speeds is {decel_paper:.2f} m/s^2 = "
                    f"{decel_paper / (peak * G):.2f} of it"
                    f"{'; a wheel locked' if row[f'event{k}_lock'] else ''}"
                ),
            )
        elif key == "max_slip":
            entry["measured"] = f"largest slip {ours:.2f} against the paper's {theirs:.2f}: " + (
                "a wheel locked" if row["wheel_lock"] else "no wheel locked"
            )
        else:
            entry["measured"] = "the sum of the two events (above)"
        out.append(entry)
    return out


def test_drive(car: Car, nets, table, *, seed: int = 0, record=None) -> list[dict]:
    """Table 4's rows on ``car``: every mode of :data:`MODES` on the ``test`` drive."""
    from frabs import scenarios
    from frabs.abs.knowledge import ControllerKnowledge
    from frabs.sim.controllers import is_estimating, make_controller
    from frabs.sim.simulator import simulate

    scen = scenarios.load("test")
    knowledge = ControllerKnowledge.of_car(car)
    rows = []
    for mode in MODES:
        models = nets if is_estimating(mode) else None
        controller = make_controller(mode, knowledge, table, models=models)
        result = simulate(scen, car.plant(), controller=controller, seed=seed)
        if record is not None:
            record(mode, result)
        row = _row(mode, result, scen)
        row["paper_row"] = PAPER_ROW.get(mode)
        row["explained"] = explain(row, car) if mode in PAPER_ROW else []
        rows.append(row)
    return rows


def _imported_nets(root: Path):
    from frabs.msnn.nnodely import import_nnodely

    return [import_nnodely(root / "nets" / f"{road}_net.json", road=road) for road in road_names()]


def _beta_rows(table) -> list[dict]:
    rows = []
    for r in table.roads:
        theirs = published.TABLE3.get(r.road)
        row = {"road": r.road}
        for axle, index in (("front", 0), ("rear", 1)):
            beta = getattr(r, axle)
            for key in ("t_max", "t_min", "slip_min", "slip_max"):
                row[f"{axle}_{key}"] = getattr(beta, key)
                if theirs is not None:
                    row[f"{axle}_{key}_paper"] = float(theirs[key][index])
        rows.append(row)
    return rows


def run(
    root: Path,
    out: Path,
    *,
    seed: int = 0,
    identify_logs: bool = False,
    tune_grid: str | None = "quick",
    workers: int = 1,
) -> dict[str, Any]:
    """The paper on the authors' car (module docstring); writes its figure and telemetry
    under ``out``; returns the result dict (``car``, ``table4``, ``paper_table4``,
    ``tuned``); no wall times, so that a seed gives the same bytes."""
    from frabs import plots
    from frabs.abs import params as abs_params
    from frabs.telemetry import write_telemetry

    if identify_logs:
        result = identify_authors_car(root)
        car = Car(PRESET, result.vehicle, result.tire, "identified from the logs")
        provenance = {"source": "identified from the logs in this run", "report": result.report}
    else:
        car = authors_car()
        report = json.loads((resources.files("frabs") / "data" / REPORT_FILE).read_text())
        provenance = {"source": f"the shipped preset {PRESET}", "report": report}
    nets = _imported_nets(root)
    table = abs_params.load("paper-table3")
    runs = {}

    def record(mode, result):
        runs[mode] = result
        write_telemetry(result.telemetry, out / "telemetry" / f"authors_car_test_{mode}.parquet")

    rows = test_drive(car, nets, table, seed=seed, record=record)
    windows = [(e.start_s - 1.0, e.start_s + e.duration_s + 1.0) for e in runs["oracle"].events]
    save_figure(
        plots.abs_comparison(
            {m: r.telemetry for m, r in runs.items()}, windows, car.vehicle.wheel_radius
        ),
        out / "figures" / "fig9_authors_car",
        ("png", "svg"),
    )
    out_dict: dict[str, Any] = {
        "car": {"name": car.label, "provenance": provenance["source"]},
        "identification": {
            "vehicle": provenance["report"]["vehicle"],
            "roads": provenance["report"]["roads"],
            "warnings": provenance["report"]["warnings"],
        },
        "beta": "paper-table3",
        "table4": rows,
        "paper_table4": published.TABLE4,
    }
    if tune_grid is not None:
        from frabs.tuning import beta_maneuver

        tuned_file = out / "authors_car_abs.json"
        report = beta_maneuver.tune_car(
            car, tuned_file, grid_name=tune_grid, seed=seed, workers=workers
        )
        tuned = abs_params.load(tuned_file)
        out_dict["tuned"] = {
            "grid": tune_grid,
            "runs": report["runs"],
            "beta": _beta_rows(tuned),
            "table4": test_drive(car, nets, tuned, seed=seed),
        }
    return out_dict


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write-preset", action="store_true", help="rewrite the shipped preset")
    parser.add_argument("--authors", type=Path, default=Path("../shared/data/authors"))
    args = parser.parse_args(argv)
    if args.write_preset:
        for kind, path in write_preset(args.authors).items():
            print(f"{kind}: {path}")


if __name__ == "__main__":
    main()
