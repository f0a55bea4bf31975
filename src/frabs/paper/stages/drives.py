"""Stage 1: the ``training`` drive on every road (Fig. 4a) and the held-out ``validation``
drives, for every replicate and world the run needs."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from frabs import scenarios
from frabs.campaign.seeds import run_seed
from frabs.paper.pool import map_jobs, save_figure
from frabs.paper.settings import MAIN, ROAD_MODEL, Settings, folder, suffix
from frabs.road import road_names
from frabs.sim.simulator import simulate
from frabs.telemetry import read_telemetry, write_telemetry
from frabs.vehicle.params import G


def _drive_job(job: tuple) -> tuple:
    """Simulate one training or validation drive in a worker; returns (key, summary)."""
    world, name, road, rep, seed, path, car = job
    plant = dataclasses.replace(car.plant(), road_model=ROAD_MODEL[world])
    result = simulate(scenarios.load(name, road=road), plant, seed=seed)
    write_telemetry(result.telemetry, path)
    tel = result.telemetry
    return (world, name, road, rep), {
        "road": road,
        "samples": result.samples,
        "speed_min": tel.vx.min(),
        "speed_max": tel.vx.max(),
        "brake_pedal_max": tel.brake_pedal.max(),
        "max_deceleration_g": -tel.ax.min() / G,
        "speed_tracking_rmse": result.speed_tracking_rmse,
    }


def run(settings: Settings, out: Path) -> dict[str, Any]:
    """Simulate the training drives of every replicate and world, and the validation drives
    Table 5 scores on (and, on the second road model, those of its first replicate).

    Returns the training drives' summary rows and every drive's path
    (``"world/name_road[_rK]"``)."""
    from frabs import plots

    jobs = []
    for world, seeds in settings.worlds().items():
        validated = settings.replicates if world == MAIN else 1
        for rep in range(max(seeds, validated)):
            for i, road in enumerate(road_names()):
                for name in ("training", "validation"):
                    if name == "validation" and rep >= validated:
                        continue
                    path = out / "telemetry" / folder(world) / f"{name}_{road}{suffix(rep)}.parquet"
                    seed = run_seed(settings.seed, name, rep, i)
                    jobs.append((world, name, road, rep, seed, path, settings.the_car))
    # the long training drives first, so that the stage does not end on one of them
    done = dict(
        map_jobs(_drive_job, sorted(jobs, key=lambda j: j[1] != "training"), settings.workers)
    )
    paths = {f"{w}/{n}_{r}{suffix(k)}": str(p) for w, n, r, k, _, p, _ in jobs}
    logs = {road: read_telemetry(paths[f"{MAIN}/training_{road}"]).frame for road in road_names()}
    save_figure(plots.training_drives(logs), out / "figures" / "fig4a_training", ("png", "svg"))
    rows = [done[(MAIN, "training", road, 0)] for road in road_names()]
    return {"rows": rows, "paths": paths}
