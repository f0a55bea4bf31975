"""The friction-aware ABS: beta chosen online by the friction estimator (paper Sec. V-C),
with frabs's rules on top (:mod:`frabs.abs.rules`).

One 1 ms step (:func:`adaptive_step`):

1. a new hard braking resets the probes and reads and selects the start class
   (rule 1); every Ts the estimator (the Q MS-NNs and the MSPRT,
   :func:`frabs.estimation.kernels.estimator_step`) proposes a road class and the
   rules decide whether it is taken (:func:`frabs.abs.choose.estimator_turn`);
2. the wheels: the standard ABS's speed, slip and wheel stages
   (:mod:`frabs.abs.standard`) with the beta in force on each side
   (:mod:`frabs.abs.place`) and the torque-shaping rules (:mod:`frabs.abs.shape`);
3. the brake model takes the commands (:mod:`frabs.abs.wheels`), the peak read
   of the front wheels names a class and places the beta (rules 7-9, 17), and held
   torques with grip to spare probe one class up (rule 6).

With the ``paper`` preset (every rule off) the step is the published scheme:
the estimator's selection, every Ts, picks one of the table's rows.

Model i is mapped to the beta of the road of the same name in the ABS
parameters, or to the road class nearest its friction label.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numba as nb
import numpy as np

from frabs.abs.adaptive_layout import AdaptiveParam, AdaptiveState
from frabs.abs.choose import estimator_turn, peak_read, probe, start_braking
from frabs.abs.knowledge import ControllerKnowledge
from frabs.abs.outputs import Flag
from frabs.abs.params import AbsParams
from frabs.abs.peak import pack_peak
from frabs.abs.place import beta_row, put_class_row
from frabs.abs.rules import Rules, pack_rules
from frabs.abs.shape import Wheel, engage_target, lower_factor, raise_factor
from frabs.abs.standard import (
    AbsParam,
    AbsState,
    RoadField,
    Shaping,
    axle_beta,
    axle_flags,
    is_braking,
    pack,
    speed_stage,
    wheel_slip,
    wheel_step,
)
from frabs.abs.wheels import WheelModel, apply, calibrate, observe, remember
from frabs.errors import FrabsError
from frabs.estimation.kernels import estimator_mu_hat, estimator_selected
from frabs.estimation.layout import ES
from frabs.vehicle.measurements import Meas


@nb.njit(cache=True, _nrt=False, inline="always")
def _wheels(p, pa, s, meas, requested, command):
    """The four wheels with the beta in force and the torque-shaping rules."""
    s_abs = s[AdaptiveState.ABS : AdaptiveState.ABS + AbsState.N]
    m = s[AdaptiveState.WHEELS : AdaptiveState.WHEELS + WheelModel.N]
    h = pa[AbsParam.DT]
    radius = pa[AbsParam.RADIUS]
    braking = is_braking(requested)
    speed = speed_stage(pa, s_abs, meas, braking)
    calibrated = p[AdaptiveParam.WHEEL_CALIBRATION_ON] > 0.0
    if calibrated and not braking and meas[Meas.BRAKE_PEDAL] == 0.0:  # rule 16
        steady = abs(meas[Meas.ACC]) < p[AdaptiveParam.WHEEL_CALIBRATION_ACC]
        if steady and meas[Meas.SPEED] > p[AdaptiveParam.WHEEL_CALIBRATION_SPEED]:
            calibrate(
                m,
                meas[Meas.SPEED],
                meas[Meas.OMEGA_FL : Meas.OMEGA_RR + 1],
                radius,
                h,
                p[AdaptiveParam.WHEEL_CALIBRATION_TIME],
                p[AdaptiveParam.WHEEL_CALIBRATION_LIMIT],
            )
    dump_on = p[AdaptiveParam.ENGAGE_DUMP_ON] > 0.0
    low_raise = raise_factor(
        p[AdaptiveParam.FAST_RAISE_ON] > 0.0, p[AdaptiveParam.FAST_RAISE_FACTOR]
    )
    for i in range(4):
        front = i < 2
        beta = axle_beta(s, beta_row(s, i), front)
        rate = pa[AbsParam.RATE_FRONT] if front else pa[AbsParam.RATE_REAR]
        omega = meas[Meas.OMEGA_FL + i]
        if calibrated:
            omega *= m[WheelModel.SCALE + i]
        slip = wheel_slip(pa, omega, speed)
        slip_rate = (slip - s_abs[AbsState.SLIP + i]) / h
        observe(m, i, meas[Meas.OMEGA_FL + i], h)
        torque = s_abs[AbsState.TORQUE + i]
        wheel = Wheel(slip, slip_rate, torque, rate)
        lower = lower_factor(p, m, i, wheel, beta, speed, meas[Meas.ACC], radius)
        fraction = p[AdaptiveParam.ENGAGE_DUMP_FRACTION]
        shaping = Shaping(lower, low_raise, engage_target(dump_on, fraction, torque, beta.t_min))
        command[i] = wheel_step(pa, s_abs, i, slip, requested[i], speed, beta, shaping)


@nb.njit(cache=True, _nrt=False)
def adaptive_step(p, s, meas, requested, command, flags):
    """One 1 ms step of the friction-aware ABS (the module docstring's three stages).

    Fills ``command`` [N m] and the flags (:data:`frabs.abs.outputs.Flag`).
    """
    pa = p[
        int(p[AdaptiveParam.ABS_AT]) : int(p[AdaptiveParam.ABS_AT]) + int(p[AdaptiveParam.ABS_LEN])
    ]
    pe = p[
        int(p[AdaptiveParam.EST_AT]) : int(p[AdaptiveParam.EST_AT]) + int(p[AdaptiveParam.EST_LEN])
    ]
    s_abs = s[AdaptiveState.ABS : AdaptiveState.ABS + AbsState.N]
    m = s[AdaptiveState.WHEELS : AdaptiveState.WHEELS + WheelModel.N]
    h = pa[AbsParam.DT]
    count = int(s[AdaptiveState.COUNT])
    hard = meas[Meas.BRAKE_PEDAL] > p[AdaptiveParam.HARD_PEDAL]
    if hard and s[AdaptiveState.HARD] == 0.0:
        start_braking(p, pa, s)
    s[AdaptiveState.HARD] = 1.0 if hard else 0.0
    ts_due = count > 0 and count % int(p[AdaptiveParam.STEPS_PER_TS]) == 0
    if ts_due and p[AdaptiveParam.USE_ESTIMATOR] > 0.0:
        estimator_turn(p, pa, pe, s, meas)
    s[AdaptiveState.COUNT] = count + 1
    s[AdaptiveState.HOLD] = max(0.0, s[AdaptiveState.HOLD] - h)
    q_left = int(s_abs[AbsState.Q])
    q_right = int(s_abs[AbsState.Q + 1])
    was_left = s_abs[AbsState.ENGAGED] > 0.0
    was_right = s_abs[AbsState.ENGAGED + 1] > 0.0
    _wheels(p, pa, s, meas, requested, command)
    axle_flags(s_abs, flags)
    flags[Flag.BETA] = s_abs[AbsState.SELECTED]
    both = s[AdaptiveState.BETA + RoadField.MU] + s[AdaptiveState.BETA_RIGHT + RoadField.MU]
    flags[Flag.MU_BETA] = 0.5 * both
    apply(m, command, h, p[AdaptiveParam.BRAKE_LAG])
    if p[AdaptiveParam.PEAK_CLASS_ON] > 0.0 or p[AdaptiveParam.PEAK_BETA_ON] > 0.0:
        peak_read(p, pa, pe, s, meas, hard, q_left, q_right, was_left, was_right)
    probe(p, pa, pe, s, requested, hard)
    remember(m, meas[Meas.OMEGA_FL : Meas.OMEGA_RR + 1])
    flags[Flag.SELECTED] = estimator_selected(s[AdaptiveState.EST :])
    flags[Flag.MU_HAT] = estimator_mu_hat(s[AdaptiveState.EST :])


def adaptive_flags(state: np.ndarray) -> tuple[float, float, float]:
    """The flags ``BETA``, ``SELECTED``, ``MU_HAT`` of a packed state before its first step."""
    est = state[AdaptiveState.EST :]
    return (
        float(state[AdaptiveState.ABS + AbsState.SELECTED]),
        float(est[ES.SELECTED]),
        float(est[ES.MU_HAT]),
    )


def beta_index(params: AbsParams, road_name: str | None, road_mu: float | None) -> int:
    """The ABS parameter set for a model labelled ``road_name`` / ``road_mu``."""
    names = params.names()
    if road_name in names:
        return names.index(road_name)
    if road_mu is None or not math.isfinite(road_mu):
        raise FrabsError(f"road model '{road_name}' has no friction label to pick its ABS beta")
    return int(np.argmin([abs(r.mu - road_mu) for r in params.roads]))


def start_model(mus: Sequence[float], start: str) -> int:
    """The model a hard braking starts from (rule 1): ``driest`` or ``second`` (the next
    one down)."""
    order = sorted(range(len(mus)), key=lambda j: -mus[j])
    if start == "driest":
        return order[0]
    if start == "second":
        return order[min(1, len(order) - 1)]
    raise FrabsError(f"unknown start '{start}' (use driest or second)")


def rule_header(knowledge: ControllerKnowledge, rules: Rules, q: int = 0) -> np.ndarray:
    """The header of :func:`adaptive_step`'s parameters with the rules' switches and
    constants and the nominal wheel and brake figures filled in (room for ``q`` models; the
    model fields and the offsets are the packer's)."""
    header = np.zeros(AdaptiveParam.BETA_OF + 2 * q)
    header[AdaptiveParam.USE_ESTIMATOR] = 1.0 if rules.use_estimator else 0.0
    header[AdaptiveParam.HARD_PEDAL] = rules.hard_pedal
    for name, value in pack_rules(rules).items():
        header[AdaptiveParam[name]] = value
    vehicle = knowledge.vehicle
    header[AdaptiveParam.INERTIA_FRONT] = vehicle.wheel_inertia_front
    header[AdaptiveParam.INERTIA_REAR] = vehicle.wheel_inertia_rear
    header[AdaptiveParam.BRAKE_LAG] = knowledge.brake_lag
    return header


def pack_adaptive(
    knowledge: ControllerKnowledge,
    models: Sequence,
    params: AbsParams | None = None,
    rules: Rules | None = None,
    **estimator_options,
) -> tuple[np.ndarray, np.ndarray]:
    """The parameter and state arrays of :func:`adaptive_step`.

    Parameters
    ----------
    knowledge : ControllerKnowledge
        The nominal car the ABS is calibrated for (never the plant).
    models : sequence of model directories or loaded models
        The Q road models (at least two).
    params : AbsParams, optional
        The beta table (default: the tuned table shipped with frabs).
    rules : Rules, optional
        The rule configuration (default: every rule on, the ``extended`` preset).
    **estimator_options
        To :func:`frabs.estimation.pack.pack_estimator` (``method``, ``sigma``,
        ``window``, ``threshold``, ``initial``).
    """
    from frabs.abs.params import load
    from frabs.estimation.pack import pack_estimator
    from frabs.msnn import load_model

    if not models or len(models) < 2:
        raise FrabsError("the adaptive ABS needs at least two trained road models (--models)")
    params = params or load()
    rules = rules or Rules()
    loaded = [m if hasattr(m, "config") else load_model(Path(m)) for m in models]
    dt = knowledge.dt
    ts = loaded[0].config.Ts
    steps = round(ts / dt)
    if steps < 1 or abs(steps * dt - ts) > 1e-9:
        raise FrabsError(f"the models' Ts = {ts:g} s is not a whole number of {dt:g} s loop steps")
    ep, es = pack_estimator(loaded, **estimator_options)
    pa, sa = pack(params, knowledge)
    betas = [beta_index(params, m.config.road_name, m.config.road_mu) for m in loaded]
    mus = [m.config.road_mu for m in loaded]
    up_of = []
    for mu in mus:  # the model of the next higher friction (-1: the driest already)
        higher = [j for j, other in enumerate(mus) if other > mu]
        up_of.append(min(higher, key=lambda j: mus[j]) if higher else -1)
    q = len(loaded)
    header = rule_header(knowledge, rules, q)
    header[AdaptiveParam.Q] = q
    header[AdaptiveParam.STEPS_PER_TS] = steps
    header[AdaptiveParam.START_MODEL] = start_model(mus, rules.start.model)
    header[AdaptiveParam.ABS_AT] = len(header)
    header[AdaptiveParam.ABS_LEN] = len(pa)
    header[AdaptiveParam.EST_AT] = len(header) + len(pa)
    header[AdaptiveParam.EST_LEN] = len(ep)
    header[AdaptiveParam.PEAK_AT] = len(header) + len(pa) + len(ep)
    header[AdaptiveParam.BETA_OF : AdaptiveParam.BETA_OF + q] = betas
    header[AdaptiveParam.BETA_OF + q :] = up_of
    p = np.concatenate([header, pa, ep, pack_peak(knowledge)])
    state = np.zeros(AdaptiveState.EST + len(es))
    state[AdaptiveState.ABS : AdaptiveState.ABS + AbsState.N] = sa
    state[AdaptiveState.EST :] = es
    state[AdaptiveState.PROBED] = -1.0
    state[AdaptiveState.PEAK_CLASS] = -1.0
    scale = AdaptiveState.WHEELS + WheelModel.SCALE
    state[scale : scale + 4] = 1.0  # rule 16: the nominal radius until a wheel is read
    # the estimator's initial choice is in force
    initial = int(es[ES.SELECTED])
    state[AdaptiveState.ABS + AbsState.SELECTED] = betas[initial]
    put_class_row(pa, state, betas[initial])
    return p, state
