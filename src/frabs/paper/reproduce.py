"""``frabs reproduce``: the paper's experiments end to end, from nothing.

The stages (:mod:`frabs.paper.stages`), in order:

1. the ``training`` drive on the four roads (Fig. 4a) and a held-out
   ``validation`` drive per road, for every replicate the run needs;
2. the paper's ``msnn``, the authors' published ``msnn-authors``, frabs's
   ``msnn-fl`` and the benchmarks ``msnn18`` and ``gpnn`` trained on each road
   and scored on the held-out drives (Table 5, Fig. 11), and the estimator's nets
   of every net-training seed of the sweep;
3. the equilibrium manifolds and the tuned beta (Fig. 6, Table 3);
4. the closed-loop comparison of the four standard ABS, the paper's scheme,
   frabs's extension, the probes and an oracle on the ``test`` drive over seed pairs
   (:mod:`frabs.paper.sweep`: Table 4 as distributions, what each braking
   starts with, Fig. 9 from the figure run), online estimation on the paper's
   scheme's own closed loop (Fig. 8a), and how far apart the nets' predictions lie
   by peak usage (:mod:`frabs.paper.observability`), on today's roads and on a road
   model in which each road class also scales the tire's slip stiffness
   (:data:`frabs.road.ROAD_MODELS`), with nets trained there;
5. the ablation campaign (a car run: the ``smoke`` campaign);
6. the same MS-NN and estimation experiments on the authors' logs when they
   are present (Table 5 on their protocol; estimation on a stand-in drive with
   the nets ``frabs train`` gives by default and with the authors' own nets).

Every seed of a run is a child of ``SeedSequence(--seed)``
(:func:`frabs.campaign.seeds.run_seed`). Everything a run writes goes into one
directory: ``results.json`` (every table as data, the paper's numbers beside ours,
no wall times so that two runs with the same seed give the same file), ``run.json``
(:mod:`frabs.paper.provenance`), figures (PNG and SVG), the trained models, the
telemetry, and ``report.html``.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np

from frabs.fileio import atomic_dir
from frabs.paper import pool
from frabs.paper.out_dir import replacement
from frabs.paper.provenance import RUN_FILE, provenance
from frabs.paper.settings import MAIN, STIFFNESS, Settings
from frabs.paper.stages import authors, beta, campaigns, drives, networks, test_drive

#: ``progress(stage, percent, detail)``: the stage in progress, the share of the run done
#: [%] and the stage's own count (``12/40 runs``, or None).
Progress = Callable[[str, float, "str | None"], None]

#: Each stage's wall time in a run [s] (measured 2026-12-25 on the quiet 2-core machine,
#: docs/notes/speed-profile.md; the authors' logs' on 2026-12-24), the weights of the run's
#: percent done: what lets the progress lines say the time left. ``ablation`` is
#: ``campaign`` for another car.
STAGE_SECONDS = {
    True: {
        "training drives": 10,
        "networks": 6,
        "ABS tuning": 1,
        "test drive": 13,
        "ablation": 7,
        "authors' logs": 30,
        "report": 1,
    },
    False: {
        "training drives": 19,
        "networks": 52,
        "ABS tuning": 1,
        "test drive": 42,
        "ablation": 22,
        "authors' logs": 63,
        "report": 1,
    },
}
#: What the jobs of each stage are, in its progress line.
JOB_NAMES = {
    "training drives": "drives",
    "networks": "trainings",
    "test drive": "runs",
    "authors' logs": "trainings",
}


def stages_of(settings: Settings) -> list[str]:
    """The stages of a run in order: the authors' logs only when the run has them (a run
    for another car has none, and a campaign for its ablation)."""
    names = ["training drives", "networks", "ABS tuning", "test drive", "ablation"]
    if settings.for_car:
        names[-1] = "campaign"
    if settings.with_authors:
        names.append("authors' logs")
    return [*names, "report"]


class RunProgress:
    """A run's progress in percent of its expected wall time: each stage weighs its
    :data:`STAGE_SECONDS`, and moves with its jobs as they finish (:func:`pool.counting`)."""

    def __init__(self, settings: Settings, report: Progress) -> None:
        seconds = STAGE_SECONDS[settings.quick]
        self.names = stages_of(settings)
        self.weights = [seconds["ablation" if n == "campaign" else n] for n in self.names]
        self.report = report
        self.current = 0
        self.done = 0.0

    def _percent(self, within: float) -> float:
        before = sum(self.weights[: self.current])
        percent = 100.0 * (before + self.weights[self.current] * within) / sum(self.weights)
        self.done = max(self.done, percent)  # a second map in a stage never moves it back
        return self.done

    def stage(self, name: str) -> None:
        """Stage ``name`` starts."""
        self.current = self.names.index(name)
        where = f"stage {self.current + 1} of {len(self.names)}"
        self.report(name, self._percent(0.0), where)

    def within(self, done: float, total: float, what: str | None = None) -> None:
        """``done`` of the stage's ``total`` jobs (``what``: their name) have finished."""
        name = self.names[self.current]
        what = what or JOB_NAMES.get(name, "steps")
        where = f"stage {self.current + 1} of {len(self.names)}: {done:g}/{total:g} {what}"
        self.report(name, self._percent(done / total if total else 1.0), where)

    def finished(self) -> None:
        """The run is complete."""
        self.done = 100.0
        self.report("done", 100.0, None)


def reproduce(
    out: Path, settings: Settings, progress: Progress | None = None, *, force: bool = False
) -> dict[str, Any]:
    """Run every stage; write the directory; return the results and the wall time.

    The run is built in a hidden sibling directory and moved to ``out`` only when
    complete (:func:`frabs.fileio.atomic_dir`), so a failed or killed run leaves no
    half-written ``out``. An existing ``out`` is replaced only if it is an earlier run's
    directory, and a full run by a quick one only with ``force``
    (:func:`frabs.paper.out_dir.replacement`).
    """
    replacement(out, settings, force=force)
    with atomic_dir(out) as stage:
        return _run(stage, settings, progress or (lambda step, done, total: None))


def _run(out: Path, settings: Settings, report: Progress) -> dict[str, Any]:
    from frabs._jit import compile_notice
    from frabs.paper import claims
    from frabs.report import build
    from frabs.sim import entries
    from frabs.sim.simulator import warm_up

    start = time.perf_counter()
    progress = RunProgress(settings, report)
    run = provenance(settings)  # at the start: the code and the moment the run began
    results: dict[str, Any] = {
        "settings": {
            "seed": settings.seed,
            "quick": settings.quick,
            "epochs": settings.epochs,
            "road_arch": settings.road_arch,
        }
    }
    if settings.for_car:
        car = settings.the_car
        results["car"] = {**car.identity(), "label": car.label, "source": car.vehicle_source}
    progress.stage("training drives")
    with (
        pool.shared(settings.workers),  # spawned first: the workers import meanwhile
        pool.counting(progress.within),  # each stage's jobs move its share
    ):
        # compiled (or loaded) once, before the workers load them: the controllers' entries
        # on a worker, beside the loop here (two compiles at once on a cold cache)
        loaded = pool.submit(entries.load_all)
        with compile_notice("the simulation loop"):
            warm_up()
        with compile_notice("kernels"):  # those the stages need
            _stages(out, settings, progress, results, loaded)
        progress.stage("report")
        results["skipped"] = skipped(settings)
        _observability_figure(out, results)  # rendered on a worker meanwhile
        results["claims"] = claims.build(results)
        clean = _jsonable(results)
        (out / "results.json").write_text(json.dumps(clean, indent=1, sort_keys=True) + "\n")
        (out / RUN_FILE).write_text(json.dumps(run, indent=1, sort_keys=True) + "\n")
    build.write_report(out, clean, run)  # after every figure is saved: it embeds them
    progress.finished()
    return {"results": clean, "wall_s": time.perf_counter() - start}


def _stages(
    out: Path, settings: Settings, progress: RunProgress, results: dict, loaded: Future
) -> None:
    """Every stage in order, each writing its section of ``results``; ``loaded`` is done
    when the controllers' entries are compiled (the drives and the trainings run none)."""
    data = drives.run(settings, out)
    results["training"] = data["rows"]
    progress.stage("networks")
    results["networks"] = networks.run(settings, out, data)
    loaded.result()
    progress.stage("ABS tuning")
    table, search = beta.table(  # the search moves the bar within its stage
        settings, out, lambda done, total: progress.within(done, total, "candidates")
    )
    results["abs"] = beta.run(settings, out, table)
    if search is not None:
        results["abs"]["search"] = search
    progress.stage("test drive")
    results["test_drive"] = test_drive.run(settings, out, results["networks"], table)
    if settings.for_car:
        progress.stage("campaign")
        results["campaign"] = campaigns.car_campaign(settings, out, results["networks"])
    else:
        progress.stage("ablation")
        results["ablation"] = campaigns.ablation(settings, out, results["networks"])
    if settings.with_authors:
        progress.stage("authors' logs")
        results["authors"] = authors.run(settings, out)
        if results["authors"] is not None:
            results["authors"]["observability"] = authors.observe(settings, out)


def skipped(settings: Settings) -> list[dict[str, str]]:
    """The sections this run left out, and why (the report shows them; their claims are not
    counted)."""
    if settings.for_car or settings.authors:
        return []
    return [
        {
            "section": "The authors' logs",
            "why": "their logs were not found (--authors DIR, $FRABS_AUTHORS, or "
            "../shared/data/authors from the working directory); Table 5 on their protocol, "
            "the estimation on their stand-in drive and the observability on their car are "
            "not in this run",
        }
    ]


def _observability_figure(out: Path, results: dict) -> None:
    """The nets' separation by peak usage: our car, the slip-stiffness roads, their car."""
    from frabs import plots

    panels = {}
    found = results["test_drive"]["observability"]
    titles = {MAIN: "our car", STIFFNESS: "our car, roads that also scale the slip stiffness"}
    for world, data in found.items():
        panels[titles[world]] = data
    authors_found = (results.get("authors") or {}).get("observability")
    if authors_found:
        panels["the authors' car (their logs)"] = authors_found
    pool.save_figure(
        plots.observability(panels), out / "figures" / "fig_observability", ("png", "svg")
    )


def _jsonable(value: Any) -> Any:
    """Plain JSON data: numpy scalars as numbers, floats rounded to 6 decimals, NaN as None."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        value = float(value)
        return round(value, 6) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value
