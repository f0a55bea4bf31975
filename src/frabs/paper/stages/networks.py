"""Stage 2: Table 5 and Fig. 11 (every architecture on every road, scored on the held-out
drives), and the estimator's nets of every net-training seed of the sweep in each world."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from frabs.campaign.seeds import run_seed
from frabs.paper import published
from frabs.paper.pool import map_jobs, save_figure
from frabs.paper.settings import MAIN, STIFFNESS, Settings, folder, suffix
from frabs.road import road_names
from frabs.telemetry import Telemetry, read_telemetry

#: Rear-wheel spin above which a sample counts as traction control at work [-].
SPIN = 0.05


@dataclass(frozen=True)
class TrainJob:
    """One network to train in a worker (plain data: it crosses to another process).

    ``tag`` tells apart networks of the same arch and road: the replicate (Table 5's,
    or the sweep's; ``(world, rep)`` on the second road model), or ``"estimator"`` for
    the authors'-log estimator nets. Without ``test`` drives there are no metrics.
    """

    arch: str
    road: str
    tag: Any
    train: tuple[str | Path, ...]
    test: tuple[str | Path, ...]
    out_dir: Path
    epochs: int
    seed: int
    nominal: Any = None  # the car's nominal values (None: the arch's own)


def train_one(job: TrainJob) -> tuple:
    """Train one network, save it to ``job.out_dir``; returns ((arch, road, tag), metrics)."""
    from frabs.msnn import TrainOptions, train

    options = TrainOptions(road=job.road, epochs=job.epochs, seed=job.seed, nominal=job.nominal)
    result = train([Path(p) for p in job.train], job.arch, options)
    result.model.save(job.out_dir)
    key = (job.arch, job.road, job.tag)
    if not job.test:
        return key, None
    metrics = result.model.evaluate([read_telemetry(p) for p in job.test])
    physical = dict(result.model.physical) if result.model.physical else None
    return key, {
        "rmse": metrics["rmse"],
        "fvu": metrics["fvu"],
        "samples": metrics["samples"],
        "physical": physical,
    }


def train_all(jobs: list[TrainJob], workers: int) -> dict:
    """Every job's metrics by (arch, road, tag)."""
    return dict(map_jobs(train_one, jobs, workers))


def _jobs(settings: Settings, out: Path, paths: dict[str, str]) -> list[TrainJob]:
    """Table 5's nets of every replicate, the sweep's further seeds, the second world's."""
    from frabs.paper.msnn_benchmark import nominal_of

    # msnn-authors keeps its own constants (the authors' radius and inertia)
    car = nominal_of(settings.the_car.vehicle)

    def job(world, arch, road, rep, scored):
        sfx = suffix(rep)
        return TrainJob(
            arch=arch,
            road=road,
            tag=rep if world == MAIN else (world, rep),
            train=(paths[f"{world}/training_{road}{sfx}"],),
            test=(paths[f"{world}/validation_{road}{sfx}"],) if scored else (),
            out_dir=out / "models" / folder(world) / f"{arch}-{road}{sfx}",
            epochs=settings.epochs,
            seed=run_seed(settings.seed, "net", rep),
            nominal=None if arch == "msnn-authors" else car,
        )

    jobs = [
        job(MAIN, arch, road, rep, True)
        for rep in range(settings.replicates)
        for arch in settings.archs
        for road in road_names()
    ]
    jobs += [
        job(MAIN, settings.road_arch, road, rep, False)
        for rep in range(settings.replicates, settings.net_seeds)
        for road in road_names()
    ]
    jobs += [
        job(STIFFNESS, settings.road_arch, road, rep, rep == 0)
        for rep in range(settings.stiffness_net_seeds)
        for road in road_names()
    ]
    return jobs


def _table5(scores: dict, archs, replicates: int) -> list[dict[str, Any]]:
    """Table 5: per arch and road, the mean, spread and replicates of RMSE and FVU."""
    table = []
    for arch in archs:
        for road in road_names():
            reps = [scores[(arch, road, rep)] for rep in range(replicates)]
            row = {"arch": arch, "road": road}
            for k in ("rmse", "fvu"):
                values = np.array([r[k] for r in reps])
                row[k] = float(values.mean())
                row[f"{k}_sd"] = float(values.std(ddof=1)) if len(values) > 1 else 0.0
                row[f"{k}_replicates"] = [float(v) for v in values]
            row["replicates"] = len(reps)
            table.append(row)
    return table


def run(settings: Settings, out: Path, data: dict) -> dict[str, Any]:
    """Train every net of the run (:func:`_jobs`); Table 5, Fig. 11 and where the nets are
    (relative to the run's directory, so that results.json does not depend on where it is)."""
    archs = list(settings.archs)
    scores = train_all(_jobs(settings, out, data["paths"]), settings.workers)
    result = {
        "table5": _table5(scores, archs, settings.replicates),
        "paper_table5": published.TABLE5,
        "models": {f"{a}-{r}": f"models/{a}-{r}" for a in archs for r in road_names()},
        "sweep_models": {
            world: [
                [f"models/{folder(world)}{settings.road_arch}-{r}{suffix(k)}" for r in road_names()]
                for k in range(seeds)
            ]
            for world, seeds in settings.worlds().items()
        },
        "fig11": _fig11(out, data, archs),
    }
    if settings.stiffness_net_seeds:
        result["stiffness_rmse"] = {
            road: scores[(settings.road_arch, road, (STIFFNESS, 0))]["rmse"]
            for road in road_names()
        }
    return result


def _fig11(out: Path, data: dict, archs) -> dict[str, Any]:
    """Fig. 11, and where traction control makes the nets' predictions oscillate."""
    from frabs import plots
    from frabs.msnn import load_model

    panels = {}
    bands = {}
    for road in road_names():
        tel = read_telemetry(data["paths"][f"{MAIN}/validation_{road}"])
        preds = {arch: load_model(out / "models" / f"{arch}-{road}").predict(tel) for arch in archs}
        panels[road] = (tel, preds)
        bands[road] = _traction_bands(tel, preds)
    save_figure(plots.predictions(panels), out / "figures" / "fig11_predictions", ("png", "svg"))
    return {"traction": bands}


def _traction_bands(tel: Telemetry, preds: dict) -> dict[str, Any] | None:
    """The samples of a held-out drive where the rear wheels spin under throttle (traction
    control cutting the motor torque): their time span, how much the motor torque swings,
    and each net's step-to-step spread of the prediction there against the measured one's."""
    frame = tel.frame
    spin = (frame["gas_pedal"].to_numpy() > 0.0) & (
        np.maximum(frame["slip_rl"].to_numpy(), frame["slip_rr"].to_numpy()) > SPIN
    )
    if spin.sum() < 5:
        return None
    around = np.convolve(spin.astype(float), np.ones(21), mode="same") > 0  # +-0.5 s
    time_ = frame["time"].to_numpy()
    torque = frame["motor_torque"].to_numpy()[around]
    measured = float(np.std(np.diff(frame["acc"].to_numpy()[around])))
    spread = {a: float(np.nanstd(np.diff(np.asarray(p)[around]))) for a, p in preds.items()}
    return {
        "from_s": float(time_[spin][0]),
        "to_s": float(time_[spin][-1]),
        "torque_min": float(torque.min()),
        "torque_max": float(torque.max()),
        "measured_spread": measured,
        "spread": spread,
    }
