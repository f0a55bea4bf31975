"""The ABS as the simulation loop's controller: engagement, slip, beta selection, the FSM.

Per wheel, the ABS is dormant until, under braking, the wheel's slip passes
lambda_max of the beta in use; it then dumps the torque to the cycle's bottom
line (T_bmin; the adaptive ABS to at most ENGAGE_DUMP of the torque that made
the wheel lock) and runs the four-state logic (:mod:`frabs.abs.fsm`) from the
low hold, so the first cycle does not wait for the torque to ramp down
through the hydraulics' lag. It lets go when the driver releases the brake or the car
is slower than ``release_speed`` (a few km/h, as production systems do; the
brake regulations tolerate lock below 15 km/h).

Which beta: ``fixed`` (a standard ABS tuned for one road), ``oracle`` (the road
class nearest the true friction under the car, no estimation), or
``adaptive`` (the index chosen online by the friction estimator, which runs
every Ts inside the same loop).
"""

from __future__ import annotations

from enum import IntEnum

import numba as nb
import numpy as np

from frabs.abs.fsm import HOLD_LOW, fsm_step, will_lock
from frabs.abs.params import AbsParams
from frabs.abs.slip import SOURCE_ESTIMATED, SOURCES, braking_slip, reference_step
from frabs.errors import FrabsError
from frabs.vehicle.measurements import Meas

SELECT_FIXED, SELECT_ORACLE, SELECT_ADAPTIVE = 0, 1, 2
#: Low-pass of the measured speed before it enters the slip [s]: takes the sensor's
#: white noise down by ~4x at 1 kHz for 10 ms of lag (0.1 m/s at 1 g).
SPEED_FILTER_TIME = 0.01
#: A requested torque below this [N m] counts as "brake released".
REQUEST_MIN = 1.0
#: The adaptive ABS's first dump: at engagement the torque falls to at most this
#: fraction of the torque that made the wheel pass lambda_max (the paper's logic, kept by
#: the standard ABS, dumps to T_bmin, which does nothing when the wheel locked below it
#: because the beta is too high for the road). The first pressure reduction of a
#: production ABS cycle likewise scales with the pressure at which the wheel went
#: unstable (Bosch, *Automotive Handbook*, ABS control cycle).
ENGAGE_DUMP = 0.7
#: Low-pass of each wheel's measured angular acceleration [s] (the fast release's input):
#: takes the differentiated sensor noise (sigma 0.05 rad/s at 1 kHz, ~70 rad/s^2) down to
#: ~20 rad/s^2, a twentieth of what a wheel whose road fell away shows.
OMEGA_RATE_FILTER_TIME = 0.005
#: Below this speed [m/s] the fast release stays off: the wheel-tire torsional mode swings
#: the measured rim speed by up to 0.2 of slip at 4 m/s, and its acceleration reads as a
#: wheel going to lock (the brake regulations tolerate lock below 15 km/h anyway).
FAST_RELEASE_SPEED = 6.0
#: Above FAST_RELEASE_SPEED a slip beyond this is released faster than k (by
#: CEILING_RATE_FACTOR) even when the wheel would not lock: deep past the peak the tire's
#: side force is gone (Pacejka, *Tire and Vehicle Dynamics*, combined slip), and the
#: paper's ABS keeps the slip within 0.3. Gentler than the lock release: the brake's lag
#: carries a dump on; at GUARD_RATE_FACTOR the cycle falls to almost no torque (docs/abs.md).
CEILING_SLIP = 0.25
CEILING_RATE_FACTOR = 3.0
#: A wheel that would lock is dumped at once (the command to zero in one step; the brake's
#: own delay and lag still bound the torque's fall) when its road fell away: the excess
#: torque has grown for FALL_STEPS steps in a row and lies between FALL_AWAY and 1 times
#: the torque the brake applies. An excess above the applied torque (the road pushing the
#: wheel backwards) is the wheel-tire torsional mode in the rim speed, not a road; ordinary
#: cycles past the peak stay below FALL_AWAY (docs/abs.md, rule 6).
FALL_AWAY = 0.5
FALL_STEPS = 3
DUMP_RATE_FACTOR = 1000.0


class AP(IntEnum):
    """Layout of the ABS parameter array (then ROAD_FIELDS values per road)."""

    SELECT = 0
    FIXED = 1
    SOURCE = 2
    RATE_FRONT = 3
    RATE_REAR = 4
    RELEASE_SPEED = 5
    RADIUS = 6
    DT = 7
    GUARD = 8  # release-rate factor of the fast release (frabs.abs.fsm)
    DEEP = 9  # slip multiple of lambda_max that triggers it (0: off, the paper's logic)
    RECOVERY = 10  # slip cap of the recovery hold, multiple of lambda_max (0: off)
    DUMP = 11  # engagement: dump to at most this fraction of the torque that locked (0: off)
    INERTIA_FRONT = 12  # [kg m^2] spin inertia of a front wheel (the fast release's)
    INERTIA_REAR = 13  # [kg m^2] ... of a rear wheel, with its share of the driveline
    BRAKE_LAG = 14  # [s] brake delay plus time constant
    FAST_SPEED = 15  # [m/s] the fast release acts above this speed
    RAISE = 16  # rate factor of a raise below T_bmin (1: k, the paper's; frabs.abs.fsm)
    N_ROADS = 17
    ROADS = 18


class RF(IntEnum):
    """Per-road fields."""

    MU = 0
    TMAX_F = 1
    TMAX_R = 2
    TMIN_F = 3
    TMIN_R = 4
    SMIN_F = 5
    SMIN_R = 6
    SMAX_F = 7
    SMAX_R = 8


ROAD_FIELDS = len(RF)


class AS(IntEnum):
    """Layout of the ABS state array: 3 values per wheel (q, torque, engaged), then these."""

    V_REF = 12  # [m/s] estimated vehicle speed
    SELECTED = 13  # index of the beta in use
    V_MEAS = 14  # [m/s] measured speed, low-passed over SPEED_FILTER_TIME
    SLIP = 15  # [-] braking slip of each wheel at the last step (4 values)
    OMEGA = 19  # [rad/s] measured speed of each wheel at the last step (4 values)
    OMEGA_RATE = 23  # [rad/s^2] its derivative, low-passed over OMEGA_RATE_FILTER_TIME (4)
    BETA = 27  # the adaptive ABS's beta in force, left side: one road row (ROAD_FIELDS)
    BETA_RIGHT = 27 + ROAD_FIELDS  # ... right side (the same row unless the road is split)
    APPLIED = 27 + 2 * ROAD_FIELDS  # [N m] torque each brake applies, modelled (4 values)
    EXCESS = 31 + 2 * ROAD_FIELDS  # [N m] each wheel's excess torque at the last step (4)
    FALLING = 35 + 2 * ROAD_FIELDS  # [steps] how long each excess has grown past FALL_AWAY (4)
    N = 39 + 2 * ROAD_FIELDS


@nb.njit(cache=True, inline="always")
def beta_row(s, i):
    """Where wheel ``i``'s beta starts in the adaptive ABS's state: each front wheel its
    side's row, both rear wheels the row of the side with less friction (select-low at the
    rear, which keeps the car's yaw stable on split friction: Bosch, *Automotive Handbook*,
    ABS control on split-mu; Savaresi & Tanelli, Ch. 4)."""
    if i == 0:
        return AS.BETA
    if i == 1:
        return AS.BETA_RIGHT
    if s[AS.BETA_RIGHT + RF.MU] < s[AS.BETA + RF.MU]:
        return AS.BETA_RIGHT
    return AS.BETA


@nb.njit(cache=True, inline="always")
def _fast_release(p, s, i, omega, slip, speed, acc, rate):
    """The fast release's rate factor for wheel ``i`` now (1: none), after updating its
    low-passed angular acceleration and its model of the applied torque: for a wheel that
    would lock before lowering at ``rate`` relieves it, DUMP_RATE_FACTOR if its road fell
    away, else GUARD; CEILING_RATE_FACTOR beyond CEILING_SLIP; none below FAST_SPEED."""
    h = p[AP.DT]
    if s[AS.OMEGA + i] == 0.0:
        s[AS.OMEGA + i] = omega
    rate_now = (omega - s[AS.OMEGA + i]) / h
    s[AS.OMEGA + i] = omega
    s[AS.OMEGA_RATE + i] += (rate_now - s[AS.OMEGA_RATE + i]) * min(1.0, h / OMEGA_RATE_FILTER_TIME)
    # the torque the brake applies: its commands through a first-order lag over its delay
    # and time constant (production ABS model the wheel pressure from their valve commands)
    s[AS.APPLIED + i] += (s[3 * i + 1] - s[AS.APPLIED + i]) * min(1.0, h / p[AP.BRAKE_LAG])
    if speed <= p[AP.FAST_SPEED]:
        s[AS.FALLING + i] = 0.0
        return 1.0
    inertia = p[AP.INERTIA_FRONT] if i < 2 else p[AP.INERTIA_REAR]
    radius = p[AP.RADIUS]
    # the torque beyond what the road takes, from the spin balance
    excess = inertia * (acc / radius - s[AS.OMEGA_RATE + i])
    grew = excess > s[AS.EXCESS + i]
    s[AS.EXCESS + i] = excess
    applied = s[AS.APPLIED + i]
    if grew and FALL_AWAY * applied < excess < applied:
        s[AS.FALLING + i] += 1.0
    else:
        s[AS.FALLING + i] = 0.0
    if will_lock(slip, speed, excess, inertia, radius, rate, p[AP.BRAKE_LAG]):
        if s[AS.FALLING + i] >= FALL_STEPS:
            return DUMP_RATE_FACTOR
        return p[AP.GUARD]
    if slip > CEILING_SLIP:
        return CEILING_RATE_FACTOR
    return 1.0


@nb.njit(cache=True)
def abs_step(p, s, meas, requested, command, flags):
    """One 1 ms step of the four-wheel ABS; fills ``command`` and ``flags`` (front, rear, beta)."""
    h = p[AP.DT]
    radius = p[AP.RADIUS]
    n_roads = int(p[AP.N_ROADS])
    select = int(p[AP.SELECT])
    if select == SELECT_FIXED:
        sel = int(p[AP.FIXED])
    elif select == SELECT_ORACLE:
        sel = 0
        best = 1e9
        for j in range(n_roads):
            gap = abs(p[AP.ROADS + j * ROAD_FIELDS + RF.MU] - meas[Meas.TRUE_MU])
            if gap < best:
                best = gap
                sel = j
    else:
        sel = int(s[AS.SELECTED])
    s[AS.SELECTED] = sel
    # the beta in force: a row of the road table, or the adaptive ABS's own rows, one per
    # side (which may lie between two roads, frabs.abs.adaptive)
    adaptive = select == SELECT_ADAPTIVE
    row = s if adaptive else p
    base = AP.ROADS + sel * ROAD_FIELDS
    braking = requested[0] > REQUEST_MIN or requested[2] > REQUEST_MIN
    omegas = meas[Meas.OMEGA_FL : Meas.OMEGA_RR + 1]
    s[AS.V_REF] = reference_step(s[AS.V_REF], omegas, radius, meas[Meas.ACC], braking, h)
    if s[AS.V_MEAS] == 0.0:
        s[AS.V_MEAS] = meas[Meas.SPEED]
    s[AS.V_MEAS] += (meas[Meas.SPEED] - s[AS.V_MEAS]) * min(1.0, h / SPEED_FILTER_TIME)
    speed = s[AS.V_REF] if int(p[AP.SOURCE]) == SOURCE_ESTIMATED else s[AS.V_MEAS]
    front_on = 0.0
    rear_on = 0.0
    for i in range(4):
        front = i < 2
        at = beta_row(s, i) if adaptive else base
        t_max = row[at + (RF.TMAX_F if front else RF.TMAX_R)]
        t_min = row[at + (RF.TMIN_F if front else RF.TMIN_R)]
        s_min = row[at + (RF.SMIN_F if front else RF.SMIN_R)]
        s_max = row[at + (RF.SMAX_F if front else RF.SMAX_R)]
        rate = p[AP.RATE_FRONT] if front else p[AP.RATE_REAR]
        req = requested[i]
        slip = braking_slip(omegas[i], radius, speed)
        slip_rate = (slip - s[AS.SLIP + i]) / h
        s[AS.SLIP + i] = slip
        guard = 1.0  # the fast release's rate factor for this wheel now (1: none)
        if p[AP.DEEP] > 0.0:  # the adaptive ABS only: the standard one skips the filter
            guard = _fast_release(p, s, i, omegas[i], slip, speed, meas[Meas.ACC], rate)
        q = int(s[3 * i])
        torque = s[3 * i + 1]
        engaged = s[3 * i + 2] > 0.0
        if req < REQUEST_MIN or speed < p[AP.RELEASE_SPEED]:
            engaged = False
        elif not engaged and slip >= s_max:
            engaged = True  # dump to the cycle's bottom line and wait for the slip to recover
            q = HOLD_LOW
            dump = t_min
            if p[AP.DUMP] > 0.0:  # the adaptive ABS: below the torque that made it lock
                dump = min(dump, p[AP.DUMP] * torque)
            torque = min(req, dump)
        if engaged:
            q, torque = fsm_step(
                q,
                torque,
                slip,
                req,
                t_max,
                t_min,
                s_min,
                s_max,
                rate,
                h,
                guard,
                p[AP.DEEP],
                p[AP.RECOVERY],
                slip_rate,
                p[AP.RAISE],
            )
            command[i] = torque
            if front:
                front_on = 1.0
            else:
                rear_on = 1.0
        else:
            command[i] = req
            torque = req
        s[3 * i] = q
        s[3 * i + 1] = torque
        s[3 * i + 2] = 1.0 if engaged else 0.0
    flags[0] = front_on
    flags[1] = rear_on
    flags[2] = sel


def pack(
    params: AbsParams,
    *,
    select: str,
    fixed_road: str | None,
    radius: float,
    dt: float,
    guard: float = 1.0,
    deep: float = 0.0,
    recovery: float = 0.0,
    dump: float = 0.0,
    raise_factor: float = 1.0,
    vehicle=None,
) -> tuple[np.ndarray, np.ndarray]:
    """The parameter and state arrays of the loop's ABS controller.

    ``guard``, ``deep``: the FSM's fast release (which needs ``vehicle``'s wheel inertias
    and brake lag); ``recovery``: its recovery hold; ``dump``: the engagement's dump, a
    fraction of the torque that locked; ``raise_factor``: the climb back to T_bmin (all off
    by default: the paper's logic; see :mod:`frabs.abs.fsm` and ENGAGE_DUMP).
    """
    choices = {"fixed": SELECT_FIXED, "oracle": SELECT_ORACLE, "adaptive": SELECT_ADAPTIVE}
    if select not in choices:
        raise FrabsError(f"unknown beta selection '{select}'")
    p = np.zeros(AP.ROADS + ROAD_FIELDS * len(params.roads))
    p[AP.SELECT] = choices[select]
    p[AP.FIXED] = params.index(fixed_road) if select == "fixed" else 0
    p[AP.SOURCE] = SOURCES[params.slip_source]
    p[AP.RATE_FRONT] = params.rate_front
    p[AP.RATE_REAR] = params.rate_rear
    p[AP.RELEASE_SPEED] = params.release_speed
    p[AP.RADIUS] = radius
    p[AP.DT] = dt
    p[AP.GUARD] = guard
    p[AP.DEEP] = deep
    p[AP.RECOVERY] = recovery
    p[AP.DUMP] = dump
    p[AP.RAISE] = raise_factor
    if deep > 0.0:
        if vehicle is None:
            raise FrabsError("the fast release needs the vehicle's wheel inertias and brake lag")
        p[AP.INERTIA_FRONT] = vehicle.wheel_inertia_front
        p[AP.INERTIA_REAR] = vehicle.wheel_inertia_rear
        p[AP.BRAKE_LAG] = vehicle.brake_delay + vehicle.brake_time_constant
        p[AP.FAST_SPEED] = FAST_RELEASE_SPEED
    p[AP.N_ROADS] = len(params.roads)
    for j, road in enumerate(params.roads):
        b = AP.ROADS + j * ROAD_FIELDS
        p[b + RF.MU] = road.mu
        p[b + RF.TMAX_F], p[b + RF.TMAX_R] = road.front.t_max, road.rear.t_max
        p[b + RF.TMIN_F], p[b + RF.TMIN_R] = road.front.t_min, road.rear.t_min
        p[b + RF.SMIN_F], p[b + RF.SMIN_R] = road.front.slip_min, road.rear.slip_min
        p[b + RF.SMAX_F], p[b + RF.SMAX_R] = road.front.slip_max, road.rear.slip_max
    s = np.zeros(AS.N)
    s[AS.BETA : AS.BETA + ROAD_FIELDS] = p[AP.ROADS : AP.ROADS + ROAD_FIELDS]
    s[AS.BETA_RIGHT : AS.BETA_RIGHT + ROAD_FIELDS] = p[AP.ROADS : AP.ROADS + ROAD_FIELDS]
    return p, s


def abs_mode_of(scenario) -> str:
    """The ABS mode a scenario asks for; ``road`` is the standard ABS of its road
    (the nearest named surface when the road is a friction value)."""
    from frabs.road import nearest_surface, parse_surface

    if scenario.abs != "road":
        return scenario.abs
    return nearest_surface(parse_surface(scenario.road_label).mu)


#: ABS modes of ``frabs simulate --abs``.
MODES = ("off", "dry", "wet", "snow", "ice", "oracle", "adaptive")


def make_controller(
    mode: str, vehicle, params: AbsParams | None = None, *, dt: float = 1e-3, estimator=None
):
    """The loop controller for an ABS mode (``None`` for ``off``).

    ``mode`` is ``off``, a road name of ``params`` (a standard ABS with that
    road's fixed beta), ``oracle`` or ``adaptive`` (``estimator``: the road
    models, directories or loaded; see :mod:`frabs.abs.adaptive`).
    """
    from frabs.abs.params import load
    from frabs.vehicle.hooks import CTRL_ABS
    from frabs.vehicle.simulator import Controller

    if mode == "off":
        return None
    params = params or load()
    if mode in ("oracle", "adaptive"):
        select, fixed = mode, None
    elif mode in params.names():
        select, fixed = "fixed", mode
    else:
        raise FrabsError(
            f"unknown ABS mode '{mode}' (use off, {', '.join(params.names())}, oracle or adaptive)"
        )
    p, s = pack(params, select=select, fixed_road=fixed, radius=vehicle.wheel_radius, dt=dt)
    if mode == "adaptive":
        if not estimator:
            raise FrabsError("the adaptive ABS needs trained road models (--models)")
        from frabs.abs.adaptive import adaptive_controller

        return adaptive_controller(vehicle, estimator, params, dt=dt)
    return Controller(kind=CTRL_ABS, params=p, state=s)
