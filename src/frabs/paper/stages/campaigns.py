"""Stage 5: campaigns in the run, the ``ablation`` spec (the friction-aware ABS with each
rule off in turn), or for a car run the ``smoke`` spec under every mode it names."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from frabs.paper.settings import CAR_CAMPAIGN, Settings
from frabs.road import road_names


def ablation(settings: Settings, out: Path, nets: dict) -> dict[str, Any]:
    """The first stops of the ``ablation`` spec under the friction-aware ABS with each rule
    off in turn, the estimator frozen, the peak read off, and the published scheme."""
    from frabs.campaign import spec as spec_module

    spec = spec_module.load("ablation").with_scenarios(settings.ablation_stops)
    return _run(settings, out, nets, spec)


def car_campaign(settings: Settings, out: Path, nets: dict) -> dict[str, Any]:
    """The ``smoke`` campaign on the run's car under every mode it names, with the tuned
    table and the car's nets (a car run's check beyond the one test drive)."""
    from frabs.campaign import spec as spec_module

    spec = spec_module.load(CAR_CAMPAIGN).with_scenarios(settings.car_stops)
    return _run(settings, out, nets, spec, car_run=True)


def _run(settings: Settings, out: Path, nets: dict, spec, *, car_run: bool = False):
    from frabs.campaign.engine import CampaignInputs, run_campaign
    from frabs.campaign.execution import Execution
    from frabs.paper import pool

    model_dirs = [out / nets["models"][f"{settings.road_arch}-{road}"] for road in road_names()]
    inputs = CampaignInputs(
        models=model_dirs,
        abs_params=out / "abs_params.json" if car_run else None,
        car=settings.the_car if car_run else None,
    )
    result = run_campaign(
        spec,
        out / "campaigns" / f"{spec.name}.parquet",
        inputs,
        Execution(workers=settings.workers, progress=False, executor=pool.executor()),
    )
    return _rows(result, spec.name)


def _rows(result, spec_name: str) -> dict[str, Any]:
    """A campaign's summary per mode, and which modes braked every stop exactly as the
    extension did (the same distances and locks stop by stop: the rule they switch off
    never changed a command that mattered on these stops)."""
    keys = ("mean_distance_m", "p95_distance_m", "locks", "locks_over_0.1s")
    frame = result.frame.sort_values(["scenario_id", "mode"])
    stops = {
        mode: (rows["distance_m"].to_numpy(), rows["wheel_lock"].to_numpy())
        for mode, rows in frame.groupby("mode", sort=False)
    }
    reference = stops.get("adaptive")
    rows = []
    for mode, entry in result.summary["modes"].items():
        row = {"mode": mode, **{k: entry[k] for k in keys}}
        row["within_5pct_of_best_fixed"] = entry.get("within_5pct_of_best_fixed")
        if "onset" in entry:
            row["right_at_onset"] = entry["onset"]["right_at_onset"]
            row["median_latency_s"] = entry["onset"]["median_latency_s"]
        row["same_as_adaptive"] = bool(
            reference is not None
            and mode != "adaptive"
            and all(np.array_equal(a, b) for a, b in zip(stops[mode], reference, strict=True))
        )
        rows.append(row)
    return {"stops": result.scenarios, "spec": spec_name, "rows": rows}
