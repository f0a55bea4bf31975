"""Stage 4: the test drive over seed pairs in every world (:mod:`frabs.paper.sweep`).

Table 4 of the figure run (pair 0, 0) and over the pairs, what each braking starts with,
the probes; WTA and MSPRT on the paper's scheme's own closed loop (Fig. 8a), Fig. 9, and
the nets' observability by peak usage.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from frabs import scenarios
from frabs.campaign.seeds import run_seed
from frabs.paper import published
from frabs.paper.pool import map_jobs, save_figure, submit
from frabs.paper.settings import MAIN, ROAD_MODEL, STIFFNESS, Settings, folder
from frabs.road import road_classes, road_names
from frabs.sim.simulator import simulate
from frabs.telemetry import read_telemetry

#: The controllers of the test drive's figure run besides the four standard ABS, in
#: Table 4's order.
TEST_EXTRA_MODES = ("paper", "paper-table2", "adaptive", "oracle")
#: Tolerance of the onset oracle against the oracle on the test drive [-].
ONSET_TOLERANCE = 0.01


def run(settings: Settings, out: Path, nets: dict, abs_table) -> dict[str, Any]:
    """The sweep's runs in every world, and every table and figure made from them."""
    from frabs.paper import sweep

    noise = [run_seed(settings.seed, "test", j) for j in range(settings.noise_seeds)]
    jobs = []
    for world in settings.worlds():
        jobs += sweep.jobs(
            world=world,
            nets=[[out / d for d in dirs] for dirs in nets["sweep_models"][world]],
            noise_seeds=noise,
            car=settings.the_car,
            table=abs_table,
            road_model=ROAD_MODEL[world],
            probes=world == MAIN,
            figure_dir=out / "telemetry" / folder(world),
        )
    # the longest jobs first (the estimating modes, with their 1 kHz logs), so that the
    # stage does not end on one long job while the other workers idle; results are keyed
    jobs.sort(key=lambda job: (job["models"] is None, -len(job["modes"])))
    results = map_jobs(sweep.run_job, jobs, settings.workers)
    pairs = {world: sweep.pair_runs(results, world) for world in settings.worlds()}
    figure = pairs[MAIN][(0, 0)]
    scen = scenarios.load("test")
    model_dirs = [out / d for d in nets["sweep_models"][MAIN][0]]
    modes = (*road_names(), *TEST_EXTRA_MODES, *sweep.estimating_modes()[3:])
    main = pairs[MAIN]
    # on the workers while this process makes the tables and draws the figures
    observed = submit(_observability, settings, out, nets)
    onset = submit(_paper_onset, settings, scen, abs_table, model_dirs, noise[0])
    result = {
        "table4": [_table4_row(m, figure[m], scen) for m in (*road_names(), *TEST_EXTRA_MODES)],
        "paper_table4": published.TABLE4,
        "estimation": figure["paper"]["replay"],
        "online_selection": figure["paper"]["selection"],
        "seeds": {
            "net_seeds": settings.net_seeds,
            "noise_seeds": settings.noise_seeds,
            "pairs": len(main),
        },
        "distribution": sweep.distribution(main, modes),
        "pairs": sweep.pair_table(main),
        "timeline": {m: figure[m]["starts"] for m in modes if "starts" in figure[m]},
        "starts": sweep.starts_summary(main, [m for m in modes if m not in road_names()]),
        "onset_oracle": sweep.near(main, "paper-onset-oracle", "oracle", ONSET_TOLERANCE),
        "claims": _pair_claims(main),
    }
    _figures(settings, out, figure, model_dirs, main, modes)
    if STIFFNESS in pairs:
        result[STIFFNESS] = _stiffness(settings, pairs[STIFFNESS], modes, scen, nets)
    result["paper_onset"] = onset.result()
    result["observability"] = observed.result()
    return result


def _paper_onset(settings: Settings, scen, abs_table, model_dirs, seed: int) -> dict[str, Any]:
    """The published scheme with the paper's engagement: the logic from the brake onset."""
    from frabs.abs.knowledge import ControllerKnowledge
    from frabs.sim.controllers import make_controller

    car = settings.the_car
    onset = simulate(
        scen,
        car.plant(),
        controller=make_controller(
            "paper",
            ControllerKnowledge.of_car(car),
            dataclasses.replace(abs_table, engagement="onset"),
            models=model_dirs,
        ),
        seed=seed,
    )
    return {
        "total_m": onset.braking_distance_m,
        "wheel_lock": onset.wheel_lock,
        "max_slip": onset.max_slip,
    }


def _figures(settings: Settings, out: Path, figure: dict, model_dirs, main: dict, modes) -> None:
    """Fig. 9 and Fig. 8a of the figure run, and Table 4 over the seed pairs."""
    from frabs import plots
    from frabs.paper.estimation_figures import estimate_and_draw

    logs = {
        m: read_telemetry(out / "telemetry" / f"test_{m}.parquet").frame
        for m in (*road_names(), *TEST_EXTRA_MODES)
    }
    windows = [
        (e["start_s"] - 1.0, e["start_s"] + e["duration_s"] + 1.0)
        for e in figure["oracle"]["events"]
    ]
    save_figure(
        plots.abs_comparison(logs, windows, settings.the_car.vehicle.wheel_radius),
        out / "figures" / "fig9_abs",
        ("png", "svg"),
    )
    estimate_and_draw(
        model_dirs,
        read_telemetry(out / "telemetry" / "test_paper.parquet"),
        "Friction estimation on the test drive (the paper's scheme's own closed loop)",
        out / "figures" / "fig8a_estimation",
    )
    save_figure(
        plots.seed_strips(main, [m for m in modes if m in main[(0, 0)]]),
        out / "figures" / "fig_table4_seeds",
        ("png", "svg"),
    )


def _stiffness(settings: Settings, stiff: dict, modes, scen, nets: dict) -> dict[str, Any]:
    """The sweep on the road model that also scales the slip stiffness."""
    from frabs.paper import sweep

    stiff_modes = [m for m in modes if m in stiff[(0, 0)]]
    return {
        "road_model": ROAD_MODEL[STIFFNESS],
        "seeds": {
            "net_seeds": settings.stiffness_net_seeds,
            "noise_seeds": settings.noise_seeds,
            "pairs": len(stiff),
        },
        "table4": [_table4_row(m, stiff[(0, 0)][m], scen) for m in stiff_modes],
        "distribution": sweep.distribution(stiff, stiff_modes),
        "pairs": sweep.pair_table(stiff),
        "starts": sweep.starts_summary(stiff, [m for m in stiff_modes if m not in road_names()]),
        "claims": _pair_claims(stiff),
        "net_rmse": nets.get("stiffness_rmse"),
    }


def _table4_row(mode: str, run_: dict, scen) -> dict[str, Any]:
    """Table 4's row of one run summary (:func:`frabs.paper.sweep.run_summary`)."""
    row = {
        "abs": mode,
        "events": len(run_["events"]),
        "total_m": run_["total_m"],
        "max_slip": run_["max_slip"],
        "wheel_lock": run_["wheel_lock"],
    }
    for i, event in enumerate(run_["events"]):
        row[f"event{i + 1}_m"] = event["distance_m"]
        row[f"event{i + 1}_lock"] = event["lock"]
        row[f"event{i + 1}_mu"] = event["mu"]
    if "starts" in run_ and mode != "oracle":  # changes of the class the ABS brakes with
        row["switches"] = run_["switches"]
    return row


def _pair_claims(pairs: dict) -> dict[str, dict[str, int]]:
    """The paper's test-drive claims checked in every seed pair (``{"held", "of"}``); the
    fixed-beta claim once per noise seed."""
    from frabs.paper import claims
    from frabs.paper.sweep import per_pair

    out = {key: per_pair(pairs, check) for key, check in claims.pair_checks().items()}
    by_noise = {j: runs for (k, j), runs in pairs.items() if k == 0}
    out["dry_abs_locks"] = per_pair(by_noise, claims.dry_abs_locks)
    return out


def _observability(settings: Settings, out: Path, nets: dict) -> dict[str, Any]:
    """The nets' separation by peak usage on our car in each world (the first replicate's
    nets on its held-out drives and the figure run's fixed-beta test drives)."""
    from frabs.campaign.brakings import nearest_rows
    from frabs.estimation.pack import DEFAULT_SIGMA
    from frabs.msnn import load_model
    from frabs.paper import observability as obs

    mus = [c.mu for c in road_classes()]
    found = {}
    for world in settings.worlds():
        plant = dataclasses.replace(settings.the_car.plant(), road_model=ROAD_MODEL[world])
        where = out / "telemetry" / folder(world)
        files = [where / f"validation_{road}.parquet" for road in road_names()]
        files += [where / f"test_{road}.parquet" for road in road_names()]
        logs = []
        for path in files:
            tel = read_telemetry(path)
            logs.append(
                (tel, nearest_rows(tel.column("mu"), mus), obs.usage_simulated(tel.frame, plant))
            )
        models = [load_model(out / d) for d in nets["sweep_models"][world][0]]
        found[world] = obs.observe(models, logs, DEFAULT_SIGMA)
    return found
