"""The four-state ABS logic of the paper's Fig. 5b (Savaresi & Tanelli, *Active Braking
Control Systems Design for Vehicles*, Springer 2010, Ch. 4), one wheel at a time.

The state machine drives the brake torque T with a rate u in {+k, 0, -k}:

* q = 0 (raise): u = +k until T reaches T_bmax (line Sigma_3 of Fig. 6a) -> q = 1;
* q = 1 (hold):  u = 0 until the slip reaches lambda_max (Sigma_1) -> q = 2;
* q = 2 (lower): u = -k until T reaches T_bmin (Sigma_2) -> q = 3;
* q = 3 (hold):  u = 0 until the slip drops to lambda_min (Sigma_4) -> q = 0.

Guards keep the cycle safe whatever beta = {T_bmax, T_bmin, lambda_min,
lambda_max} is, including a beta changed in the middle of a cycle:

* a slip beyond lambda_max while raising goes to q = 2 at once;
* a hold at T_bmax resumes raising when T_bmax moves above the torque (a new,
  higher beta), instead of holding below the new line forever;
* lowering does not stop at T_bmin while the slip is still beyond lambda_max,
  so a T_bmin too high for the road keeps lowering instead of holding the
  wheel locked (holding low with such a slip lowers again);
* ``deep`` (the adaptive ABS, whose beta may be too high for the road until
  the estimator has caught up): while the slip exceeds ``deep`` times
  lambda_max the torque falls at ``guard`` times k, as a modulator's dump valve
  does; the loop's ABS (:mod:`frabs.abs.controller`) sets ``guard`` per wheel
  and step, GUARD_RATE_FACTOR for a wheel that would lock before lowering at
  k could relieve it (:func:`will_lock`), less or none otherwise. The standard
  ABS keeps the paper's single rate k (deep = 0), so a beta much too high for
  the road still locks its wheels for a while, as in the paper's Table 4;
* ``recovery`` (the adaptive ABS as well): below T_bmin the torque stops
  falling as soon as the wheel recovers (its slip falls, or rises slower than
  RECOVERY_SLIP_RATE while below RECOVERY_SLIP_CAP times lambda_max). With a
  beta too high for the road, the brake lag and the wheel's inertia would
  otherwise carry the release down to almost no torque on every cycle; holding
  once the wheel turns back is the pressure-hold phase of production ABS, cued
  by the wheel's own acceleration (Savaresi & Tanelli, Ch. 4; Bosch, *Automotive
  Handbook*, ABS control cycle). The standard ABS keeps the paper's logic;
* ``raise_factor`` (the adaptive ABS): a raise below T_bmin climbs at that many
  times k up to T_bmin, then at k. T_bmin is below the road's peak by design (the
  manifold), and after a deep release climbing back at k cost about 0.1 s of
  braking per cycle. It is the rapid pressure build-up that a production ABS cycle
  makes after its release, before its slow, stepped rise (Bosch, *Automotive
  Handbook*, ABS control cycle).

T itself is a state and never jumps: thresholds only decide when it stops
moving.

The output never exceeds the driver's request: T_out = min(T, T_request), and
T is pulled down to the request when the driver asks for less (no wind-up).
"""

from __future__ import annotations

import numba as nb

RAISE, HOLD_HIGH, LOWER, HOLD_LOW = 0, 1, 2, 3
#: The adaptive ABS's fast release: the torque falls this many times faster than k ...
GUARD_RATE_FACTOR = 16.0  # 8 until the fast climb back to T_bmin (docs/abs.md, rule 6)
#: ... while the slip exceeds this multiple of lambda_max (a beta too high for the road).
DEEP_SLIP = 2.0
#: The adaptive ABS's recovery hold: below T_bmin the torque stops falling once the wheel
#: recovers (its slip falling, or rising slower than this [1/s]) ...
RECOVERY_SLIP_RATE = 2.0
#: ... unless the slip is beyond this multiple of lambda_max (then only a falling slip holds).
RECOVERY_SLIP_CAP = 4.0
#: A braking slip beyond this is a locked wheel (the simulator's lock statistics,
#: frabs.vehicle._loop.LOCK_SLIP, use the same).
LOCKED_SLIP = 0.95


@nb.njit(cache=True, inline="always")
def will_lock(slip, speed, excess, inertia, radius, rate, lag):
    """Whether a wheel beyond the peak would lock before lowering its torque at the
    logic's rate ``rate`` [N m/s] could relieve it.

    ``excess`` [N m] is the brake torque beyond what the road takes, from the wheel's spin
    balance (Savaresi & Tanelli, *Active Braking Control Systems Design for Vehicles*,
    2010, eq. 2.1): J (a/r - dw/dt), with a the car's acceleration. It decelerates the
    tread by ``excess * radius / inertia`` [m/s^2] more than the car, so the slip reaches
    LOCKED_SLIP after (LOCKED_SLIP - slip) * speed / that; lowering at k takes the brake's
    ``lag`` [s] plus excess / k to remove it. A wheel just past the peak (a small excess:
    the normal overshoot of a cycle) waits for the logic; one whose road fell away under a
    torque far above its peak (a step down, a probe too high) is dumped.
    """
    if excess <= 0.0:
        return False
    decel = excess * radius / inertia
    return (LOCKED_SLIP - slip) * speed < decel * (lag + excess / rate)


@nb.njit(cache=True, inline="always")
def _recovering(slip, slip_rate, slip_max, cap):
    """Whether a wheel beyond lambda_max is coming back: its slip falls, or (below ``cap``
    times lambda_max) rises slower than RECOVERY_SLIP_RATE."""
    return slip_rate < 0.0 or (slip <= cap * slip_max and slip_rate < RECOVERY_SLIP_RATE)


@nb.njit(cache=True, inline="always")
def fsm_step(
    q,
    torque,
    slip,
    request,
    t_max,
    t_min,
    slip_min,
    slip_max,
    rate,
    h,
    guard=1.0,
    deep=0.0,
    recovery=0.0,
    slip_rate=0.0,
    raise_factor=1.0,
):
    """One step of the four-state logic.

    Parameters
    ----------
    q : int
        Current state (0..3).
    torque : float
        ABS brake torque state T [N m].
    slip : float
        Wheel-slip magnitude |lambda| [-] (positive when braking).
    request : float
        Brake torque the driver requests [N m].
    t_max, t_min, slip_min, slip_max : float
        beta of eq. (13) for this wheel's axle.
    rate : float
        k, the torque rate [N m/s].
    h : float
        Step [s].
    guard, deep : float
        The fast release: at ``guard`` times ``rate`` while ``slip > deep * slip_max``
        (``deep = 0``: off, the paper's logic).
    recovery : float
        The recovery hold's slip cap, a multiple of ``slip_max`` (0: off, the paper's logic).
    slip_rate : float
        d|lambda|/dt [1/s] over the last step (the recovery hold's input).
    raise_factor : float
        Rate factor of a raise below ``t_min`` (1: k, the paper's logic).

    Returns
    -------
    q, torque : the new state and torque; the wheel gets min(torque, request).
    """
    if q == RAISE:
        if slip >= slip_max:
            q = LOWER
        else:
            lifted = torque + rate * h
            if torque < t_min:  # below the bottom line: back to it at raise_factor k
                lifted = min(torque + raise_factor * rate * h, max(t_min, lifted))
            torque = lifted
            if torque >= t_max:
                torque = max(t_max, torque - rate * h)  # reach the line, never jump down
                q = HOLD_HIGH
    elif q == HOLD_HIGH:
        if slip >= slip_max:
            q = LOWER
        elif torque < t_max - rate * h:  # the line moved up (a new beta): raise to it
            q = RAISE
    elif q == LOWER:
        step = rate * h
        if deep > 0.0 and slip > deep * slip_max:
            step *= guard  # deep slip: the beta is too high for the road, dump fast
        if recovery > 0.0 and torque <= t_min and _recovering(slip, slip_rate, slip_max, recovery):
            step = 0.0  # the wheel is coming back: lowering further only loses braking
        lowered = torque - step
        if lowered <= t_min and slip < slip_max:
            torque = min(t_min, torque)  # stop at the line (or where it already is, below it)
            q = HOLD_LOW
        else:  # keeps lowering below T_bmin while the slip is still beyond lambda_max
            torque = max(lowered, 0.0)
    else:  # HOLD_LOW
        if slip <= slip_min:
            q = RAISE
        elif slip >= slip_max:
            q = LOWER
    if torque > request:
        torque = request
    return q, torque
