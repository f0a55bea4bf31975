"""The four-state ABS logic of the paper's Fig. 5b (Savaresi & Tanelli, *Active Braking
Control Systems Design for Vehicles*, Springer 2010, Ch. 4), one wheel at a time.

The state machine drives the brake torque T with a rate u in {+k, 0, -k}:

* q = 0 (raise): u = +k until T reaches T_bmax (line Sigma_3 of Fig. 6a) -> q = 1;
* q = 1 (hold):  u = 0 until the slip reaches lambda_max (Sigma_1) -> q = 2;
* q = 2 (lower): u = -k until T reaches T_bmin (Sigma_2) -> q = 3;
* q = 3 (hold):  u = 0 until the slip drops to lambda_min (Sigma_4) -> q = 0.

Two guards keep the cycle safe whatever beta = {T_bmax, T_bmin, lambda_min,
lambda_max} is, including a beta changed in the middle of a cycle: a slip
beyond lambda_max while raising goes to q = 2 at once, and lowering does not
stop at T_bmin while the slip is still beyond lambda_max: below T_bmin it goes
on at ``guard`` times k (so a T_bmin too high for the road keeps lowering
instead of holding the wheel locked; holding low with such a slip lowers
again). The standard ABS uses guard = 1 (the paper's one rate k: a beta much
too high for the road still locks the wheel for a while, as in the paper's
Table 4); the adaptive ABS, whose beta may be wrong until the estimator has
caught up, uses GUARD_RATE_FACTOR. T itself is a state and never jumps: thresholds
only decide when it stops moving.

The output never exceeds the driver's request: T_out = min(T, T_request), and
T is pulled down to the request when the driver asks for less (no wind-up).
"""

from __future__ import annotations

import numba as nb

RAISE, HOLD_HIGH, LOWER, HOLD_LOW = 0, 1, 2, 3
#: The adaptive ABS's guard: below T_bmin with the slip still beyond lambda_max, the torque
#: falls this many times faster than k (a modulator dumps pressure much faster than it
#: builds it up). The standard ABS keeps the paper's single rate (factor 1).
GUARD_RATE_FACTOR = 4.0


@nb.njit(cache=True, inline="always")
def fsm_step(q, torque, slip, request, t_max, t_min, slip_min, slip_max, rate, h, guard=1.0):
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

    Returns
    -------
    q, torque : the new state and torque; the wheel gets min(torque, request).
    """
    if q == RAISE:
        if slip >= slip_max:
            q = LOWER
        else:
            torque += rate * h
            if torque >= t_max:
                torque = max(t_max, torque - rate * h)  # reach the line, never jump down
                q = HOLD_HIGH
    elif q == HOLD_HIGH:
        if slip >= slip_max:
            q = LOWER
    elif q == LOWER:
        lowered = torque - rate * h
        if lowered <= t_min and slip < slip_max:
            torque = min(t_min, torque)  # stop at the line (or where it already is, below it)
            q = HOLD_LOW
        elif lowered <= t_min:  # below T_bmin with the slip still beyond lambda_max: the
            # beta is too high for the road; release fast, as a modulator's dump valve does
            torque = max(torque - guard * rate * h, 0.0)
        else:
            torque = lowered
    else:  # HOLD_LOW
        if slip <= slip_min:
            q = RAISE
        elif slip >= slip_max:
            q = LOWER
    if torque > request:
        torque = request
    return q, torque
