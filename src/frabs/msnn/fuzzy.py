"""Triangular fuzzy memberships and the inputs of the neuro-fuzzy local models.

The memberships psi_i of eq. (7) (Fig. 3 of the paper) are piecewise linear,
equal to 1 at their own center and 0 at the neighbouring centers, and form a
partition of unity: ``sum_i psi_i(x) = 1`` for every ``x``. Below the first
center the first membership is 1, above the last center the last one is 1
(shoulders), so the partition also holds outside the centers' range.

The local models of eqs. (6) and (8) are linear in their weights once the
memberships are evaluated, so the product ``x * psi_i(x)`` of every window
sample with every membership is a fixed feature of the data: it is computed
here once, in numpy, for training (``frabs.msnn.training``) and for the
numpy reference forward pass (``frabs.msnn.reference``) alike.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def memberships(x: np.ndarray, centers: Sequence[float]) -> np.ndarray:
    """Triangular membership values, a partition of unity (eq. 7, Fig. 3).

    Parameters
    ----------
    x : ndarray
        Normalised inputs, any shape.
    centers : sequence of float
        Strictly increasing centers ``c_0 < ... < c_{K-1}``.

    Returns
    -------
    ndarray, shape ``x.shape + (K,)``
        ``psi[..., i]`` is 1 at ``c_i``, falls linearly to 0 at ``c_{i-1}``
        and ``c_{i+1}``, and is 0 beyond them; the first and last functions
        stay at 1 below ``c_0`` and above ``c_{K-1}``. The values along the
        last axis sum to 1.
    """
    c = np.asarray(centers, dtype=float)
    x = np.asarray(x, dtype=float)
    if c.size == 1:
        return np.ones(x.shape + (1,))
    xc = np.minimum(np.maximum(x, c[0]), c[-1])[..., None]
    gap = 1.0 / np.diff(c)
    # rising edge (x - c_{i-1}) / (c_i - c_{i-1}) and falling edge (c_{i+1} - x) / (c_{i+1} - c_i);
    # the first (last) function has no rising (falling) edge: a far-away neighbour makes it >= 1
    prev = np.concatenate(([c[0] - _FAR], c[:-1]))
    nxt = np.concatenate((c[1:], [c[-1] + _FAR]))
    rising = (xc - prev) * np.concatenate(([1.0], gap))
    falling = (nxt - xc) * np.concatenate((gap, [1.0]))
    return np.maximum(np.minimum(rising, falling), 0.0)


#: Distance of the virtual neighbours of the first and last centers (their edges never bind).
_FAR = 1e6


def fuzzy_features(window: np.ndarray, scale: float, centers: Sequence[float]) -> np.ndarray:
    """Inputs of the local FIR models: ``x ⊙ psi_i(x / scale)`` (eqs. 6 and 8).

    Parameters
    ----------
    window : ndarray, shape (S, n)
        Raw input windows (brake pedal [-] or motor torque [N m]), oldest sample first.
    scale : float
        Normalisation of the membership input (Fig. 3): 1 for the pedal, the
        training maximum for the motor torque.
    centers : sequence of float
        Membership centers on the normalised input.

    Returns
    -------
    ndarray, shape (S, n, K)
        ``out[s, t, i] = window[s, t] * psi_i(window[s, t] / scale)``. The
        local model ``i`` with weights ``F[:, i]`` contributes
        ``sum_t out[s, t, i] * F[t, i]``.
    """
    window = np.asarray(window, dtype=float)
    return window[..., None] * memberships(window / scale, centers)
