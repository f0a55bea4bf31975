"""Seconds per training of each architecture, for this tree and a baseline commit, and
whether both trees train the same bytes.

Run::

    python benchmarks/bench_train.py --baseline COMMIT [--data DRIVE] [--repeat 3]
        [--epochs 200] [--seeds 1 2] [--arch ...] [--keep DIR]

The baseline is checked out and installed as in ``bench_all.py`` (its helpers); both
trees then run this file's ``--worker`` mode one after the other, best of ``--repeat``
(alternating, so that a change of the machine's load falls on both). A worker trains
every architecture on ``DRIVE`` (default: a ``training`` drive simulated on the dry
road) once per seed, with torch on one thread as in ``frabs reproduce``'s workers, and
saves each net; the time of a training is the whole :func:`frabs.msnn.train` call (the
drive read, the windows, the epochs, the scores), its wall time and the process's CPU
time (which the load of other jobs moves less). The nets of the two trees' first
repetition are then compared: ``weights.npz`` byte for byte, and ``model.json`` byte for
byte once the training's wall time (``training.wall_s``) and the checksum that covers it
are blanked.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ARCHS = ("msnn", "msnn-authors", "msnn-fl", "msnn18", "gpnn")  # reproduce's Table 5


def worker(data: Path, out: Path, archs: list[str], seeds: list[int], epochs: int) -> None:
    """Train and save every (arch, seed); print ``{arch: [wall, cpu]}``, the mean seconds
    per training."""
    import torch

    from frabs.msnn import TrainOptions, train

    torch.set_num_threads(1)
    train([data], "msnn18", TrainOptions(epochs=1))  # imports and torch's first calls
    seconds = {}
    for arch in archs:
        wall = cpu = 0.0
        for seed in seeds:
            start, start_cpu = time.perf_counter(), time.process_time()
            result = train([data], arch, TrainOptions(road="dry", epochs=epochs, seed=seed))
            wall += time.perf_counter() - start
            cpu += time.process_time() - start_cpu
            result.model.save(out / f"{arch}-seed{seed}")
        seconds[arch] = [wall / len(seeds), cpu / len(seeds)]
    print(json.dumps(seconds))


def comparable(net: Path) -> tuple[bytes, bytes]:
    """The bytes of ``weights.npz``, and of ``model.json`` without the wall time."""
    doc = json.loads((net / "model.json").read_text())
    doc["training"]["wall_s"] = None
    doc["weights"]["sha256"] = None
    return (net / "weights.npz").read_bytes(), json.dumps(doc, sort_keys=True).encode()


def training_drive(where: Path) -> Path:
    """A ``training`` drive on the dry road, simulated by this tree's frabs."""
    import subprocess

    path = where / "train-dry.parquet"
    if not path.exists():
        subprocess.run(
            [sys.executable, "-m", "frabs", "simulate", "--scenario", "training"]
            + ["--road", "dry", "--out", str(path)],
            check=True,
            capture_output=True,
        )
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", help="commit to compare with (e.g. main)")
    parser.add_argument("--data", type=Path, help="training drive (default: simulated)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--epochs", type=int, default=200)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--arch", nargs="+", default=list(ARCHS))
    parser.add_argument("--keep", type=Path, help="keep the baseline tree and nets here")
    parser.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    if args.worker is not None:
        worker(args.data, args.worker, args.arch, args.seeds, args.epochs)
        return
    sys.path.insert(0, str(HERE))
    from bench_all import Tree, baseline_tree, remove_tree

    with tempfile.TemporaryDirectory() as tmp:
        where = args.keep or Path(tmp)
        where.mkdir(parents=True, exist_ok=True)
        data = (args.data or training_drive(where)).resolve()
        trees = [Tree("this", Path(sys.executable), where / "work")]
        if args.baseline:
            trees.insert(0, Tree("baseline", baseline_tree(args.baseline, where), where / "work"))
        best: dict[str, dict[str, float]] = {}
        for repetition in range(args.repeat):
            for tree in trees:
                nets = tree.work / f"nets{repetition}"
                _, out = tree.run(
                    str(HERE / "bench_train.py"), "--worker", str(nets), "--data", str(data),
                    "--epochs", str(args.epochs), "--seeds", *map(str, args.seeds),
                    "--arch", *args.arch,
                )  # fmt: skip
                for arch, pair in json.loads(out.strip().splitlines()[-1]).items():
                    for kind, seconds in zip(("wall", "cpu"), pair, strict=True):
                        row = best.setdefault(f"{arch} {kind}", {})
                        row[tree.name] = min(row.get(tree.name, seconds), seconds)
        report = {"epochs": args.epochs, "seeds": args.seeds, "repeat": args.repeat}
        report["seconds_per_training"] = best
        if args.baseline:
            report["same_bytes"] = {
                arch: all(
                    comparable(trees[0].work / "nets0" / f"{arch}-seed{s}")
                    == comparable(trees[1].work / "nets0" / f"{arch}-seed{s}")
                    for s in args.seeds
                )
                for arch in args.arch
            }
            if args.keep is None:
                remove_tree(where)
    if args.json:
        print(json.dumps(report))
        return
    print(f"seconds per training (wall, and CPU of the process), {args.epochs} epochs, "
          f"best of {args.repeat}")  # fmt: skip
    print(f"{'arch':18s} {'baseline':>9s} {'this':>9s} {'ratio':>7s}  same bytes")
    for key, row in best.items():
        base = row.get("baseline")
        ratio = f"{row['this'] / base:7.3f}" if base else "      -"
        same = report.get("same_bytes", {}).get(key.split()[0], "-")
        print(f"{key:18s} {base or float('nan'):9.3f} {row['this']:9.3f} {ratio}  {same}")


if __name__ == "__main__":
    main()
