"""Road friction read from the ABS's own cycles: the peak tire force of each front wheel.

Every time a front wheel passes lambda_max, the tire has just gone over the peak
of its friction curve, so the largest braking force of the cycle is the peak
force the road allows. The force is not measured; it follows from the wheel's
spin balance (Savaresi & Tanelli, *Active Braking Control Systems Design for
Vehicles*, 2010, eq. 2.1, J dw/dt = -T_b + r F_x):

    F_x = (T_b + J dw/dt) / r

with T_b the brake torque the ABS commanded, passed through the brake's delay
and first-order lag (the simulator's actuator model, ``frabs.vehicle.params``),
and dw/dt the derivative of the measured wheel speed. The force is low-passed
over FORCE_FILTER_TIME (the wheel-speed noise, differentiated at 1 kHz, would
otherwise swamp it) and divided by the peak force of the tire at friction 1 and
the wheel's vertical load (Magic Formula D_x, Pacejka, *Tire and Vehicle
Dynamics*, 3rd ed., eqs. 4.E12-4.E13; the load from the static split and the
load transfer of the measured deceleration, eq. 2.2 of Savaresi & Tanelli).
What is left is the friction the wheel used, on the scale of the road's
friction labels; its largest value over a cycle is the road's friction.
"""

from __future__ import annotations

from enum import IntEnum

import numba as nb
import numpy as np

from frabs.vehicle.params import G, tire_table
from frabs.vehicle.tire import peak_forces

#: Low-pass of the wheel's braking force [s]: the derivative of the measured wheel speed
#: (sigma 0.05 rad/s at 1 kHz) carries ~3 % of an icy road's peak force through it.
FORCE_FILTER_TIME = 0.02
#: The road's friction is the largest friction used over this long [s] (two half-windows):
#: a cycle that crosses lambda_max early, while the wheel still recovers from the last
#: release, has not reached the peak, the cycle before it has.
PEAK_WINDOW = 0.3


class PK(IntEnum):
    """Layout of the peak estimator's parameter array (then the front tire's MF coefficients)."""

    INERTIA = 0  # [kg m^2] spin inertia of one front wheel
    RADIUS = 1  # [m]
    BRAKE_LAG = 2  # [s] brake delay plus time constant
    STATIC_LOAD = 3  # [N] static load of one front wheel on level ground
    TRANSFER = 4  # [kg] load moved onto one front wheel per m/s^2 of deceleration: m h / (2 L)
    TRANSFER_TIME = 5  # [s] lag of the load transfer
    FILTER = 6  # [s] FORCE_FILTER_TIME
    DT = 7  # [s] loop step
    WINDOW = 8  # [s] PEAK_WINDOW
    TIRE = 9


class PW(IntEnum):
    """State of one front wheel (PW.N values per wheel)."""

    TORQUE = 0  # [N m] estimated applied brake torque
    OMEGA = 1  # [rad/s] wheel speed at the last step (0: none yet)
    FORCE = 2  # [N] low-passed braking force
    LOAD = 3  # [N] estimated vertical load
    MAX_NOW = 4  # [-] largest friction used in the current half-window
    MAX_BEFORE = 5  # [-] ... in the half-window before
    AGE = 6  # [s] age of the current half-window
    N = 7


def pack_peak(vehicle, dt: float) -> np.ndarray:
    """The parameter array of :func:`peak_step` for ``vehicle``'s front wheels."""
    head = np.zeros(PK.TIRE)
    head[PK.INERTIA] = vehicle.wheel_inertia_front
    head[PK.RADIUS] = vehicle.wheel_radius
    head[PK.BRAKE_LAG] = vehicle.brake_delay + vehicle.brake_time_constant
    head[PK.STATIC_LOAD] = 0.5 * vehicle.mass * G * vehicle.front_axle_share
    head[PK.TRANSFER] = 0.5 * vehicle.mass * vehicle.cog_height / vehicle.wheelbase
    head[PK.TRANSFER_TIME] = vehicle.load_transfer_time
    head[PK.FILTER] = FORCE_FILTER_TIME
    head[PK.DT] = dt
    head[PK.WINDOW] = PEAK_WINDOW
    return np.concatenate([head, tire_table(vehicle)[0]])


@nb.njit(cache=True, inline="always")
def peak_step(pk, w, omega, command, acc):
    """One step for one front wheel (state ``w``): returns the friction it uses now.

    ``omega`` [rad/s] measured wheel speed, ``command`` [N m] the brake torque the ABS
    sent, ``acc`` [m/s^2] measured longitudinal acceleration (negative braking).
    """
    h = pk[PK.DT]
    w[PW.TORQUE] += (command - w[PW.TORQUE]) * min(1.0, h / pk[PK.BRAKE_LAG])
    load = pk[PK.STATIC_LOAD] + pk[PK.TRANSFER] * max(-acc, 0.0)
    if w[PW.LOAD] == 0.0:
        w[PW.LOAD] = load
    w[PW.LOAD] += (load - w[PW.LOAD]) * min(1.0, h / pk[PK.TRANSFER_TIME])
    if w[PW.OMEGA] == 0.0:
        w[PW.OMEGA] = omega
    force = (w[PW.TORQUE] + pk[PK.INERTIA] * (omega - w[PW.OMEGA]) / h) / pk[PK.RADIUS]
    w[PW.OMEGA] = omega
    w[PW.FORCE] += (force - w[PW.FORCE]) * min(1.0, h / pk[PK.FILTER])
    dx, _ = peak_forces(w[PW.LOAD], 1.0, pk[PK.TIRE :])
    return w[PW.FORCE] / max(dx, 1.0)  # the force over the tire's peak force at friction 1


@nb.njit(cache=True, inline="always")
def peak_window(pk, w, used):
    """Add ``used`` to the wheel's window."""
    w[PW.AGE] += pk[PK.DT]
    if w[PW.AGE] >= 0.5 * pk[PK.WINDOW]:
        w[PW.MAX_BEFORE] = w[PW.MAX_NOW]
        w[PW.MAX_NOW] = 0.0
        w[PW.AGE] = 0.0
    w[PW.MAX_NOW] = max(w[PW.MAX_NOW], used)


@nb.njit(cache=True, inline="always")
def peak_top(w):
    """The largest friction the wheel used over the window."""
    return max(w[PW.MAX_NOW], w[PW.MAX_BEFORE])


@nb.njit(cache=True, inline="always")
def peak_forget(w):
    """Empty the wheel's window (a new braking)."""
    w[PW.MAX_NOW] = w[PW.MAX_BEFORE] = w[PW.AGE] = 0.0
