"""Where one training of each architecture spends its time: fixed cost and per epoch.

Run::

    python benchmarks/profile_train.py --data DRIVE.parquet [--arch ...] [--epochs 200]
        [--repeat 3]

Trains each architecture once on ``DRIVE`` (after one short warm-up training, so that the
imports and torch's first calls are not counted) with the parts of the training loop
wrapped by timers, and prints per training the fixed cost (reading the drive, the
windows, the features as tensors, the scores and the saved files) and per epoch the
shuffle, the weights (``FlatParams.refresh`` and ``fast_weights``), the forward and
backward passes, storing the scalar gradients, the raw parameters' gradient, the Adam
step and the rest (the loss, the loop's own Python). The timers add about 0.1 us per
wrapped call. Of ``--repeat`` trainings of an architecture, the fastest one is shown.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from frabs.msnn import ARCHITECTURES, TrainOptions
from frabs.msnn import training as training_module
from frabs.msnn.training import _Loop, train

TIMES: dict[str, float] = defaultdict(float)


def _timed(name: str, fn):
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            TIMES[name] += time.perf_counter() - start

    return wrapper


class _TimedLoop(_Loop):
    """The training loop with its parts timed (the loop's code unchanged)."""

    def __init__(self, impl, params, *args):
        start = time.perf_counter()
        super().__init__(impl, params, *args)
        TIMES["features"] += time.perf_counter() - start
        for name in ("forward", "backward"):
            setattr(impl, name, _timed(name, getattr(impl, name)))
        for name in ("refresh", "fast_weights", "set_scalar_grads", "theta_grad"):
            setattr(params, name, _timed(name, getattr(params, name)))
        self.optimizer.step = _timed("adam", self.optimizer.step)

    def epoch(self, generator) -> float:
        import torch

        start = time.perf_counter()
        perm = torch.randperm(int(self.y.shape[0]), generator=torch.Generator().manual_seed(0))
        for name, v in self.X.items():  # the shuffle's copies, timed alone
            torch.index_select(v, 0, perm, out=self.shuffled[name])
        TIMES["shuffle"] += time.perf_counter() - start
        start = time.perf_counter()
        out = super().epoch(generator)
        TIMES["epoch"] += time.perf_counter() - start
        return out


def profile(data: Path, arch: str, epochs: int) -> dict[str, float]:
    """Seconds per part of one training (fixed parts per training, the rest per epoch)."""
    TIMES.clear()
    originals = {
        name: getattr(training_module, name)
        for name in ("read_telemetry", "windows_from_telemetry", "_result")
    }
    for name, fn in originals.items():
        setattr(training_module, name, _timed(name, fn))
    training_module._Loop = _TimedLoop
    try:
        start = time.perf_counter()
        result = train([data], arch, TrainOptions(road="dry", epochs=epochs, seed=1))
        with tempfile.TemporaryDirectory() as tmp:
            save = time.perf_counter()
            result.model.save(Path(tmp) / "net")
            TIMES["save"] = time.perf_counter() - save
        TIMES["total"] = time.perf_counter() - start
    finally:
        for name, fn in originals.items():
            setattr(training_module, name, fn)
        training_module._Loop = _Loop
    return dict(TIMES)


PER_EPOCH = ("refresh", "fast_weights", "forward", "backward", "set_scalar_grads")
PER_EPOCH += ("theta_grad", "adam")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="a training drive")
    parser.add_argument("--arch", nargs="+", default=list(ARCHITECTURES))
    parser.add_argument("--epochs", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    train([args.data], "msnn18", TrainOptions(epochs=1))  # imports and first calls
    print(
        "| arch | total [s] | read [ms] | windows [ms] | features [ms] | scores [ms] "
        "| save [ms] | epoch [ms] | shuffle | " + " | ".join(PER_EPOCH) + " | rest |"
    )
    print("|---" * (10 + len(PER_EPOCH)) + "|")
    for arch in args.arch:
        runs = [profile(args.data, arch, args.epochs) for _ in range(args.repeat)]
        t = min(runs, key=lambda run: run["total"])
        ms = {k: 1e3 * v for k, v in t.items()}
        epoch = ms["epoch"] / args.epochs  # the timed shuffle is outside ms["epoch"]
        parts = [ms.get(k, 0.0) / args.epochs for k in PER_EPOCH]
        shuffle = ms["shuffle"] / args.epochs
        rest = epoch - sum(parts) - shuffle
        fixed = (ms["read_telemetry"], ms["windows_from_telemetry"], ms["features"])
        row = [f"{t['total']:.2f}", *(f"{v:.0f}" for v in fixed)]
        row += [f"{ms['_result']:.0f}", f"{ms['save']:.0f}", f"{epoch:.2f}"]
        row += [f"{v:.2f}" for v in (shuffle, *parts, rest)]
        print(f"| {arch} | " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
