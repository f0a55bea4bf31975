"""The generated C's step time against the C of another git revision, in the same run.

Builds ``frabs_abs.c`` twice for the same road models: from this tree (kernels translated
by :mod:`numba2c`) and from git revision ``--rev`` (its ``src`` extracted
into a temporary directory and generated there in a subprocess; before the translator,
its kernels were written by hand). Both are compiled with the same harness and flags
(``gcc -std=c99 -O2 ...``) and time ``frabs_step`` on the same recorded ``test`` drive,
alternating, ``--rounds`` times. Prints, per build, the best over the rounds of the
median µs of a full step (a step in which the estimator runs: the Q nets, the MSPRT, the
four ABS state machines) and of an ABS-only step, the ratios, and whether the two builds
gave the same outputs on every step. Usage::

    python benchmarks/bench_py2c.py --rev bab46f5 [--models D W S I] [--rounds 7] [--json]

Without ``--models`` four ``msnn`` road models are trained for 5 epochs (seeded): the
weights do not change the cost.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

import numpy as np

_GENERATE = """
import json, sys
from frabs.deploy.c_codegen import generate_c
source = generate_c(sys.argv[1:])
json.dump({"header": source.header, "source": source.source, "info": source.info}, sys.stdout)
"""


def source_at(rev: str, models: list[str], work: Path):
    """The CSource that revision ``rev`` generates for ``models``."""
    from frabs.deploy.c_codegen import CSource

    root = Path(__file__).resolve().parents[1]
    archive = subprocess.run(
        ["git", "archive", rev, "src"], cwd=root, capture_output=True, check=True
    ).stdout
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(work, filter="data")
    env = {**os.environ, "PYTHONPATH": str(work / "src")}
    run = subprocess.run(
        [sys.executable, "-c", _GENERATE, *models], env=env, capture_output=True, text=True
    )
    if run.returncode != 0:
        raise SystemExit(f"generating the C of {rev} failed: {run.stderr.strip()[-500:]}")
    data = json.loads(run.stdout)
    return CSource(data["header"], data["source"], data["info"], np.zeros(0), np.zeros(0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rev", required=True, help="the git revision to compare with")
    parser.add_argument("--models", nargs=4, type=Path, help="road models (default: trained)")
    parser.add_argument("--rounds", type=int, default=7, help="alternating timing rounds")
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = parser.parse_args()

    from frabs import scenarios
    from frabs.deploy.c_codegen import generate_c
    from frabs.deploy.c_runtime import CStack
    from frabs.deploy.replay import record
    from frabs.paper.msnn_benchmark import road_models
    from frabs.sim.controllers import make_controller

    with tempfile.TemporaryDirectory(prefix="frabs-bench-py2c-") as tmp:
        models = args.models or road_models(Path(tmp) / "models", "msnn", epochs=5)
        models = [str(m) for m in models]
        builds = {"generated": CStack(generate_c(models))}
        builds[args.rev] = CStack(source_at(args.rev, models, Path(tmp) / "old"))
        drive = record(scenarios.load("test"), make_controller("adaptive", models=models), seed=0)
    rows = np.arange(drive.meas.shape[0])
    full = (rows > 0) & (rows % builds["generated"].steps_per_ts == 0)
    best = {name: {"full": np.inf, "abs_only": np.inf} for name in builds}
    for r in range(args.rounds):
        order = list(builds) if r % 2 == 0 else list(builds)[::-1]
        for name in order:
            ns, _, _ = builds[name].time_steps(drive.meas, drive.requested, passes=1)
            best[name]["full"] = min(best[name]["full"], float(np.median(ns[0, full])) / 1e3)
            best[name]["abs_only"] = min(
                best[name]["abs_only"], float(np.median(ns[0, ~full])) / 1e3
            )
    outputs = [b.replay(drive.meas, drive.requested) for b in builds.values()]
    result = {
        "rev": args.rev,
        "rounds": args.rounds,
        "full_steps": int(full.sum()),
        "step_us": best,
        "ratio_full": best["generated"]["full"] / best[args.rev]["full"],
        "ratio_abs_only": best["generated"]["abs_only"] / best[args.rev]["abs_only"],
        "same_outputs": bool(np.array_equal(outputs[0], outputs[1], equal_nan=True)),
    }
    if args.json:
        print(json.dumps(result))
        return
    print(f"frabs_step, median µs, best of {args.rounds} alternating rounds")
    print(f"{'build':<12}{'full step':>11}{'ABS only':>10}")
    for name, row in best.items():
        print(f"{name:<12}{row['full']:11.3f}{row['abs_only']:10.3f}")
    print(
        f"generated / {args.rev}: {result['ratio_full']:.2f} (full), "
        f"{result['ratio_abs_only']:.2f} (ABS only); same outputs on every step: "
        f"{'yes' if result['same_outputs'] else 'no'}"
    )


if __name__ == "__main__":
    main()
