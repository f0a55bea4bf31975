"""What the authors' public selection script computes, re-implemented for comparison only.

The paper's code (``online_friction_estimation.py`` in the public repository
tonegas/nnodely-applications, folder ``vehicle/road_friction_aware_ABS``)
differs from the paper's equations in ways that frabs does **not** follow
(``docs/estimation.md``). This module re-implements that behaviour from its
description so that the two can be compared on the same predictions; the
estimator never uses it.

1. **Time alignment.** The nets' outputs start at the first full window
   (sample ``n - 1`` of the log), the measured accelerations at sample 0, and
   the script pairs them index by index: the prediction for sample
   ``k + n - 1`` is compared with the measurement of sample ``k``, one
   ``n - 1 = 9`` samples (0.45 s) older. The selection ``k`` is plotted at
   the time of sample ``k``.
2. **Evidence.** ``exp(-e**2 / 2 * sigma**2)``, i.e. ``exp(-e^2 sigma^2 / 2)``
   instead of eq. (9b) ``exp(-e^2 / (2 sigma^2))``: with ``sigma = 0.1758``
   an error of 1 m/s^2 gives 0.985 instead of 2e-7, so every model has an
   evidence near 1.
3. **MSPRT.** The salience is the mean evidence since the last decision
   (at most ``N`` samples); whenever the largest likelihood reaches the
   threshold (``>=``), its model is selected *and the evidence history is
   cleared*; the thresholds are ``sigma = 0.1758``, ``N = 10``,
   ``L_th = 0.2545`` (Table 2 rounds them to 0.18, 10 and 0.26).
"""

from __future__ import annotations

import numpy as np

#: The script's constants: sigma_evidence, max_window_size, threshold.
SCRIPT_SIGMA, SCRIPT_WINDOW, SCRIPT_THRESHOLD = 0.1758, 10, 0.2545


def script_selection(
    pred: np.ndarray,
    acc: np.ndarray,
    n: int,
    *,
    method: str = "msprt",
    sigma: float = SCRIPT_SIGMA,
    window: int = SCRIPT_WINDOW,
    threshold: float = SCRIPT_THRESHOLD,
    initial: int = 0,
) -> np.ndarray:
    """The selection sequence of the authors' script, one index per log sample.

    Parameters
    ----------
    pred : ndarray, shape (S, Q)
        Prediction of each net for every sample, aligned as frabs aligns them
        (row ``k``: window ending at sample ``k``) [m/s^2].
    acc : ndarray, shape (S,)
        Measured acceleration [m/s^2].
    n : int
        Window length of the nets (the script drops the first ``n - 1`` outputs).
    method : {"msprt", "wta"}
        Which of the script's two loops.
    sigma, window, threshold
        The script's constants.
    initial : int
        Index selected first (the script starts with 0, the dry net).

    Returns
    -------
    ndarray of int, shape (S,)
        Selection at each sample as the script plots it; the last ``n - 1``
        samples, which the script never reaches, hold its last selection.
    """
    pred = np.asarray(pred, dtype=float)
    acc = np.asarray(acc, dtype=float)
    S, q = pred.shape
    count = S - (n - 1)
    out = np.full(S, initial, dtype=np.int64)
    history = np.zeros((q, window))
    filled = 1
    current = initial
    for i in range(count):
        error = np.abs(acc[i] - pred[i + n - 1])  # a measurement n - 1 samples older
        evidence = np.exp(-(error**2) / 2 * sigma**2)  # the script's precedence
        if method == "wta":
            current = int(np.argmax(evidence))
        else:
            history[:, (filled - 1) % window] = evidence
            salience = history[:, :filled].mean(axis=1)
            likelihood = np.exp(salience - np.log(np.sum(np.exp(salience))))
            if likelihood.max() >= threshold:
                current = int(np.argmax(likelihood))
                history[:] = 0.0
                filled = 1
            else:
                filled = min(window, filled + 1)
        out[i] = current
    out[count:] = current
    return out
