"""The friction-aware ABS's model of its own wheels and brakes, from sensors and commands.

Everything here is what an ECU can know: the torque its brakes apply is its
own commands through the nominal brake's lag (production ABS model the wheel
pressure from their valve commands the same way; Bosch, *Automotive
Handbook*, ABS), and a wheel's angular acceleration is the derivative of its
measured speed. From these and the measured deceleration the spin balance of
the wheel (Savaresi & Tanelli, *Active Braking Control Systems Design for
Vehicles*, 2010, eq. 2.1, J dw/dt = -T_b + r F_x) gives

* the torque beyond what the road takes, J (a/r - dw/dt) (the lock release,
  :mod:`frabs.abs.shape`), and
* the braking force the road gives, F_x = (T_b + J dw/dt) / r (the peak-force
  friction read, :mod:`frabs.abs.peak`).

Per wheel (fl, fr, rl, rr) the state (:data:`WheelModel`) holds the applied
torque, the last measured speed, the low-passed acceleration and the excess
torque with its growth counter. :func:`observe` runs before the wheels' step
(the acceleration), :func:`apply` after it (the brake model takes the new
commands), :func:`remember` at the end of the step (the speeds of this step
become the last ones).
"""

from __future__ import annotations

import numba as nb

from frabs.layout import layout

#: Low-pass of each wheel's measured angular acceleration [s]: takes the differentiated
#: sensor noise (sigma 0.05 rad/s at 1 kHz, ~70 rad/s^2) down to ~20 rad/s^2, a twentieth
#: of what a wheel whose road fell away shows.
OMEGA_RATE_FILTER_TIME = 0.005

WheelModel = layout(
    "WheelModel",
    [
        ("APPLIED", 4, "brake torque each brake applies, modelled from the commands [N m]"),
        ("OMEGA_LAST", 4, "measured wheel speed at the last step [rad/s] (0: none yet)"),
        ("OMEGA_RATE", 4, "measured wheel acceleration, low-passed [rad/s^2]"),
        ("EXCESS", 4, "torque beyond what the road takes, at the last step [N m]"),
        ("FALLING", 4, "steps in a row the excess has grown within the fall-away band"),
        ("SCALE", 4, "learned ratio of the true rolling speed to omega times the radius [-]"),
    ],
    doc="The ECU's model of its wheels and brakes (4 values per field).",
)


@nb.njit(cache=True, _nrt=False, inline="always")
def last_omega(m, i, omega):
    """Wheel ``i``'s speed at the last step [rad/s] (this one's at the first step)."""
    last = m[WheelModel.OMEGA_LAST + i]
    return omega if last == 0.0 else last


@nb.njit(cache=True, _nrt=False, inline="always")
def observe(m, i, omega, h):
    """Update wheel ``i``'s low-passed acceleration with its measured speed ``omega``."""
    rate_now = (omega - last_omega(m, i, omega)) / h
    at = WheelModel.OMEGA_RATE + i
    m[at] += (rate_now - m[at]) * min(1.0, h / OMEGA_RATE_FILTER_TIME)


@nb.njit(cache=True, _nrt=False, inline="always")
def apply(m, command, h, lag):
    """The brake model takes this step's commands [N m]: a first-order lag of ``lag`` [s]."""
    for i in range(4):
        at = WheelModel.APPLIED + i
        m[at] += (command[i] - m[at]) * min(1.0, h / lag)


@nb.njit(cache=True, _nrt=False, inline="always")
def remember(m, omegas):
    """This step's measured wheel speeds become the last ones."""
    for i in range(4):
        m[WheelModel.OMEGA_LAST + i] = omegas[i]


@nb.njit(cache=True, _nrt=False, inline="always")
def calibrate(m, meas_speed, omegas, radius, h, time_constant, limit):
    """Rule 16: learn each front wheel's speed scale from a free-rolling step (the caller
    decides it is one), ``meas_speed / (omega r)``, over ``time_constant`` [s], within
    1 +- ``limit``; the rear wheels take the front mean (the same tires)."""
    for i in range(2):
        rolling = omegas[i] * radius
        if rolling > 0.0:
            target = min(max(meas_speed / rolling, 1.0 - limit), 1.0 + limit)
            at = WheelModel.SCALE + i
            m[at] += (target - m[at]) * min(1.0, h / time_constant)
    mean = 0.5 * (m[WheelModel.SCALE] + m[WheelModel.SCALE + 1])
    m[WheelModel.SCALE + 2] = mean
    m[WheelModel.SCALE + 3] = mean


@nb.njit(cache=True, _nrt=False, inline="always")
def excess_torque(m, i, acc, radius, inertia):
    """Torque [N m] beyond what the road takes: J (a/r - dw/dt) of the spin balance."""
    return inertia * (acc / radius - m[WheelModel.OMEGA_RATE + i])
