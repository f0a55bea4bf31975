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
  wheel locked (holding low with such a slip lowers again).

Two rate factors let a caller shape the torque without changing the logic
(the adaptive ABS's torque-shaping rules, :mod:`frabs.abs.shape`; both are 1
in the paper's ABS): ``lower_factor`` scales the rate while lowering (a
modulator's dump valve: faster, or 0 to hold), and ``low_raise_factor`` is the
rate, in multiples of k, at which a raise below T_bmin climbs back up to it.

T itself is a state and never jumps: thresholds only decide when it stops
moving. The output never exceeds the driver's request: T_out = min(T,
T_request), and T is pulled down to the request when the driver asks for less
(no wind-up).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb

#: The four states q of Fig. 5b.
RAISE, HOLD_HIGH, LOWER, HOLD_LOW = 0, 1, 2, 3


class Beta(NamedTuple):
    """beta of eq. (13) for one wheel: the lines of the four-state logic (Fig. 6a)."""

    t_max: float  # T_bmax [N m]
    t_min: float  # T_bmin [N m]
    slip_min: float  # lambda_min [-]
    slip_max: float  # lambda_max [-]


@nb.njit(cache=True, _nrt=False, inline="always")
def fsm_step(q, torque, slip, request, beta, rate, h, lower_factor, low_raise):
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
    beta : Beta
        beta of eq. (13) for this wheel's axle.
    rate : float
        k, the torque rate [N m/s].
    h : float
        Step [s].
    lower_factor : float
        Lowering runs at ``lower_factor`` times k (1: the paper's logic; 0 holds).
    low_raise : float
        A raise below ``t_min`` climbs back to it at ``low_raise`` times k (1: the paper's).

    Returns
    -------
    q, torque : the new state and torque; the wheel gets min(torque, request).
    """
    t_max, t_min, slip_min, slip_max = beta.t_max, beta.t_min, beta.slip_min, beta.slip_max
    if q == RAISE:
        if slip >= slip_max:
            q = LOWER
        else:
            lifted = torque + rate * h
            if torque < t_min:  # below the bottom line: back to it at low_raise k
                lifted = min(torque + low_raise * rate * h, max(t_min, lifted))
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
        lowered = torque - rate * h * lower_factor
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
