"""Road friction read from the ABS's own cycles: the peak tire force of each front wheel.

Every time a front wheel passes lambda_max, the tire has just gone over the peak
of its friction curve, so the largest braking force of the cycle is the peak
force the road allows. The force is not measured; the ECU's model of its
wheels (:mod:`frabs.abs.wheels`) gives it from the spin balance (Savaresi &
Tanelli, *Active Braking Control Systems Design for Vehicles*, 2010, eq. 2.1):

    F_x = (T_b + J dw/dt) / r

with T_b the torque the brake applies by the ECU's brake model and dw/dt the
derivative of the measured wheel speed. The force is low-passed over
FORCE_FILTER_TIME (the wheel-speed noise, differentiated at 1 kHz, would
otherwise swamp it) and divided by the peak force of the tire the ECU believes
in at friction 1 and the wheel's vertical load (Magic Formula D_x, Pacejka,
*Tire and Vehicle Dynamics*, 3rd ed., eqs. 4.E12-4.E13; the load from the
nominal static split and the load transfer of the measured deceleration, eq.
2.2 of Savaresi & Tanelli). What is left is the friction the wheel used, on
the scale of the road's friction labels; its largest value over a cycle is the
road's friction. Every constant comes from the controller's knowledge
(:class:`frabs.abs.knowledge.ControllerKnowledge`), never from the plant.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from frabs.layout import layout
from frabs.vehicle.params import G
from frabs.vehicle.tire import peak_forces

#: Low-pass of the wheel's braking force [s]: the derivative of the measured wheel speed
#: (sigma 0.05 rad/s at 1 kHz) carries ~3 % of an icy road's peak force through it.
FORCE_FILTER_TIME = 0.02
#: The road's friction is the largest friction used over this long [s] (two half-windows):
#: a cycle that crosses lambda_max early, while the wheel still recovers from the last
#: release, has not reached the peak, the cycle before it has.
PEAK_WINDOW = 0.3


#: A peak is read this long [s] after a front wheel passes lambda_max: the force's 20 ms
#: low-pass and the tire's relaxation put the peak a little after the slip crossing (read
#: after 5 ms, the first cycle of a braking reads too low a friction, docs/abs.md).
PEAK_DELAY = 0.02

PeakParam = layout(
    "PeakParam",
    [
        ("INERTIA", 1, "nominal spin inertia of one front wheel [kg m^2]"),
        ("RADIUS", 1, "nominal wheel radius [m]"),
        ("STATIC_LOAD", 1, "nominal static load of one front wheel on level ground [N]"),
        ("TRANSFER", 1, "load moved onto one front wheel per m/s^2 of deceleration [kg]"),
        ("TRANSFER_TIME", 1, "lag of the load transfer [s]"),
        ("FILTER", 1, "FORCE_FILTER_TIME [s]"),
        ("DT", 1, "loop step [s]"),
        ("WINDOW", 1, "PEAK_WINDOW [s]"),
        ("TIRE", 0, "the believed front tire's coefficients, to the end"),
    ],
    doc="Parameters of the peak read (then the front tire's coefficients).",
)

PeakWheel = layout(
    "PeakWheel",
    [
        ("LOAD", 1, "estimated vertical load [N]"),
        ("FORCE", 1, "low-passed braking force [N]"),
        ("MAX_NOW", 1, "largest friction used in the current half-window [-]"),
        ("MAX_BEFORE", 1, "... in the half-window before [-]"),
        ("AGE", 1, "age of the current half-window [s]"),
        ("USED", 1, "friction used at the last step [-]"),
    ],
    doc="Peak-read state of one front wheel.",
)


def pack_peak(knowledge) -> np.ndarray:
    """The parameter array of :func:`peak_step` for the front wheels of ``knowledge``'s car
    (:class:`frabs.abs.knowledge.ControllerKnowledge`: nominal car, believed tire)."""
    vehicle = knowledge.vehicle
    head = np.zeros(PeakParam.TIRE)
    head[PeakParam.INERTIA] = vehicle.wheel_inertia_front
    head[PeakParam.RADIUS] = vehicle.wheel_radius
    head[PeakParam.STATIC_LOAD] = 0.5 * vehicle.mass * G * vehicle.front_axle_share
    head[PeakParam.TRANSFER] = 0.5 * vehicle.mass * vehicle.cog_height / vehicle.wheelbase
    head[PeakParam.TRANSFER_TIME] = vehicle.load_transfer_time
    head[PeakParam.FILTER] = FORCE_FILTER_TIME
    head[PeakParam.DT] = knowledge.dt
    head[PeakParam.WINDOW] = PEAK_WINDOW
    return np.concatenate([head, knowledge.tire_rows()[0]])


@nb.njit(cache=True, _nrt=False, inline="always")
def peak_step(pk, w, applied, omega, last, acc):
    """One step for one front wheel (state ``w``): returns the friction it uses now [-].

    ``applied`` [N m] the torque its brake applies (the ECU's brake model), ``omega`` and
    ``last`` [rad/s] its measured speed now and at the last step, ``acc`` [m/s^2] the
    measured longitudinal acceleration (negative braking).
    """
    h = pk[PeakParam.DT]
    load = pk[PeakParam.STATIC_LOAD] + pk[PeakParam.TRANSFER] * max(-acc, 0.0)
    if w[PeakWheel.LOAD] == 0.0:
        w[PeakWheel.LOAD] = load
    w[PeakWheel.LOAD] += (load - w[PeakWheel.LOAD]) * min(1.0, h / pk[PeakParam.TRANSFER_TIME])
    force = (applied + pk[PeakParam.INERTIA] * (omega - last) / h) / pk[PeakParam.RADIUS]
    w[PeakWheel.FORCE] += (force - w[PeakWheel.FORCE]) * min(1.0, h / pk[PeakParam.FILTER])
    dx, _ = peak_forces(w[PeakWheel.LOAD], 1.0, pk[PeakParam.TIRE :])
    return w[PeakWheel.FORCE] / max(dx, 1.0)  # the force over the tire's peak force at mu 1


@nb.njit(cache=True, _nrt=False, inline="always")
def peak_window(pk, w, used):
    """Add ``used`` to the wheel's window."""
    w[PeakWheel.AGE] += pk[PeakParam.DT]
    if w[PeakWheel.AGE] >= 0.5 * pk[PeakParam.WINDOW]:
        w[PeakWheel.MAX_BEFORE] = w[PeakWheel.MAX_NOW]
        w[PeakWheel.MAX_NOW] = 0.0
        w[PeakWheel.AGE] = 0.0
    w[PeakWheel.MAX_NOW] = max(w[PeakWheel.MAX_NOW], used)


@nb.njit(cache=True, _nrt=False, inline="always")
def peak_top(w):
    """The largest friction the wheel used over the window [-]."""
    return max(w[PeakWheel.MAX_NOW], w[PeakWheel.MAX_BEFORE])


@nb.njit(cache=True, _nrt=False, inline="always")
def peak_forget(w):
    """Empty the wheel's window (a new braking)."""
    w[PeakWheel.MAX_NOW] = 0.0
    w[PeakWheel.MAX_BEFORE] = 0.0
    w[PeakWheel.AGE] = 0.0
