"""The friction-aware ABS: beta chosen online by the friction estimator (paper Sec. V-C).

Inside the 1 kHz simulation loop, every Ts (the nets' sampling time, 50 ms)
the estimator (:func:`frabs.estimation.kernels.estimator_step`) takes the
readings of that instant — brake pedal, motor torque, speed, slope and
acceleration, exactly what the telemetry logs — runs the Q MS-NNs and the
MSPRT, and the ABS switches to the beta of the road class of the selected
model. Between two estimator steps the four-state logic runs on every 1 ms
step with the beta in force.

Model i is mapped to the beta of the road of the same name in the ABS
parameters, or to the road class nearest its friction label.

On top of the paper's scheme the ABS reads the road from its own cycles: each
time a front wheel passes lambda_max, the peak friction the front wheels used
(:mod:`frabs.abs.peak`) names the road class, which the MSPRT, reading the nets'
acceleration, sees only several Ts later (docs/abs.md, rule 8), and places the
beta in force between the classes around it (rule 9): the ABS brakes each road
with a beta of its own, not only one of the Q classes'.
"""

from __future__ import annotations

import math
from enum import IntEnum
from pathlib import Path

import numba as nb
import numpy as np

from frabs.abs.controller import AP, AS, ENGAGE_DUMP, RF, ROAD_FIELDS, abs_step, beta_row, pack
from frabs.abs.fsm import (
    DEEP_SLIP,
    GUARD_RATE_FACTOR,
    HOLD_HIGH,
    HOLD_LOW,
    LOWER,
    RAISE,
    RECOVERY_SLIP_CAP,
)
from frabs.abs.params import AbsParams
from frabs.abs.peak import PW, pack_peak, peak_forget, peak_step, peak_top, peak_window
from frabs.errors import FrabsError
from frabs.estimation.kernels import estimator_step
from frabs.estimation.layout import EP, ES
from frabs.vehicle.measurements import Meas


class AH(IntEnum):
    """Header of the adaptive controller's parameter array."""

    ABS_AT = 0  # offset of the ABS parameters
    ABS_LEN = 1
    EST_AT = 2  # offset of the estimator's parameters ep
    EST_LEN = 3
    STEPS_PER_TS = 4  # loop steps between two estimator steps
    Q = 5  # number of road models
    START = 6  # model a hard braking starts from (-1: the estimator's current one)
    SPARE_TIME = 7  # [s] see SPARE_TIME (0: no probing)
    PROBE_HOLD = 8  # [s] see PROBE_HOLD
    CHAIN_SPARE_TIME = 9  # [s] see CHAIN_SPARE_TIME
    FREEZE_SPEED = 10  # [m/s] see FREEZE_SPEED
    DOUBT = 11  # see DOUBT (0: off)
    ONE_DOWN = 12  # 1: the selection steps down one road class at a time
    PEAK_DELAY = 13  # [s] see PEAK_DELAY (0: the peak-force rule is off)
    PEAK_BIAS = 14  # see PEAK_BIAS
    PEAK_AT = 15  # offset of the peak estimator's parameters (frabs.abs.peak)
    INTERP_BIAS = 16  # see INTERP_BIAS
    BETA_OF = 17  # Q values: the beta index of each model, then Q values: UP_OF


class AV(IntEnum):
    """Header of the adaptive controller's state (then the ABS state, then es)."""

    COUNT = 0  # loop steps so far
    HARD = 1  # 1 while a hard braking lasts
    SPARE = 2  # [s] how long the front wheels have held T_bmax with grip to spare
    HOLD = 3  # [s] left during which the selection settles (the estimator may not move it)
    PROBED = 4  # model the last probe stepped up to in this braking (-1: none)
    UPS = 5  # probes made in this braking
    PEAK_WAIT = 6  # 2 values: [s] left until each front wheel's peak is read (0: none due)
    PEAK_CLASS = 8  # model the last peak read named (-1: none yet in this braking)
    WHEELS = 9  # 2 x PW.N values: the peak estimator's state of the front wheels
    N = 9 + 2 * PW.N


#: A brake pedal above this is a hard braking; each one starts from the START model.
HARD_PEDAL = 0.3
#: Front wheels held at T_bmax this long [s] without the slip reaching lambda_max (with
#: the right beta the logic cycles several times a second) show grip the beta does not
#: use: the ABS steps one road class up (probe).
SPARE_TIME = 0.2
#: A probe right after a successful one waits only this long [s]: after a step up of
#: friction (ice to dry) the road class is several steps away.
CHAIN_SPARE_TIME = 0.05
#: After any change of beta the selection settles this long [s]: the evidence right
#: after a change shows the transition, not the new beta's own behaviour.
PROBE_HOLD = 0.15
#: Below this speed [m/s] the estimator no longer moves the selection: the last metres
#: of a stop are dominated by the release of the final cycles and the wheel-tire
#: torsional mode, which the nets (trained on whole stops) do not explain, and a wrong
#: step down there costs more than a right one could gain.
FREEZE_SPEED = 6.0
#: Until the first probe of a braking, a lower model whose MSPRT salience leads the
#: selected one's by more than this steps the selection one class down. A beta too high
#: for the road brakes below every model's prediction (its cycles dump the torque), so no
#: likelihood reaches the MSPRT threshold and the wrong beta would be held to the end.
#: MSPRT only: with ``method="wta"`` there are no saliences and the rule never fires.
DOUBT = 0.5
#: When a front wheel passes lambda_max, the road's friction is read from the peak force
#: of the front wheels (frabs.abs.peak) this long [s] later: the force's 20 ms low-pass
#: and the tire's relaxation put the peak a little after the slip crossing (read after
#: 5 ms, the first cycle of a braking reads too low a friction, docs/abs.md).
PEAK_DELAY = 0.02
#: The peak read plus this names the road class (the class of friction nearest it): a
#: class too low costs more than one too high (its T_bmax caps the deceleration, while
#: the logic's cycles bound the excess of one too high), and the read sits a little
#: below the true peak (low-pass, the filtered peak of a cycle).
PEAK_BIAS = 0.05
#: Each peak read also sets the beta in force between the two road classes around it:
#: the table's beta interpolated linearly in friction at the read plus this (clipped to
#: the table's range), so a road between two classes is braked with a beta of its own
#: instead of the nearer class's. Smaller than PEAK_BIAS: that one names a class and
#: leans towards the higher one; this one places the beta, and 0.05 put T_bmax far
#: enough above an icy road's peak to deepen every cycle (docs/abs.md, rule 9).
INTERP_BIAS = 0.025
#: A wheel raising below T_bmin climbs back to it at this many times k
#: (:func:`frabs.abs.fsm.fsm_step`): the modulator's rapid build-up after a release
#: (4 measured the same, docs/abs.md rule 10).
FAST_RAISE = 8.0
#: Each side's beta follows its own front wheel's peak read (docs/abs.md, rule 11) when
#: the two reads differ by at least this; closer, they are one road read twice (noise and
#: the wheels' own cycles), and both sides take their mean as before.
SPLIT_GAP = 0.15
#: ... with the high side placed at most this above the low side: a limit on the yaw
#: moment of uneven braking, as production ABS limit the pressure difference across the
#: front axle on split-mu (yaw-moment build-up delay: Bosch, *Automotive Handbook*).
SPLIT_CAP = 0.2


@nb.njit(cache=True, inline="always")
def _select(p, s_abs, s_est, model):
    """Select ``model``: its road class's beta goes in force."""
    pa = p[int(p[AH.ABS_AT]) : int(p[AH.ABS_AT]) + int(p[AH.ABS_LEN])]
    road = int(p[AH.BETA_OF + model])
    s_est[ES.SELECTED] = model
    s_abs[AS.SELECTED] = road
    row = AP.ROADS + road * ROAD_FIELDS
    s_abs[AS.BETA : AS.BETA + ROAD_FIELDS] = pa[row : row + ROAD_FIELDS]
    s_abs[AS.BETA_RIGHT : AS.BETA_RIGHT + ROAD_FIELDS] = pa[row : row + ROAD_FIELDS]


@nb.njit(cache=True, inline="always")
def _interpolate(pa, s_abs, mu, at):
    """Put in force, in the side's row starting at ``at``, the beta interpolated linearly in
    friction ``mu`` between the two road classes around it (the table is ordered driest
    first; clipped to its range)."""
    n = int(pa[AP.N_ROADS])
    low = n - 1  # the first road at or below mu (none: the wettest)
    for j in range(n):
        if pa[AP.ROADS + j * ROAD_FIELDS + RF.MU] <= mu:
            low = j
            break
    high = max(low - 1, 0)
    a = AP.ROADS + high * ROAD_FIELDS
    b = AP.ROADS + low * ROAD_FIELDS
    span = pa[a + RF.MU] - pa[b + RF.MU]
    w = 0.0
    if span > 0.0:
        w = min(1.0, max(0.0, (mu - pa[b + RF.MU]) / span))
    for f in range(ROAD_FIELDS):
        s_abs[at + f] = pa[b + f] + w * (pa[a + f] - pa[b + f])


@nb.njit(cache=True, inline="always")
def _place(pa, s_abs, left, right, bias):
    """Place each side's beta at its front wheel's peak read (``left``, ``right``) plus
    ``bias``: reads within SPLIT_GAP are one road (their mean); on a split road the high
    side at most SPLIT_CAP above the low one."""
    if abs(left - right) < SPLIT_GAP:
        left = right = 0.5 * (left + right)
    left, right = min(left, right + SPLIT_CAP), min(right, left + SPLIT_CAP)
    _interpolate(pa, s_abs, left + bias, AS.BETA)
    _interpolate(pa, s_abs, right + bias, AS.BETA_RIGHT)


@nb.njit(cache=True, inline="always")
def _below(p, q, low, high):
    """Whether model ``low`` is of a lower road class than model ``high``."""
    j = low
    for _ in range(q):
        j = int(p[AH.BETA_OF + q + j])
        if j < 0:
            return False
        if j == high:
            return True
    return False


@nb.njit(cache=True, inline="always")
def _down(p, q, model):
    """The model one road class below ``model`` (``model`` itself: the lowest already)."""
    for j in range(q):
        if int(p[AH.BETA_OF + q + j]) == model:
            return j
    return model


@nb.njit(cache=True, inline="always")
def _nearest(p, pa, q, mu):
    """The model whose road class's friction is nearest ``mu``."""
    best = 0
    gap = 1e9
    for j in range(q):
        g = abs(pa[AP.ROADS + int(p[AH.BETA_OF + j]) * ROAD_FIELDS + RF.MU] - mu)
        if g < gap:
            gap = g
            best = j
    return best


@nb.njit(cache=True, inline="always")
def _settle_low(s_abs):
    """After a step down: each engaged wheel above the new beta's T_bmin holds there
    until it recovers, instead of releasing at the deep slip of the old class's cycle
    (which the new, smaller lambda_max reads as a wheel going and dumps to almost nothing)."""
    for i in range(4):
        t_min = s_abs[beta_row(s_abs, i) + (RF.TMIN_F if i < 2 else RF.TMIN_R)]
        if s_abs[3 * i + 2] > 0.0 and s_abs[3 * i + 1] > t_min:
            s_abs[3 * i + 1] = t_min
            s_abs[3 * i] = HOLD_LOW


@nb.njit(cache=True)
def _peak_rule(p, s, s_abs, s_est, pe, meas, command, q_front, engaged_front, hard):
    """The peak-force rule: PEAK_DELAY after a front wheel passes lambda_max, the largest
    friction the front wheels used over the last PEAK_WINDOW (:mod:`frabs.abs.peak`), plus
    PEAK_BIAS, names the road class; a class below the selected one is taken at once
    (several classes if need be). When the selected class is kept or stepped down to,
    the read plus INTERP_BIAS places the beta in force between the classes around it.
    """
    q = int(p[AH.Q])
    pa = p[int(p[AH.ABS_AT]) : int(p[AH.ABS_AT]) + int(p[AH.ABS_LEN])]
    pk = p[int(p[AH.PEAK_AT]) :]
    h = pa[AP.DT]
    due = False
    for i in range(2):
        w = s[AV.WHEELS + i * PW.N : AV.WHEELS + (i + 1) * PW.N]
        used = peak_step(pk, w, meas[Meas.OMEGA_FL + i], command[i], meas[Meas.ACC])
        peak_window(pk, w, used if hard else 0.0)
        q_new = int(s_abs[3 * i])
        engaged = s_abs[3 * i + 2] > 0.0
        was_up = q_front[i] == RAISE or q_front[i] == HOLD_HIGH
        crossed = engaged and (not engaged_front[i] or (q_new == LOWER and was_up))
        if crossed and hard:
            s[AV.PEAK_WAIT + i] = p[AH.PEAK_DELAY]
        elif s[AV.PEAK_WAIT + i] > 0.0:
            s[AV.PEAK_WAIT + i] -= h
            if s[AV.PEAK_WAIT + i] <= 0.0:
                s[AV.PEAK_WAIT + i] = 0.0
                due = True
    if not due:
        return
    # the class from one read for both front wheels: on split friction the road is their
    # mean, as for the oracle (a second wheel due in the same step would read the same);
    # each side's beta from its own wheel (_place)
    left = peak_top(s[AV.WHEELS : AV.WHEELS + PW.N])
    right = peak_top(s[AV.WHEELS + PW.N : AV.WHEELS + 2 * PW.N])
    top = 0.5 * (left + right)
    model = _nearest(p, pa, q, top + p[AH.PEAK_BIAS])
    s[AV.PEAK_CLASS] = model
    current = int(s_est[ES.SELECTED])
    if meas[Meas.SPEED] < p[AH.FREEZE_SPEED]:
        return
    if model == current:
        _place(pa, s_abs, left, right, p[AH.INTERP_BIAS])
        return
    if not _below(p, q, model, current):
        return  # a class up is the probes' to find: a capped torque shows no peak
    s[AV.PROBED] = -1.0
    _select(p, s_abs, s_est, model)
    _place(pa, s_abs, left, right, p[AH.INTERP_BIAS])
    _settle_low(s_abs)
    s_est[ES.HISTORY_COUNT] = 0.0  # the evidence gathered under the old beta is void
    s_est[ES.HISTORY_HEAD] = pe[EP.WINDOW] - 1.0
    s[AV.HOLD] = p[AH.PROBE_HOLD]
    s[AV.SPARE] = 0.0


@nb.njit(cache=True)
def adaptive_step(p, s, meas, requested, command, flags):
    """One 1 ms step: the estimator every Ts, the ABS with the selected beta every step.

    Rules on top of the estimator (the MSPRT proposes, the ABS verifies):

    * each hard braking starts from the START model's beta;
    * after any change the selection settles for PROBE_HOLD: the evidence of a
      transition is not the new beta's own;
    * the selection steps down one road class at a time (an MSPRT jump of several
      classes, usually read from the dump of one cycle, goes one class), and
      doubts: until the first probe, a lower model that explains the data better
      than the selected one by DOUBT steps it down;
    * below FREEZE_SPEED the estimator no longer moves the selection;
    * probe up: when both front wheels sit at T_bmax for SPARE_TIME (the slip never
      reaching lambda_max) although the driver asks for more, the road gives more
      grip than the beta uses (a beta too low caps the deceleration at what its own
      model predicts, so the estimator alone would never see it): step to the next
      road class up (first to the selected class's own beta when a peak read placed
      the beta below it), and after a successful probe the next one waits only
      CHAIN_SPARE_TIME (a failed probe's read places the beta at the road's own
      friction, rule 9, so probes do not repeat on a road between two classes);
    * peak force (:func:`_peak_rule`): the peak friction of the front wheels' last
      cycles names the road class; a lower one is taken at once, and while it names
      the selected class the estimator may not step below it. The same read places the
      beta in force between the two classes around it (INTERP_BIAS);
    * a wheel raising below T_bmin climbs back to it at FAST_RAISE times k.
    """
    q = int(p[AH.Q])
    pa = p[int(p[AH.ABS_AT]) : int(p[AH.ABS_AT]) + int(p[AH.ABS_LEN])]
    pe = p[int(p[AH.EST_AT]) : int(p[AH.EST_AT]) + int(p[AH.EST_LEN])]
    s_abs = s[AV.N : AV.N + AS.N]
    s_est = s[AV.N + AS.N :]
    h = pa[AP.DT]
    count = int(s[AV.COUNT])
    hard = meas[Meas.BRAKE_PEDAL] > HARD_PEDAL
    if hard and s[AV.HARD] == 0.0:
        s[AV.PROBED] = -1.0
        s[AV.UPS] = 0.0
        for i in range(2):
            peak_forget(s[AV.WHEELS + i * PW.N : AV.WHEELS + (i + 1) * PW.N])
        s[AV.PEAK_WAIT] = s[AV.PEAK_WAIT + 1] = 0.0
        s[AV.PEAK_CLASS] = -1.0
        if p[AH.START] >= 0.0:
            _select(p, s_abs, s_est, int(p[AH.START]))
            s[AV.HOLD] = p[AH.PROBE_HOLD]  # the pedal's rise is a transition too
    s[AV.HARD] = 1.0 if hard else 0.0
    if count > 0 and count % int(p[AH.STEPS_PER_TS]) == 0:
        before = int(s_est[ES.SELECTED])
        model = estimator_step(
            pe,
            s_est,
            meas[Meas.BRAKE_PEDAL],
            meas[Meas.MOTOR_TORQUE],
            meas[Meas.SPEED],
            meas[Meas.SLOPE],
            meas[Meas.ACC],
        )
        if s[AV.HOLD] > 0.0 or meas[Meas.SPEED] < p[AH.FREEZE_SPEED]:
            model = before  # settling after a change, or the last metres of a stop
        elif model == before and p[AH.DOUBT] > 0.0 and s[AV.UPS] == 0.0:
            at = int(pe[EP.ES_SALIENCE])
            best = before
            for j in range(q):
                if _below(p, q, j, before) and s_est[at + j] > s_est[at + best]:
                    best = j
            if s_est[at + best] - s_est[at + before] > p[AH.DOUBT]:
                model = best
        if int(s[AV.PEAK_CLASS]) == before and _below(p, q, model, before):
            model = before  # the last peak read names the selected class: it is right
        if model != before:
            if p[AH.ONE_DOWN] > 0.0 and _below(p, q, model, before):
                model = _down(p, q, before)
            s[AV.HOLD] = p[AH.PROBE_HOLD]
            s[AV.PROBED] = -1.0
            _select(p, s_abs, s_est, model)
        else:  # the estimator's own choice is overruled; the beta in force stays (it may be
            s_est[ES.SELECTED] = model  # a peak read's, between two classes)
    s[AV.COUNT] = count + 1
    s[AV.HOLD] = max(0.0, s[AV.HOLD] - h)
    q_front = (int(s_abs[0]), int(s_abs[3]))
    engaged_front = (s_abs[2] > 0.0, s_abs[5] > 0.0)
    abs_step(pa, s_abs, meas, requested, command, flags)
    if p[AH.PEAK_DELAY] > 0.0:
        _peak_rule(p, s, s_abs, s_est, pe, meas, command, q_front, engaged_front, hard)
    # probe up: grip to spare at the front axle (which carries the braking)
    spare = hard
    for i in range(2):
        spare = spare and s_abs[3 * i + 2] > 0.0 and int(s_abs[3 * i]) == HOLD_HIGH
        spare = spare and requested[i] > s_abs[3 * i + 1] + 1.0
    s[AV.SPARE] = s[AV.SPARE] + h if spare else 0.0
    current = int(s_est[ES.SELECTED])
    up = int(p[AH.BETA_OF + q + current])
    spare_time = p[AH.SPARE_TIME]
    if current == int(s[AV.PROBED]):  # the last probe found grip: there may be more
        spare_time = min(spare_time, p[AH.CHAIN_SPARE_TIME])
    probe = spare_time > 0.0 and s[AV.SPARE] >= spare_time
    own = AP.ROADS + int(s_abs[AS.SELECTED]) * ROAD_FIELDS + RF.MU
    placed = 0.5 * (s_abs[AS.BETA + RF.MU] + s_abs[AS.BETA_RIGHT + RF.MU])  # both sides'
    if probe and placed < pa[own] - 1e-9:  # a read placed the beta under its class's own:
        up = current  # first up to that, then to the next class
    if probe and up >= 0:
        _select(p, s_abs, s_est, up)
        s[AV.PROBED] = up
        s[AV.UPS] += 1.0
        s_est[ES.HISTORY_COUNT] = 0.0  # the evidence gathered under the old beta is void
        s_est[ES.HISTORY_HEAD] = pe[EP.WINDOW] - 1.0
        s[AV.SPARE] = 0.0
        s[AV.HOLD] = p[AH.PROBE_HOLD]
    flags[3] = s_est[ES.SELECTED]
    flags[4] = s_est[ES.MU_HAT]


def beta_index(params: AbsParams, road_name: str | None, road_mu: float | None) -> int:
    """The ABS parameter set for a model labelled ``road_name`` / ``road_mu``."""
    names = params.names()
    if road_name in names:
        return names.index(road_name)
    if road_mu is None or not math.isfinite(road_mu):
        raise FrabsError(f"road model '{road_name}' has no friction label to pick its ABS beta")
    return int(np.argmin([abs(r.mu - road_mu) for r in params.roads]))


def start_model(mus, start: str) -> int:
    """The model a hard braking starts from: ``driest``, ``second`` (the next one down) or
    ``current`` (-1: whatever the estimator holds)."""
    order = sorted(range(len(mus)), key=lambda j: -mus[j])
    if start == "driest":
        return order[0]
    if start == "second":
        return order[min(1, len(order) - 1)]
    if start == "current":
        return -1
    raise FrabsError(f"unknown start '{start}' (use driest, second or current)")


def adaptive_controller(
    vehicle,
    models,
    params: AbsParams | None = None,
    *,
    dt: float = 1e-3,
    start: str = "second",
    spare_time: float = SPARE_TIME,
    probe_hold: float = PROBE_HOLD,
    guard: float = GUARD_RATE_FACTOR,
    deep: float = DEEP_SLIP,
    recovery: float = RECOVERY_SLIP_CAP,
    chain_spare_time: float = CHAIN_SPARE_TIME,
    freeze_speed: float = FREEZE_SPEED,
    doubt: float = DOUBT,
    one_down: bool = True,
    dump: float = ENGAGE_DUMP,
    peak_delay: float = PEAK_DELAY,
    peak_bias: float = PEAK_BIAS,
    interp_bias: float = INTERP_BIAS,
    fast_raise: float = FAST_RAISE,
    **estimator_options,
):
    """The adaptive ABS for the loop: Q road models (directories or loaded) and the betas.

    ``estimator_options`` go to :func:`frabs.estimation.pack.pack_estimator`
    (``method``, ``sigma``, ``window``, ``threshold``, ``initial``).
    """
    from frabs.abs.params import load
    from frabs.estimation.pack import pack_estimator
    from frabs.msnn import load_model
    from frabs.vehicle.hooks import CTRL_ADAPTIVE
    from frabs.vehicle.simulator import Controller

    if not models or len(models) < 2:
        raise FrabsError("the adaptive ABS needs at least two trained road models (--models)")
    params = params or load()
    loaded = [m if hasattr(m, "config") else load_model(Path(m)) for m in models]
    ts = loaded[0].config.Ts
    steps = round(ts / dt)
    if steps < 1 or abs(steps * dt - ts) > 1e-9:
        raise FrabsError(f"the models' Ts = {ts:g} s is not a whole number of {dt:g} s loop steps")
    ep, es = pack_estimator(loaded, **estimator_options)
    pa, sa = pack(
        params,
        select="adaptive",
        fixed_road=None,
        radius=vehicle.wheel_radius,
        dt=dt,
        guard=guard,
        deep=deep,
        recovery=recovery,
        dump=dump,
        raise_factor=fast_raise,
        vehicle=vehicle,
    )
    betas = [beta_index(params, m.config.road_name, m.config.road_mu) for m in loaded]
    mus = [m.config.road_mu for m in loaded]
    up_of = []
    for mu in mus:  # the model of the next higher friction (-1: the driest already)
        higher = [j for j, other in enumerate(mus) if other > mu]
        up_of.append(min(higher, key=lambda j: mus[j]) if higher else -1)
    header = np.zeros(AH.BETA_OF + 2 * len(loaded))
    header[AH.ABS_AT] = len(header)
    header[AH.ABS_LEN] = len(pa)
    header[AH.EST_AT] = len(header) + len(pa)
    header[AH.EST_LEN] = len(ep)
    header[AH.STEPS_PER_TS] = steps
    header[AH.Q] = len(loaded)
    header[AH.START] = start_model(mus, start)
    header[AH.SPARE_TIME] = spare_time
    header[AH.PROBE_HOLD] = probe_hold
    header[AH.CHAIN_SPARE_TIME] = chain_spare_time
    header[AH.FREEZE_SPEED] = freeze_speed
    header[AH.DOUBT] = doubt
    header[AH.ONE_DOWN] = 1.0 if one_down else 0.0
    header[AH.PEAK_DELAY] = peak_delay
    header[AH.PEAK_BIAS] = peak_bias
    header[AH.INTERP_BIAS] = interp_bias
    header[AH.PEAK_AT] = len(header) + len(pa) + len(ep)
    header[AH.BETA_OF : AH.BETA_OF + len(loaded)] = betas
    header[AH.BETA_OF + len(loaded) :] = up_of
    state = np.concatenate([np.zeros(AV.N), sa, es])
    state[AV.PROBED] = state[AV.PEAK_CLASS] = -1.0
    p = np.concatenate([header, pa, ep, pack_peak(vehicle, dt)])
    # the estimator's initial choice is in force
    _select(p, state[AV.N : AV.N + AS.N], state[AV.N + AS.N :], int(es[ES.SELECTED]))
    return Controller(kind=CTRL_ADAPTIVE, params=p, state=state)
