"""Every speed figure of frabs, for this tree and a baseline commit, measured in the same run.

Run::

    python benchmarks/bench_all.py --baseline COMMIT [--repeat 3] [--nets DIR]
        [--campaign-stops 100] [--quick] [--full] [--edit-rule] [--only WORDS] [--keep DIR]

The baseline is checked out into a temporary git worktree with its own virtual
environment (the system site-packages, and that worktree installed editable, with no
download); both trees are then measured one after the other by the same measuring code
(this file and :mod:`first_contact`, run with each tree's Python), best of ``--repeat``.
The machine's speed moves by 2x from day to day: the ratio new/baseline, taken minutes
apart, is what holds. Each tree first runs one simulation so that its loop is compiled
before anything is timed (a fresh worktree compiles it: minutes); other kernels a
figure needs compile on its first repetition, which ``--repeat 2`` or more leaves out.

Figures:

* first contact: ``frabs --help`` and ``frabs simulate --road mars`` (refused), wall time
  of the whole process [s];
* the simulator's real-time factor on the ``test`` drive (``frabs simulate --scenario test
  --abs dry``) [x];
* the Gymnasium environment's steps per second (``benchmarks/bench_gym.py``, frame skip 1);
* with ``--nets DIR`` (the nets ``m-dry m-wet m-snow m-ice``): one full adaptive step
  (Q nets + MSPRT + four FSMs) called from Python, timed in compiled code as the loop calls
  it (NaN for a tree whose ``frabs bench`` lacks that figure) and in the generated C
  (``frabs bench``) [us], and ``frabs campaign --spec standard`` with ``--campaign-stops``
  stops and the spec's 8 modes [s];
* with ``--quick`` and ``--full``: ``frabs reproduce --quick`` and the full run [s];
* with ``--edit-rule`` (and ``--nets``): the first ``frabs simulate --v0 5 --abs adaptive``,
  the controller that runs the rule, after an edit of one constant of one rule
  (``PEAK_DELAY`` of ``abs/peak.py`` set to a value no run had before, in a copy of the
  tree's sources put first on ``PYTHONPATH``): what recompiles then [s]. The kernels
  compiled for the edited copy are removed from the cache afterwards.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
ROADS = ("dry", "wet", "snow", "ice")


def baseline_tree(commit: str, where: Path) -> Path:
    """``commit`` checked out at ``where/tree`` with a venv at ``where/venv``; its Python
    (an earlier run's, kept with ``--keep``, is used again)."""
    tree, venv = where / "tree", where / "venv"
    python = venv / "bin" / "python"
    if python.exists() and tree.is_dir():
        return python
    if not tree.is_dir():
        subprocess.run(
            ["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree), commit],
            check=True,
            capture_output=True,
        )
    base = getattr(sys, "_base_executable", sys.executable)  # not this venv's own Python
    subprocess.run(  # without pip: the system's pip and setuptools do the install
        [base, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)], check=True
    )
    subprocess.run(
        [str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation"]
        + ["--no-index", "-e", str(tree)],
        check=True,
    )
    return python


def remove_tree(where: Path) -> None:
    """The baseline's worktree, unregistered from git."""
    subprocess.run(
        ["git", "-C", str(REPO), "worktree", "remove", "--force", str(where / "tree")],
        capture_output=True,
    )


class Tree:
    """One tree under measurement: its Python, run in an empty working directory."""

    def __init__(self, name: str, python: Path, work: Path, root: Path) -> None:
        self.name = name
        self.root = root  # the tree's checkout
        self.python = str(python)
        self.work = work / name
        self.work.mkdir(parents=True, exist_ok=True)
        self.env = dict(os.environ, FRABS_PROGRESS="off")
        self.env["PATH"] = f"{Path(python).parent}{os.pathsep}{os.environ.get('PATH', '')}"
        self.env.pop("PYTHONPATH", None)
        self.repetition = 0

    def run(self, *args: str, env: dict | None = None, refused: bool = False) -> tuple[float, str]:
        """Wall time [s] and stdout of ``python ARGS``; an exit other than 0 (2, a refusal,
        with ``refused``) stops the benchmark."""
        start = time.perf_counter()
        done = subprocess.run(
            [self.python, *args], capture_output=True, text=True, cwd=self.work,
            env=env or self.env,
        )  # fmt: skip
        wall = time.perf_counter() - start
        if done.returncode != (2 if refused else 0):
            raise SystemExit(f"{self.name}: {' '.join(args)} failed:\n{done.stderr[-2000:]}")
        return wall, done.stdout

    def frabs_json(self, *args: str) -> tuple[float, dict]:
        wall, out = self.run("-m", "frabs", *args, "--json")
        return wall, json.loads(out.strip().splitlines()[-1])


def _nets(nets: Path) -> list[str]:
    return ["--models", *(str(nets / f"m-{road}") for road in ROADS)]


def figures(args: argparse.Namespace) -> dict[str, tuple[str, bool, Callable[[Tree], float]]]:
    """name -> (unit, higher is better, measure(tree))."""
    out: dict[str, tuple[str, bool, Callable[[Tree], float]]] = {
        "frabs --help [s]": ("s", False, lambda t: t.run("-m", "frabs", "--help")[0]),
        "frabs simulate --road mars (refused) [s]": (
            "s",
            False,
            lambda t: t.run("-m", "frabs", "simulate", "--road", "mars", refused=True)[0],
        ),
        "simulator real-time factor, test drive, dry ABS [x]": (
            "x",
            True,
            lambda t: t.frabs_json("simulate", "--scenario", "test", "--abs", "dry")[1][
                "real_time_factor"
            ],
        ),
        "gym env steps/s (frame skip 1)": ("1/s", True, _gym),
    }
    if args.nets is not None:
        out["adaptive step from Python (numba) [us]"] = (
            "us",
            False,
            lambda t: _bench(t, args.nets)["step_us_python"],
        )
        out["adaptive step, numba timed compiled [us]"] = (
            "us",
            False,
            lambda t: _bench(t, args.nets).get("step_us_numba", float("nan")),  # NaN: not there
        )
        out["adaptive step, generated C [us]"] = (
            "us",
            False,
            lambda t: _bench(t, args.nets)["step_us_c"],
        )
        stops = args.campaign_stops
        out[f"campaign standard, {stops} stops x 8 modes [s]"] = (
            "s",
            False,
            lambda t: _campaign(t, args.nets, stops),
        )
    if args.quick:
        out["reproduce --quick [s]"] = ("s", False, lambda t: _reproduce(t, quick=True))
    if args.full:
        out["reproduce (full) [s]"] = ("s", False, lambda t: _reproduce(t, quick=False))
    if args.edit_rule:
        if args.nets is None:
            raise SystemExit("--edit-rule needs --nets: the adaptive ABS runs the edited rule")
        out["adaptive simulate after an edit of one rule [s]"] = (
            "s",
            False,
            lambda t: _edit_rule(t, args.nets),
        )
    return out


def _edit_rule(tree: Tree, nets: Path) -> float:
    """Wall time of the first adaptive simulate after an edit of one rule's constant."""
    from frabs._jit import cache_root

    copy = tree.work / "edited"
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(tree.root / "src", copy, ignore=shutil.ignore_patterns("__pycache__"))
    rule = copy / "frabs" / "abs" / "peak.py"
    value = 0.02 + (time.time_ns() % 10**6) * 1e-12  # a source no run compiled before
    text, found = re.subn(r"(?m)^PEAK_DELAY = .*$", f"PEAK_DELAY = {value!r}", rule.read_text())
    if found != 1:
        raise SystemExit(f"{tree.name}: no PEAK_DELAY in {rule}")
    rule.write_text(text)
    env = dict(tree.env, PYTHONPATH=str(copy))
    root = cache_root()
    before = set(root.iterdir()) if root.is_dir() else set()
    try:
        wall, _ = tree.run(
            "-m",
            "frabs",
            "simulate",
            "--v0",
            "5",
            "--abs",
            "adaptive",
            *_nets(nets),
            env=env,
        )
    finally:
        for made in set(root.iterdir()) - before:
            shutil.rmtree(made, ignore_errors=True)
        shutil.rmtree(copy, ignore_errors=True)
    return wall


def _gym(tree: Tree) -> float:
    _, out = tree.run(str(HERE / "bench_gym.py"), "--steps", "5000", "--rounds", "1", "--json")
    rates = json.loads(out.strip().splitlines()[-1])
    return max(v for k, v in rates.items() if k.endswith("frame_skip=1"))


_BENCH: dict[tuple[str, int], dict] = {}


def _bench(tree: Tree, nets: Path) -> dict:
    """``frabs bench`` once per tree and repetition (the step figures come from one run)."""
    key = (tree.name, tree.repetition)
    if key not in _BENCH:
        _BENCH[key] = tree.frabs_json("bench", *_nets(nets), "--steps", "100")[1]
    return _BENCH[key]


def _campaign(tree: Tree, nets: Path, stops: int) -> float:
    out = tree.work / f"standard-{stops}.parquet"
    wall, _ = tree.frabs_json(
        "campaign", "--spec", "standard", "--scenarios", str(stops), *_nets(nets),
        "--out", str(out), "--force",
    )  # fmt: skip
    return wall


def _reproduce(tree: Tree, quick: bool) -> float:
    out = tree.work / ("quick" if quick else "full")
    wall, _ = tree.frabs_json("reproduce", "--out", str(out), *(["--quick"] if quick else []))
    return wall


def measure(trees: list[Tree], args: argparse.Namespace) -> dict[str, dict[str, float]]:
    """Best of ``--repeat`` of every figure for every tree; the trees alternate within a
    repetition so that a change of the machine's load falls on both."""
    table = figures(args)
    if args.only:
        words = [w.strip() for w in args.only.split(",") if w.strip()]
        table = {name: v for name, v in table.items() if any(w in name for w in words)}
    best: dict[str, dict[str, float]] = {name: {} for name in table}
    for repetition in range(args.repeat):
        for name, (_, higher, fn) in table.items():
            for tree in trees:
                tree.repetition = repetition
                value = fn(tree)
                kept = best[name].get(tree.name)
                better = kept is None or (value > kept if higher else value < kept)
                best[name][tree.name] = value if better else kept
                print(f"  {tree.name:8s} {name}: {value:.4g}", file=sys.stderr, flush=True)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="commit to compare with")
    parser.add_argument("--repeat", type=int, default=3, help="best of N")
    parser.add_argument("--nets", type=Path, help="folder of the nets m-dry .. m-ice")
    parser.add_argument("--campaign-stops", type=int, default=100)
    parser.add_argument("--quick", action="store_true", help="also frabs reproduce --quick")
    parser.add_argument("--full", action="store_true", help="also the full frabs reproduce")
    parser.add_argument(
        "--edit-rule", action="store_true", help="also simulate after an edit of one rule"
    )
    parser.add_argument(
        "--only", help="comma-separated words: measure only the figures whose name has one"
    )
    parser.add_argument("--keep", type=Path, help="keep the baseline tree and outputs here")
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = parser.parse_args()
    work = args.keep or Path(tempfile.mkdtemp(prefix="frabs-bench-"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"baseline {args.baseline}: worktree and venv in {work}", file=sys.stderr)
    try:
        base_python = baseline_tree(args.baseline, work / "baseline")
        base = Tree("baseline", base_python, work / "runs", work / "baseline" / "tree")
        new = Tree("new", Path(sys.executable), work / "runs", REPO)
        for tree in (new, base):
            print(f"{tree.name}: compiling its kernels if not cached", file=sys.stderr)
            tree.run("-m", "frabs", "simulate", "--v0", "5")
        start_load = os.getloadavg()[0]
        best = measure([new, base], args)
        loads = (start_load, os.getloadavg()[0])
    finally:
        if args.keep is None:
            remove_tree(work / "baseline")
    rows = {
        name: {**values, "ratio": values["new"] / values["baseline"]}
        for name, values in best.items()
    }
    if args.json:
        print(json.dumps({"baseline": args.baseline, "load": loads, "figures": rows}))
        return
    print(f"best of {args.repeat}; load {loads[0]:.1f} at the start, {loads[1]:.1f} at the end")
    print(f"{'figure':56s} {'new':>10s} {'baseline':>10s} {'new/base':>9s}")
    for name, row in rows.items():
        print(f"{name:56s} {row['new']:10.4g} {row['baseline']:10.4g} {row['ratio']:9.3f}")


if __name__ == "__main__":
    main()
