"""Accuracy metrics of Sec. VI-D: RMSE and the fraction of variance unexplained."""

from __future__ import annotations

import numpy as np


def rmse(acc: np.ndarray, acc_pred: np.ndarray) -> float:
    """Root mean square error ``sqrt(mean((a - a_hat)^2))`` [m/s^2]."""
    acc = np.asarray(acc, dtype=float)
    acc_pred = np.asarray(acc_pred, dtype=float)
    if acc.size == 0:
        return float("nan")
    return float(np.sqrt(np.mean((acc - acc_pred) ** 2)))


def fvu(acc: np.ndarray, acc_pred: np.ndarray) -> float:
    """Fraction of variance unexplained ``var(a - a_hat) / var(a)`` [-] (footnote 2).

    NaN when the measured acceleration has no variance.
    """
    acc = np.asarray(acc, dtype=float)
    acc_pred = np.asarray(acc_pred, dtype=float)
    if acc.size == 0:
        return float("nan")
    total = float(np.var(acc))
    if total <= 0.0:
        return float("nan")
    return float(np.var(acc - acc_pred) / total)


def scores(acc: np.ndarray, acc_pred: np.ndarray) -> dict[str, float | int]:
    """``{"rmse", "fvu", "samples"}``."""
    return {"rmse": rmse(acc, acc_pred), "fvu": fvu(acc, acc_pred), "samples": int(np.size(acc))}
