"""Choosing the road class: the estimator and rules 1-7 of the friction-aware ABS.

The class names the beta row the ABS brakes with (until rule 8 places a row of
its own between two classes). It changes:

* every Ts by the estimator (paper Sec. V-C: the MSPRT's selection), held
  while the selection settles (rule 2) and below the freeze speed (rule 5);
  while the peak read is on (rule 7) the estimator may only step up, the
  steps down being the read's; without it, one class at a time on the way
  down (rule 3), and stepped down when a lower model's salience leads by the
  doubt margin (rule 4): :func:`estimator_turn`;
* at the start of each hard braking, to the start class (rule 1):
  :func:`start_braking`;
* up, when the front wheels hold T_bmax with grip to spare (rule 6): :func:`probe`;
* down at once to the class a peak read names (rule 7; a wheel whose friction is still
  at its maximum when read counts higher, rule 17): :func:`peak_read`.

The estimator owns its state; these kernels call its API
(:mod:`frabs.estimation.kernels`: selected, salience, force, forget).
"""

from __future__ import annotations

import numba as nb

from frabs.abs.adaptive_layout import AdaptiveParam, AdaptiveState
from frabs.abs.fsm import HOLD_HIGH, HOLD_LOW, LOWER, RAISE
from frabs.abs.peak import PEAK_DELAY, PeakWheel, peak_forget, peak_step, peak_top, peak_window
from frabs.abs.place import beta_row, place, put_class_row
from frabs.abs.standard import AbsParam, AbsState, RoadField
from frabs.abs.wheels import WheelModel, last_omega
from frabs.estimation.kernels import (
    estimator_force,
    estimator_forget,
    estimator_salience,
    estimator_selected,
    estimator_step,
)
from frabs.vehicle.measurements import Meas


@nb.njit(cache=True, _nrt=False, inline="always")
def select_class(p, pa, s, model):
    """Model ``model`` is selected: its road class's beta row goes in force on both sides."""
    road = int(p[AdaptiveParam.BETA_OF + model])
    estimator_force(s[AdaptiveState.EST :], model)
    s[AdaptiveState.ABS + AbsState.SELECTED] = road
    put_class_row(pa, s, road)


@nb.njit(cache=True, _nrt=False, inline="always")
def settle(p, s):
    """Rule 2: after a change of class the selection holds for the settle time."""
    if p[AdaptiveParam.SETTLE_ON] > 0.0:
        s[AdaptiveState.HOLD] = p[AdaptiveParam.SETTLE_TIME]


@nb.njit(cache=True, _nrt=False, inline="always")
def below(p, q, low, high):
    """Whether model ``low`` is of a lower road class than model ``high``."""
    j = low
    for _ in range(q):
        j = int(p[AdaptiveParam.BETA_OF + q + j])
        if j < 0:
            return False
        if j == high:
            return True
    return False


@nb.njit(cache=True, _nrt=False, inline="always")
def down(p, q, model):
    """The model one road class below ``model`` (``model`` itself: the lowest already)."""
    for j in range(q):
        if int(p[AdaptiveParam.BETA_OF + q + j]) == model:
            return j
    return model


@nb.njit(cache=True, _nrt=False, inline="always")
def nearest(p, pa, q, mu):
    """The model whose road class's friction is nearest ``mu``."""
    best = 0
    gap = 1e9
    for j in range(q):
        row = AbsParam.ROADS + int(p[AdaptiveParam.BETA_OF + j]) * RoadField.N
        g = abs(pa[row + RoadField.MU] - mu)
        if g < gap:
            gap = g
            best = j
    return best


@nb.njit(cache=True, _nrt=False, inline="always")
def frozen(p, meas):
    """Rule 5: below the freeze speed nothing moves the selection down any more."""
    return p[AdaptiveParam.FREEZE_ON] > 0.0 and meas[Meas.SPEED] < p[AdaptiveParam.FREEZE_SPEED]


@nb.njit(cache=True, _nrt=False)
def start_braking(p, pa, s):
    """A hard braking starts: its probes and peak reads start afresh; rule 1 selects the
    start class (the pedal's rise is a change too: the selection settles)."""
    s[AdaptiveState.PROBED] = -1.0
    s[AdaptiveState.UPS] = 0.0
    for i in range(2):
        peak_forget(
            s[AdaptiveState.PEAK + i * PeakWheel.N : AdaptiveState.PEAK + (i + 1) * PeakWheel.N]
        )
        s[AdaptiveState.PEAK_WAIT + i] = 0.0
    s[AdaptiveState.PEAK_CLASS] = -1.0
    if p[AdaptiveParam.START_ON] > 0.0:
        select_class(p, pa, s, int(p[AdaptiveParam.START_MODEL]))
        settle(p, s)


@nb.njit(cache=True, _nrt=False)
def told_road(p, s, meas, true_mu):
    """The reference probe ``paper-onset-oracle``: when a hard braking begins (the pedal
    passes the hard-braking threshold), the class nearest the true friction ``true_mu`` is
    put in force and the estimator is forced to it; from then on the scheme is its own.

    Called before :func:`frabs.abs.adaptive.adaptive_step` on the same step (which then
    sees the same rising edge and starts the braking as it always does)."""
    pa = p[
        int(p[AdaptiveParam.ABS_AT]) : int(p[AdaptiveParam.ABS_AT]) + int(p[AdaptiveParam.ABS_LEN])
    ]
    hard = meas[Meas.BRAKE_PEDAL] > p[AdaptiveParam.HARD_PEDAL]
    if hard and s[AdaptiveState.HARD] == 0.0:
        select_class(p, pa, s, nearest(p, pa, int(p[AdaptiveParam.Q]), true_mu))


@nb.njit(cache=True, _nrt=False)
def estimator_turn(p, pa, pe, s, meas):
    """Every Ts: the estimator's step, then rules 2-5 and 7's veto decide whether its
    choice is taken."""
    q = int(p[AdaptiveParam.Q])
    s_est = s[AdaptiveState.EST :]
    before = estimator_selected(s_est)
    model = estimator_step(
        pe,
        s_est,
        meas[Meas.BRAKE_PEDAL],
        meas[Meas.MOTOR_TORQUE],
        meas[Meas.SPEED],
        meas[Meas.SLOPE],
        meas[Meas.ACC],
    )
    doubt = p[AdaptiveParam.DOUBT_ON] > 0.0
    if s[AdaptiveState.HOLD] > 0.0 or frozen(p, meas):
        model = before  # settling after a change, or the last metres of a stop
    elif model == before and doubt and s[AdaptiveState.UPS] == 0.0:
        best = before
        for j in range(q):
            if below(p, q, j, before):
                if estimator_salience(pe, s_est, j) > estimator_salience(pe, s_est, best):
                    best = j
        lead = estimator_salience(pe, s_est, best) - estimator_salience(pe, s_est, before)
        if lead > p[AdaptiveParam.DOUBT_MARGIN]:
            model = best
    if p[AdaptiveParam.PEAK_CLASS_ON] > 0.0 and below(p, q, model, before):
        model = before  # rule 7: steps down are the peak read's (the cycles' force is direct)
    if model != before:
        if p[AdaptiveParam.ONE_DOWN_ON] > 0.0 and below(p, q, model, before):
            model = down(p, q, before)
        settle(p, s)
        s[AdaptiveState.PROBED] = -1.0
        select_class(p, pa, s, model)
    else:  # the estimator's own choice is overruled; the beta in force stays (it may be
        estimator_force(s_est, model)  # a peak read's, between two classes)


@nb.njit(cache=True, _nrt=False, inline="always")
def settle_low(s):
    """After a step down: each engaged wheel above the new beta's T_bmin holds there
    until it recovers, instead of releasing at the deep slip of the old class's cycle
    (which the new, smaller lambda_max reads as a wheel going and dumps to almost nothing)."""
    for i in range(4):
        t_min = s[beta_row(s, i) + (RoadField.TMIN_F if i < 2 else RoadField.TMIN_R)]
        engaged = s[AdaptiveState.ABS + AbsState.ENGAGED + i] > 0.0
        if engaged and s[AdaptiveState.ABS + AbsState.TORQUE + i] > t_min:
            s[AdaptiveState.ABS + AbsState.TORQUE + i] = t_min
            s[AdaptiveState.ABS + AbsState.Q + i] = HOLD_LOW


@nb.njit(cache=True, _nrt=False)
def peak_read(p, pa, pe, s, meas, hard, q_left, q_right, was_left, was_right):
    """The peak read of the front wheels (:mod:`frabs.abs.peak`) and rules 7-9 and 17.

    PEAK_DELAY after a front wheel passes lambda_max (its ABS engaged, or it went from
    raising or holding high to lowering; ``q_*``, ``was_*``: the wheels' state and
    engagement before this step), the largest friction the front wheels used over the
    window, plus rule 7's bias, names the road class: a class below the selected one is
    taken at once (rule 7, several classes if need be); when the selected class is kept or
    stepped down to, the reads place the beta in force (rules 8-9).
    """
    q = int(p[AdaptiveParam.Q])
    pk = p[int(p[AdaptiveParam.PEAK_AT]) :]
    m = s[AdaptiveState.WHEELS : AdaptiveState.WHEELS + WheelModel.N]
    h = pa[AbsParam.DT]
    due = False
    for i in range(2):
        w = s[AdaptiveState.PEAK + i * PeakWheel.N : AdaptiveState.PEAK + (i + 1) * PeakWheel.N]
        omega = meas[Meas.OMEGA_FL + i]
        applied = m[WheelModel.APPLIED + i]
        used = peak_step(pk, w, applied, omega, last_omega(m, i, omega), meas[Meas.ACC])
        peak_window(pk, w, used if hard else 0.0)
        w[PeakWheel.USED] = used
        q_now = int(s[AdaptiveState.ABS + AbsState.Q + i])
        engaged = s[AdaptiveState.ABS + AbsState.ENGAGED + i] > 0.0
        q_then = q_left if i == 0 else q_right
        was_engaged = was_left if i == 0 else was_right
        was_up = q_then == RAISE or q_then == HOLD_HIGH
        crossed = engaged and (not was_engaged or (q_now == LOWER and was_up))
        if crossed and hard:
            s[AdaptiveState.PEAK_WAIT + i] = PEAK_DELAY
        elif s[AdaptiveState.PEAK_WAIT + i] > 0.0:
            s[AdaptiveState.PEAK_WAIT + i] -= h
            if s[AdaptiveState.PEAK_WAIT + i] <= 0.0:
                s[AdaptiveState.PEAK_WAIT + i] = 0.0
                due = True
    if not due:
        return
    # the class from one read for both front wheels: on split friction the road is their
    # mean, as for the oracle (a second wheel due in the same step would read the same);
    # each side's beta from its own wheel (rule 9)
    w0 = s[AdaptiveState.PEAK : AdaptiveState.PEAK + PeakWheel.N]
    w1 = s[AdaptiveState.PEAK + PeakWheel.N : AdaptiveState.PEAK + 2 * PeakWheel.N]
    left = peak_top(w0)
    right = peak_top(w1)
    if p[AdaptiveParam.RISING_READ_ON] > 0.0:  # rule 17: a wheel still rising reads higher
        if w0[PeakWheel.USED] >= left:
            left += p[AdaptiveParam.RISING_READ_STEP]
        if w1[PeakWheel.USED] >= right:
            right += p[AdaptiveParam.RISING_READ_STEP]
    top = 0.5 * (left + right)
    model = nearest(p, pa, q, top + p[AdaptiveParam.PEAK_CLASS_BIAS])
    s[AdaptiveState.PEAK_CLASS] = model
    current = estimator_selected(s[AdaptiveState.EST :])
    if frozen(p, meas):
        return
    placing = p[AdaptiveParam.PEAK_BETA_ON] > 0.0
    if model == current:
        if placing:
            place(p, pa, s, left, right)
        return
    if p[AdaptiveParam.PEAK_CLASS_ON] == 0.0 or not below(p, q, model, current):
        return  # a class up is the probes' to find: a capped torque shows no peak
    s[AdaptiveState.PROBED] = -1.0
    select_class(p, pa, s, model)
    if placing:
        place(p, pa, s, left, right)
    settle_low(s)
    estimator_forget(pe, s[AdaptiveState.EST :])  # the evidence under the old beta is void
    settle(p, s)
    s[AdaptiveState.SPARE] = 0.0


@nb.njit(cache=True, _nrt=False)
def probe(p, pa, pe, s, requested, hard):
    """Rule 6: both front wheels held at T_bmax without reaching lambda_max, while the
    driver asks for more, show grip the beta does not use: one class up (first to the
    selected class's own row when a read placed the beta below it)."""
    h = pa[AbsParam.DT]
    spare = hard
    for i in range(2):
        engaged = s[AdaptiveState.ABS + AbsState.ENGAGED + i] > 0.0
        held = int(s[AdaptiveState.ABS + AbsState.Q + i]) == HOLD_HIGH
        more = requested[i] > s[AdaptiveState.ABS + AbsState.TORQUE + i] + 1.0
        spare = spare and engaged and held and more
    s[AdaptiveState.SPARE] = s[AdaptiveState.SPARE] + h if spare else 0.0
    if p[AdaptiveParam.PROBE_ON] == 0.0:
        return
    q = int(p[AdaptiveParam.Q])
    current = estimator_selected(s[AdaptiveState.EST :])
    up = int(p[AdaptiveParam.BETA_OF + q + current])
    spare_time = p[AdaptiveParam.PROBE_SPARE_TIME]
    if current == int(s[AdaptiveState.PROBED]):  # the last probe found grip: there may be more
        spare_time = min(spare_time, p[AdaptiveParam.PROBE_CHAIN_SPARE_TIME])
    if not (spare_time > 0.0 and s[AdaptiveState.SPARE] >= spare_time):
        return
    road = int(s[AdaptiveState.ABS + AbsState.SELECTED])
    own = pa[AbsParam.ROADS + road * RoadField.N + RoadField.MU]
    placed = 0.5 * (
        s[AdaptiveState.BETA + RoadField.MU] + s[AdaptiveState.BETA_RIGHT + RoadField.MU]
    )
    if placed < own - 1e-9:  # a read placed the beta under its class's own row:
        up = current  # first up to that, then to the next class
    if up >= 0:
        select_class(p, pa, s, up)
        s[AdaptiveState.PROBED] = up
        s[AdaptiveState.UPS] += 1.0
        estimator_forget(pe, s[AdaptiveState.EST :])  # the evidence under the old beta is void
        s[AdaptiveState.SPARE] = 0.0
        settle(p, s)
