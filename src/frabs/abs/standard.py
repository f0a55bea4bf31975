"""The standard ABS: a fixed beta (or the oracle's), the four-state logic on every wheel.

Per wheel, the ABS is dormant until, under braking, the wheel's slip passes
lambda_max of the beta in use; it then dumps the torque to the cycle's bottom
line T_bmin and runs the four-state logic (:mod:`frabs.abs.fsm`) from the low
hold, so the first cycle does not wait for the torque to ramp down through
the hydraulics' lag (production ABS; ``engagement = "onset"`` in the parameter
file runs the logic from the brake onset instead, in its raise state, as the
paper describes it: the torque then builds up at k from the onset). It lets
go when the driver releases the brake or the car is slower than
``release_speed`` (a few km/h, as production systems do; the brake regulations
tolerate lock below 15 km/h).

Which beta: ``fixed`` (the row of one road class: a standard ABS tuned for
that road) or ``oracle`` (the row of the class nearest the true friction under
the car, which the loop tells this one controller; a reference, not an ABS a
car could have). The friction-aware ABS (:mod:`frabs.abs.adaptive`) runs the
same speed, slip and wheel stages with a beta of its own.

The stages are kernels of their own so that the adaptive ABS composes them
(:func:`speed_stage`, :func:`wheel_slip`, :func:`wheel_step`); the arrays'
layouts are :data:`AbsParam`, :data:`RoadField` and :data:`AbsState`.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from frabs.abs.fsm import HOLD_LOW, RAISE, Beta, fsm_step
from frabs.abs.knowledge import ControllerKnowledge
from frabs.abs.outputs import Flag
from frabs.abs.params import AbsParams
from frabs.abs.slip import SOURCE_ESTIMATED, SOURCES, braking_slip, reference_step
from frabs.errors import FrabsError
from frabs.layout import layout
from frabs.vehicle.measurements import Meas

SELECT_FIXED, SELECT_ORACLE = 0, 1
#: Low-pass of the measured speed before it enters the slip [s]: takes the sensor's
#: white noise down by ~4x at 1 kHz for 10 ms of lag (0.1 m/s at 1 g).
SPEED_FILTER_TIME = 0.01
#: A requested torque below this [N m] counts as "brake released".
REQUEST_MIN = 1.0

#: The beta of one road class for both axles (one row of the road table).
RoadField = layout(
    "RoadField",
    [
        ("MU", 1, "friction label of the class [-]"),
        ("TMAX_F", 1, "T_bmax, front [N m]"),
        ("TMAX_R", 1, "T_bmax, rear [N m]"),
        ("TMIN_F", 1, "T_bmin, front [N m]"),
        ("TMIN_R", 1, "T_bmin, rear [N m]"),
        ("SMIN_F", 1, "lambda_min, front [-]"),
        ("SMIN_R", 1, "lambda_min, rear [-]"),
        ("SMAX_F", 1, "lambda_max, front [-]"),
        ("SMAX_R", 1, "lambda_max, rear [-]"),
    ],
    doc="One row of the road table: beta of eq. (13) per axle, and the class's friction.",
)

#: Parameters of the standard ABS (then N_ROADS rows of RoadField).
AbsParam = layout(
    "AbsParam",
    [
        ("SELECT", 1, "SELECT_FIXED or SELECT_ORACLE"),
        ("FIXED", 1, "row of the fixed beta"),
        ("SOURCE", 1, "speed of the slip: SOURCE_MEASURED or SOURCE_ESTIMATED"),
        ("RATE_FRONT", 1, "k of the front wheels [N m/s]"),
        ("RATE_REAR", 1, "k of the rear wheels [N m/s]"),
        ("RELEASE_SPEED", 1, "the ABS lets go below this speed [m/s]"),
        ("AT_ONSET", 1, "1: the logic runs from the brake onset (the paper's); 0: from lambda_max"),
        ("RADIUS", 1, "nominal wheel radius [m]"),
        ("DT", 1, "step [s]"),
        ("N_ROADS", 1, "rows of the road table"),
        ("ROADS", 0, "first row of the road table"),
    ],
    doc="Parameters of the standard ABS; the road table follows at ROADS.",
)

#: State of the ABS: per wheel blocks of 4 (fl, fr, rl, rr), then the speed references.
AbsState = layout(
    "AbsState",
    [
        ("Q", 4, "state of the four-state logic of each wheel"),
        ("TORQUE", 4, "ABS brake torque T of each wheel [N m]"),
        ("ENGAGED", 4, "1 while the ABS modulates the wheel"),
        ("SLIP", 4, "braking slip of each wheel at the last step [-]"),
        ("V_REF", 1, "estimated vehicle speed [m/s]"),
        ("V_MEAS", 1, "measured speed, low-passed over SPEED_FILTER_TIME [m/s]"),
        ("SELECTED", 1, "row of the beta in use"),
    ],
    doc="State of the ABS (standard or friction-aware).",
)


@nb.njit(cache=True, _nrt=False, inline="always")
def speed_stage(p, s, meas, braking):
    """Update the speed references; the speed the slip is computed from [m/s]."""
    h = p[AbsParam.DT]
    radius = p[AbsParam.RADIUS]
    omegas = meas[Meas.OMEGA_FL : Meas.OMEGA_RR + 1]
    s[AbsState.V_REF] = reference_step(
        s[AbsState.V_REF], omegas, radius, meas[Meas.ACC], braking, h
    )
    if s[AbsState.V_MEAS] == 0.0:
        s[AbsState.V_MEAS] = meas[Meas.SPEED]
    s[AbsState.V_MEAS] += (meas[Meas.SPEED] - s[AbsState.V_MEAS]) * min(1.0, h / SPEED_FILTER_TIME)
    if int(p[AbsParam.SOURCE]) == SOURCE_ESTIMATED:
        return s[AbsState.V_REF]
    return s[AbsState.V_MEAS]


@nb.njit(cache=True, _nrt=False, inline="always")
def is_braking(requested):
    """Whether the driver brakes (the front or the rear request above REQUEST_MIN)."""
    return requested[0] > REQUEST_MIN or requested[2] > REQUEST_MIN


@nb.njit(cache=True, _nrt=False, inline="always")
def wheel_slip(p, omega, speed):
    """Braking slip [-] of a wheel turning at ``omega`` [rad/s] (its value at the last step
    stays in the state until :func:`wheel_step` stores this one)."""
    return braking_slip(omega, p[AbsParam.RADIUS], speed)


class Shaping(NamedTuple):
    """How the torque of one wheel's logic is shaped this step (the standard ABS: none)."""

    lower_factor: float  # lowering at this times k (frabs.abs.fsm.fsm_step; 1: none)
    low_raise: float  # a raise below T_bmin at this times k (1: none)
    dump_to: float  # where the torque falls at engagement [N m] (the standard ABS: T_bmin)


@nb.njit(cache=True, _nrt=False, inline="always")
def axle_beta(table, row, front):
    """The beta of a front or a rear wheel in the road-table row at ``table[row:]``
    (:data:`RoadField`)."""
    return Beta(
        table[row + (RoadField.TMAX_F if front else RoadField.TMAX_R)],
        table[row + (RoadField.TMIN_F if front else RoadField.TMIN_R)],
        table[row + (RoadField.SMIN_F if front else RoadField.SMIN_R)],
        table[row + (RoadField.SMAX_F if front else RoadField.SMAX_R)],
    )


@nb.njit(cache=True, _nrt=False, inline="always")
def wheel_step(p, s, i, slip, request, speed, beta, shaping):
    """Engagement, release and the four-state logic of wheel ``i`` with ``beta``
    (:class:`frabs.abs.fsm.Beta`) and ``shaping`` (:class:`Shaping`); its torque
    command [N m]."""
    rate = p[AbsParam.RATE_FRONT] if i < 2 else p[AbsParam.RATE_REAR]
    q = int(s[AbsState.Q + i])
    torque = s[AbsState.TORQUE + i]
    engaged = s[AbsState.ENGAGED + i] > 0.0
    if request < REQUEST_MIN or speed < p[AbsParam.RELEASE_SPEED]:
        engaged = False
    elif not engaged and slip >= beta.slip_max:
        engaged = True  # dump to the cycle's bottom line and wait for the slip to recover
        q = HOLD_LOW
        torque = min(request, shaping.dump_to)
    elif not engaged and p[AbsParam.AT_ONSET] > 0.0:
        engaged = True  # the paper's: q = 0 at the brake onset, the torque raised at k
        q = RAISE
        torque = min(request, torque)
    if engaged:
        h = p[AbsParam.DT]
        lower, low_raise = shaping.lower_factor, shaping.low_raise
        q, torque = fsm_step(q, torque, slip, request, beta, rate, h, lower, low_raise)
    else:
        torque = request
    s[AbsState.Q + i] = q
    s[AbsState.TORQUE + i] = torque
    s[AbsState.ENGAGED + i] = 1.0 if engaged else 0.0
    s[AbsState.SLIP + i] = slip
    return torque


@nb.njit(cache=True, _nrt=False, inline="always")
def axle_flags(s, flags):
    """The flags ``ABS_FRONT``, ``ABS_REAR``: the ABS modulates a front, a rear wheel."""
    front = s[AbsState.ENGAGED] > 0.0 or s[AbsState.ENGAGED + 1] > 0.0
    rear = s[AbsState.ENGAGED + 2] > 0.0 or s[AbsState.ENGAGED + 3] > 0.0
    flags[Flag.ABS_FRONT] = 1.0 if front else 0.0
    flags[Flag.ABS_REAR] = 1.0 if rear else 0.0


@nb.njit(cache=True, _nrt=False, inline="always")
def oracle_row(p, mu):
    """The road-table row whose friction is nearest ``mu``."""
    sel = 0
    best = 1e9
    for j in range(int(p[AbsParam.N_ROADS])):
        gap = abs(p[AbsParam.ROADS + j * RoadField.N + RoadField.MU] - mu)
        if gap < best:
            best = gap
            sel = j
    return sel


@nb.njit(cache=True, _nrt=False)
def standard_step(p, s, meas, true_mu, requested, command, flags):
    """One 1 ms step of the standard ABS on all four wheels.

    ``true_mu`` is read by the oracle only. Fills ``command`` [N m] and the flags
    (:data:`frabs.abs.outputs.Flag`) ``ABS_FRONT``, ``ABS_REAR`` and ``BETA``.
    """
    if int(p[AbsParam.SELECT]) == SELECT_ORACLE:
        sel = oracle_row(p, true_mu)
    else:
        sel = int(p[AbsParam.FIXED])
    s[AbsState.SELECTED] = sel
    row = AbsParam.ROADS + sel * RoadField.N
    speed = speed_stage(p, s, meas, is_braking(requested))
    for i in range(4):
        beta = axle_beta(p, row, i < 2)
        slip = wheel_slip(p, meas[Meas.OMEGA_FL + i], speed)
        shaping = Shaping(1.0, 1.0, beta.t_min)
        command[i] = wheel_step(p, s, i, slip, requested[i], speed, beta, shaping)
    axle_flags(s, flags)
    flags[Flag.BETA] = sel
    flags[Flag.MU_BETA] = p[row + RoadField.MU]


def pack(
    params: AbsParams,
    knowledge: ControllerKnowledge,
    *,
    select: str = "fixed",
    fixed_road: str | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The parameter and state arrays of the standard ABS (``AbsParam``, ``AbsState``).

    ``select``: ``fixed`` (the row of ``fixed_road``) or ``oracle``; the friction-aware
    ABS packs its table the same way with ``select="fixed"`` and overrides the row.
    """
    choices = {"fixed": SELECT_FIXED, "oracle": SELECT_ORACLE}
    if select not in choices:
        raise FrabsError(f"unknown beta selection '{select}'")
    p = np.zeros(AbsParam.ROADS + RoadField.N * len(params.roads))
    p[AbsParam.SELECT] = choices[select]
    p[AbsParam.FIXED] = params.index(fixed_road) if fixed_road is not None else 0
    p[AbsParam.SOURCE] = SOURCES[params.slip_source]
    p[AbsParam.RATE_FRONT] = params.rate_front
    p[AbsParam.RATE_REAR] = params.rate_rear
    p[AbsParam.RELEASE_SPEED] = params.release_speed
    p[AbsParam.AT_ONSET] = 1.0 if params.engagement == "onset" else 0.0
    p[AbsParam.RADIUS] = knowledge.vehicle.wheel_radius
    p[AbsParam.DT] = knowledge.dt
    p[AbsParam.N_ROADS] = len(params.roads)
    for j, road in enumerate(params.roads):
        b = AbsParam.ROADS + j * RoadField.N
        p[b + RoadField.MU] = road.mu
        p[b + RoadField.TMAX_F], p[b + RoadField.TMAX_R] = road.front.t_max, road.rear.t_max
        p[b + RoadField.TMIN_F], p[b + RoadField.TMIN_R] = road.front.t_min, road.rear.t_min
        p[b + RoadField.SMIN_F], p[b + RoadField.SMIN_R] = road.front.slip_min, road.rear.slip_min
        p[b + RoadField.SMAX_F], p[b + RoadField.SMAX_R] = road.front.slip_max, road.rear.slip_max
    return p, np.zeros(AbsState.N)
