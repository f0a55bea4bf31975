"""Shaping the torque of the four-state logic: rules 10-15 of the friction-aware ABS.

The four-state logic (:mod:`frabs.abs.fsm`) lowers and raises its torque at
the single rate k. With a beta too high for the road (before the class is
right, or when the road falls away under a wheel) a production ABS dumps
faster and holds earlier; these rules do that through the logic's two rate
factors, and the engagement's first dump (docs/abs.md):

* 10 ``engage_dump``: at engagement, to at most a fraction of the torque that made
  the wheel pass lambda_max (:func:`engage_target`);
* 11 ``lock_release``, 12 ``fall_away``, 13 ``slip_ceiling``: a faster release
  of a wheel beyond ``deep`` lambda_max (:func:`release_factor`);
* 14 ``recovery_hold``: below T_bmin, no further release once the wheel comes
  back (also :func:`release_factor`);
* 15 ``fast_raise``: the climb back to T_bmin at a multiple of k (:func:`raise_factor`).

The parameters come from the friction-aware ABS's array (:data:`frabs.abs.adaptive.AdaptiveParam`).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb

from frabs.abs.adaptive_layout import AdaptiveParam
from frabs.abs.slip import LOCKED_SLIP
from frabs.abs.wheels import WheelModel, excess_torque


@nb.njit(cache=True, _nrt=False, inline="always")
def will_lock(slip, speed, excess, inertia, radius, rate, lag):
    """Whether a wheel beyond the peak would lock before lowering its torque at the
    logic's rate ``rate`` [N m/s] could relieve it (rule 11).

    ``excess`` [N m] is the brake torque beyond what the road takes, from the wheel's spin
    balance (:func:`frabs.abs.wheels.excess_torque`). It decelerates the tread by
    ``excess * radius / inertia`` [m/s^2] more than the car, so the slip reaches
    LOCKED_SLIP after (LOCKED_SLIP - slip) * speed / that; lowering at k takes the brake's
    ``lag`` [s] plus excess / k to remove it. A wheel just past the peak (a small excess:
    the normal overshoot of a cycle) waits for the logic; one whose road fell away under a
    torque far above its peak (a step down, a probe too high) is released.
    """
    if excess <= 0.0:
        return False
    decel = excess * radius / inertia
    return (LOCKED_SLIP - slip) * speed < decel * (lag + excess / rate)


@nb.njit(cache=True, _nrt=False, inline="always")
def recovering(slip, slip_rate, slip_max, cap, rate_limit):
    """Whether a wheel beyond lambda_max is coming back (rule 14): its slip falls, or (below
    ``cap`` times lambda_max) rises slower than ``rate_limit`` [1/s]."""
    return slip_rate < 0.0 or (slip <= cap * slip_max and slip_rate < rate_limit)


@nb.njit(cache=True, _nrt=False, inline="always")
def engage_target(on, fraction, torque, t_min):
    """Where the torque falls at engagement [N m]: T_bmin, or (rule 10) at most ``fraction``
    of the torque ``torque`` that made the wheel pass lambda_max."""
    if on:
        return min(t_min, fraction * torque)
    return t_min


@nb.njit(cache=True, _nrt=False, inline="always")
def raise_factor(on, factor):
    """Rate of a raise below T_bmin, in multiples of k (rule 15; 1: the paper's logic)."""
    return factor if on else 1.0


@nb.njit(cache=True, _nrt=False)
def release_factor(p, m, i, slip, slip_max, speed, acc, rate, radius):
    """The lowering rate of wheel ``i`` now, in multiples of k (rules 11-13; 1: none).

    Rule 11: a wheel beyond ``deep`` lambda_max that would lock (:func:`will_lock`) is
    released at its factor; rule 12: at the fall-away factor if its road fell away (its
    excess torque grew for the rule's steps between a fraction and 1 times the applied
    torque: an excess above the applied torque is the wheel-tire torsional mode in the rim
    speed, not a road); rule 13: beyond the ceiling slip at the ceiling factor. Updates the
    wheel model's excess torque and fall-away count (``m``, :data:`frabs.abs.wheels.WheelModel`).
    """
    if p[AdaptiveParam.LOCK_RELEASE_ON] > 0.0:
        if speed <= p[AdaptiveParam.LOCK_RELEASE_SPEED]:
            m[WheelModel.FALLING + i] = 0.0
        else:
            inertia = p[AdaptiveParam.INERTIA_FRONT] if i < 2 else p[AdaptiveParam.INERTIA_REAR]
            excess = excess_torque(m, i, acc, radius, inertia)
            grew = excess > m[WheelModel.EXCESS + i]
            m[WheelModel.EXCESS + i] = excess
            applied = m[WheelModel.APPLIED + i]
            if grew and p[AdaptiveParam.FALL_AWAY_FRACTION] * applied < excess < applied:
                m[WheelModel.FALLING + i] += 1.0
            else:
                m[WheelModel.FALLING + i] = 0.0
            if will_lock(slip, speed, excess, inertia, radius, rate, p[AdaptiveParam.BRAKE_LAG]):
                if not slip > p[AdaptiveParam.LOCK_RELEASE_DEEP] * slip_max:
                    return 1.0
                fell = m[WheelModel.FALLING + i] >= p[AdaptiveParam.FALL_AWAY_STEPS]
                if p[AdaptiveParam.FALL_AWAY_ON] > 0.0 and fell:
                    return p[AdaptiveParam.FALL_AWAY_FACTOR]
                return p[AdaptiveParam.LOCK_RELEASE_FACTOR]
    ceiling = p[AdaptiveParam.SLIP_CEILING_ON] > 0.0 and speed > p[AdaptiveParam.SLIP_CEILING_SPEED]
    if ceiling and slip > p[AdaptiveParam.SLIP_CEILING_SLIP]:
        if not slip > p[AdaptiveParam.SLIP_CEILING_DEEP] * slip_max:
            return 1.0
        return p[AdaptiveParam.SLIP_CEILING_FACTOR]
    return 1.0


class Wheel(NamedTuple):
    """One wheel as the torque-shaping rules see it this step."""

    slip: float  # braking slip [-]
    slip_rate: float  # its rate [1/s]
    torque: float  # the logic's torque T before this step [N m]
    rate: float  # k of its axle [N m/s]


@nb.njit(cache=True, _nrt=False, inline="always")
def lower_factor(p, m, i, wheel, beta, speed, acc, radius):
    """The lowering rate factor of wheel ``i`` (:class:`Wheel`) with ``beta``
    (:class:`frabs.abs.fsm.Beta`) for the four-state logic (rules 11-14); ``speed`` [m/s],
    ``acc`` [m/s^2]: the car's, ``radius`` [m]: the wheel's."""
    slip, slip_max = wheel.slip, beta.slip_max
    factor = release_factor(p, m, i, slip, slip_max, speed, acc, wheel.rate, radius)
    if p[AdaptiveParam.RECOVERY_HOLD_ON] > 0.0 and wheel.torque <= beta.t_min:
        cap = p[AdaptiveParam.RECOVERY_HOLD_CAP]
        limit = p[AdaptiveParam.RECOVERY_HOLD_SLIP_RATE]
        if recovering(slip, wheel.slip_rate, slip_max, cap, limit):
            factor = 0.0  # the wheel is coming back: lowering further only loses braking
    return factor
