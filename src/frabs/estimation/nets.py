import frabs._jit  # noqa: F401, I001  (first: numba cache keyed by each module's sources)
import math

import numba as nb

from frabs.estimation.layout import (
    ARCH_GPNN,
    ARCH_MSNN,
    ARCH_MSNN18,
    ARCH_MSNN_AUTHORS,
    ARCH_MSNN_FL,
    NF,
)

__doc__ = """Compiled forward passes of the saved architectures, one sample at a time.

Each kernel reads a net block of the parameter array ``ep`` (layout
:class:`frabs.estimation.layout.NF`, filled by
:func:`frabs.estimation.pack.pack_net`) and the input windows straight from
the estimator's ring buffers in ``es``, and returns the predicted
longitudinal acceleration [m/s^2]. They transcribe
:func:`frabs.msnn.reference.predict_numpy` (the float64 specification of the
PyTorch forward pass) and match it to better than 1e-9 m/s^2 (tested to
1e-6): no torch, no numpy temporaries, no allocation.

Ring buffers: ``es[at + j]``, ``j = 0 .. ring-1``; the window of a net with
``n`` taps, oldest first, is ``j = start, start + 1, ...`` modulo ``ring``.
:func:`net_predict` first writes the windows divided by the net's input scales into
scratch of ``es`` (``work_at``), so that the neuron loops read each quotient instead of
dividing again: the same numbers, bit for bit. Every kernel is inlined into its caller
(numba's ``inline="always"``, which the C translator turns into always-inline functions).
"""

#: Distance of the virtual outer neighbours of the first and last membership centers
#: (``frabs.msnn.fuzzy._FAR``): their edges never bind.
_FAR = 1e6

#: Demand-to-limit ratio clipped before the smooth limit (``frabs.msnn.reference.LIMIT_X_MAX``).
_LIMIT_X_MAX = 1e4


@nb.njit(cache=True, _nrt=False, inline="always")
def membership(ep, centers_at, count, x, i):
    """Triangular membership ``psi_i(x)`` of eq. (7) (Fig. 3), a partition of unity.

    Parameters
    ----------
    ep : ndarray of float64
        Parameter array; the ``count`` centers start at ``ep[centers_at]``.
    centers_at, count : int
        Where the strictly increasing centers are, and how many.
    x : float
        Normalised input (pedal, or motor torque over its training maximum).
    i : int
        Membership index.

    Returns
    -------
    float
        1 at center ``i``, linear to 0 at its neighbours, 0 beyond; the first
        and last functions are 1 outside the centers' range
        (:func:`frabs.msnn.fuzzy.memberships`).
    """
    if count == 1:
        return 1.0
    c0 = ep[centers_at]
    clast = ep[centers_at + count - 1]
    xc = min(max(x, c0), clast)
    ci = ep[centers_at + i]
    if i == 0:
        rising = xc - (c0 - _FAR)
    else:
        rising = (xc - ep[centers_at + i - 1]) * (1.0 / (ci - ep[centers_at + i - 1]))
    if i == count - 1:
        falling = clast + _FAR - xc
    else:
        falling = (ep[centers_at + i + 1] - xc) * (1.0 / (ep[centers_at + i + 1] - ci))
    return max(min(rising, falling), 0.0)


@nb.njit(cache=True, _nrt=False, inline="always")
def _scaled_window(ep, net, es, pb_at, te_at, ring, start, work_at):
    """Write the net's windows divided by its input scales, oldest first, into
    ``es[work_at : work_at + 2 n]`` (pedal, then torque): each division once per tap, not
    once per neuron and tap (the same quotients, so the same sums)."""
    n = int(ep[net + NF.WINDOW])
    brake_scale = ep[net + NF.BRAKE_SCALE]
    torque_scale = ep[net + NF.TORQUE_SCALE]
    idx = start
    for t in range(n):
        es[work_at + t] = es[pb_at + idx] / brake_scale
        es[work_at + n + t] = es[te_at + idx] / torque_scale
        idx += 1
        if idx == ring:
            idx = 0


@nb.njit(cache=True, _nrt=False, inline="always")
def _msnn(ep, net, es, pb_at, te_at, ring, start, work_at, v, limited):
    n = int(ep[net + NF.WINDOW])
    nb_ = int(ep[net + NF.NB])
    ne = int(ep[net + NF.NE])
    w = int(ep[net + NF.W])
    bc = int(ep[net + NF.BRAKE_CENTERS_AT])
    tc = int(ep[net + NF.TORQUE_CENTERS_AT])
    ff = int(ep[net + NF.F_F_AT])
    fr = int(ep[net + NF.F_R_AT])
    fe = int(ep[net + NF.F_E_AT])
    w1 = int(ep[net + NF.W1_AT])
    b1 = int(ep[net + NF.B1_AT])
    w2 = int(ep[net + NF.W2_AT])
    w3 = int(ep[net + NF.W3_AT])
    b3 = int(ep[net + NF.B3_AT])
    w4 = int(ep[net + NF.W4_AT])
    t_f = 0.0
    t_br = 0.0
    t_er = 0.0
    a_dd_brake = 0.0
    a_dd_torque = 0.0
    # data-driven branches: h1 = relu(pn @ W1 + b1), h3 = tanh(tn @ W3 + b3), one neuron at a time
    for j in range(w):
        z1 = ep[b1 + j]
        z3 = ep[b3 + j]
        for t in range(n):
            z1 += es[work_at + t] * ep[w1 + t * w + j]
            z3 += es[work_at + n + t] * ep[w3 + t * w + j]
        a_dd_brake -= max(z1, 0.0) * ep[w2 + j]
        a_dd_torque += math.tanh(z3) * ep[w4 + j]
    a_dd_torque += ep[net + NF.B4]
    # neuro-fuzzy local models of the axle torques, eqs. (6), (8a), (8b)
    idx = start
    for t in range(n):
        p = es[pb_at + idx]
        x = es[work_at + t]
        for i in range(nb_):
            feature = p * membership(ep, bc, nb_, x, i)
            t_f += feature * ep[ff + t * nb_ + i]
            t_br += feature * ep[fr + t * nb_ + i]
        q = es[te_at + idx]
        y = es[work_at + n + t]
        for i in range(ne):
            t_er += q * membership(ep, tc, ne, y, i) * ep[fe + t * ne + i]
        idx += 1
        if idx == ring:
            idx = 0
    # eq. (5), split into the braking part and the rest (it is linear in the torques)
    m = ep[net + NF.MASS]
    r_f = ep[net + NF.R_F]
    r_r = ep[net + NF.R_R]
    g = ep[net + NF.G]
    denominator = 1.0 + 2.0 / m * (ep[net + NF.I_WF] / r_f**2 + ep[net + NF.I_WR] / r_r**2)
    a_model_brake = (t_f / r_f + t_br / r_r) / (m * denominator)
    num = (t_er / r_r - ep[net + NF.K_D] * v * v - ep[net + NF.C_V] * v) / m
    cos_theta = es[work_at - 2]
    num = num - g * ep[net + NF.C_R] * cos_theta - g * es[work_at - 1]
    a_model_rest = num / denominator
    if limited:  # msnn-fl: smooth friction limit on the braking deceleration
        demand = max(-(a_model_brake + a_dd_brake), 0.0)
        limit = ep[net + NF.MU_LIM] * g * cos_theta
        x = min(demand / limit, _LIMIT_X_MAX)
        p_ = ep[net + NF.SHARPNESS]
        a_brake = -limit * (x * (1.0 + x**p_) ** (-1.0 / p_))
    else:  # msnn, eq. (1)
        a_brake = a_model_brake + a_dd_brake + ep[net + NF.B2]
    return a_model_rest + a_brake + a_dd_torque


@nb.njit(cache=True, _nrt=False, inline="always")
def _msnn_authors(ep, net, es, pb_at, te_at, ring, start, work_at, v):
    n = int(ep[net + NF.WINDOW])
    nb_ = int(ep[net + NF.NB])
    ne = int(ep[net + NF.NE])
    w = int(ep[net + NF.W])
    bc = int(ep[net + NF.BRAKE_CENTERS_AT])
    tc = int(ep[net + NF.TORQUE_CENTERS_AT])
    fb = int(ep[net + NF.F_F_AT])
    fe = int(ep[net + NF.F_E_AT])
    w1 = int(ep[net + NF.W1_AT])
    w2 = int(ep[net + NF.W2_AT])
    w3 = int(ep[net + NF.W3_AT])
    w4 = int(ep[net + NF.W4_AT])
    # data-driven part: tanh(-relu(p W1)) W2 and tanh(T W3) W4 on the raw windows
    a_dd = ep[net + NF.K_V2] * v * v + ep[net + NF.K_V] * v + ep[net + NF.C_0]
    for j in range(w):
        z1 = 0.0
        z3 = 0.0
        idx = start
        for t in range(n):
            z1 += es[pb_at + idx] * ep[w1 + t * w + j]
            z3 += es[te_at + idx] * ep[w3 + t * w + j]
            idx += 1
            if idx == ring:
                idx = 0
        a_dd += math.tanh(-max(z1, 0.0)) * ep[w2 + j] + math.tanh(z3) * ep[w4 + j]
    # local models: one brake torque on both axles, the motor's on the rear
    t_b = 0.0
    t_e = 0.0
    idx = start
    for t in range(n):
        p = es[pb_at + idx]
        x = es[work_at + t]
        for i in range(nb_):
            t_b += p * membership(ep, bc, nb_, x, i) * ep[fb + t * nb_ + i]
        q = es[te_at + idx]
        y = es[work_at + n + t]
        for i in range(ne):
            t_e += q * membership(ep, tc, ne, y, i) * ep[fe + t * ne + i]
        idx += 1
        if idx == ring:
            idx = 0
    # the authors' model-based function: eq. (5) on a flat road, fixed radii and inertias
    m = ep[net + NF.MASS]
    r_f = ep[net + NF.R_F]
    r_r = ep[net + NF.R_R]
    num = (t_b / r_f + (t_b + t_e) / r_r - ep[net + NF.K_D] * v * v - ep[net + NF.C_V] * v) / m
    num = num - ep[net + NF.C_R] * ep[net + NF.G]
    a_model = num / (1.0 + 2.0 / m * (ep[net + NF.I_WF] / r_f**2 + ep[net + NF.I_WR] / r_r**2))
    return 0.5 * (a_model + a_dd)


@nb.njit(cache=True, _nrt=False, inline="always")
def _msnn18(ep, net, es, work_at, v, theta):
    n = int(ep[net + NF.WINDOW])
    f_b = int(ep[net + NF.F_B_AT])
    f_e = int(ep[net + NF.F_E_AT])
    brake = 0.0
    torque = 0.0
    for t in range(n):
        brake += es[work_at + t] * ep[f_b + t]
        torque += es[work_at + n + t] * ep[f_e + t]
    vn = v / ep[net + NF.SPEED_SCALE]
    a_speed = ep[net + NF.K_V2] * vn**2 + ep[net + NF.C_0]
    return a_speed - max(brake, 0.0) + ep[net + NF.K_THETA] * theta + torque


@nb.njit(cache=True, _nrt=False, inline="always")
def _gpnn(ep, net, es, work_at, v, theta):
    n = int(ep[net + NF.WINDOW])
    width = int(ep[net + NF.W])
    w1 = int(ep[net + NF.W1_AT])
    b1 = int(ep[net + NF.B1_AT])
    w2 = int(ep[net + NF.W2_AT])
    vn = v / ep[net + NF.SPEED_SCALE]
    out = ep[net + NF.B2]
    for j in range(width):
        z = ep[b1 + j]
        for t in range(n):  # x = [pn (n), tn (n), vn, theta]
            z += es[work_at + t] * ep[w1 + t * width + j]
            z += es[work_at + n + t] * ep[w1 + (n + t) * width + j]
        z += vn * ep[w1 + 2 * n * width + j] + theta * ep[w1 + (2 * n + 1) * width + j]
        out += max(z, 0.0) * ep[w2 + j]
    return out


@nb.njit(cache=True, _nrt=False, inline="always")
def net_predict(ep, net, es, pb_at, te_at, ring, head, work_at, v, theta):
    """Predicted acceleration [m/s^2] of one net at the newest sample of the windows.

    Parameters
    ----------
    ep : ndarray of float64
        Parameter array; the net block starts at ``ep[net]`` (:class:`NF`).
    net : int
        Offset of the net block.
    es : ndarray of float64
        State array holding the ring buffers.
    pb_at, te_at : int
        Offsets in ``es`` of the brake-pedal [-] and motor-torque [N m] rings.
    ring : int
        Ring length (at least the net's window length ``n``).
    head : int
        Ring index of the newest sample ``k``; the window is ``k-n+1 .. k``.
    work_at : int
        Offset in ``es`` of ``2 n`` values of scratch (the scaled windows), overwritten;
        ``es[work_at - 2]`` and ``es[work_at - 1]`` hold ``math.cos(theta)`` and
        ``math.sin(theta)``, written once per step by the caller for all its nets (C's libm
        calls are not merged across them).
    v : float
        Speed at ``k`` [m/s].
    theta : float
        Slope at ``k`` [rad].

    Notes
    -----
    ``msnn`` and ``msnn-fl``: eqs. (1)-(8) of the paper (``msnn-fl`` with the
    friction limit of ``docs/msnn.md``); ``msnn-authors``: the authors'
    published architecture; ``msnn18`` and ``gpnn``: the benchmarks of
    Sec. VI-D. The formulas are those of :mod:`frabs.msnn`.
    """
    n = int(ep[net + NF.WINDOW])
    start = head - n + 1
    if start < 0:
        start += ring
    _scaled_window(ep, net, es, pb_at, te_at, ring, start, work_at)
    arch = int(ep[net + NF.ARCH])
    if arch == ARCH_MSNN:
        return _msnn(ep, net, es, pb_at, te_at, ring, start, work_at, v, False)
    if arch == ARCH_MSNN_FL:
        return _msnn(ep, net, es, pb_at, te_at, ring, start, work_at, v, True)
    if arch == ARCH_MSNN18:
        return _msnn18(ep, net, es, work_at, v, theta)
    if arch == ARCH_GPNN:
        return _gpnn(ep, net, es, work_at, v, theta)
    if arch == ARCH_MSNN_AUTHORS:
        return _msnn_authors(ep, net, es, pb_at, te_at, ring, start, work_at, v)
    return math.nan
