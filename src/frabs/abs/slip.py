"""Wheel slip for the ABS, and the vehicle-speed reference it needs.

Braking slip lambda = (v - omega r - dv_tol) / v >= 0 (the magnitude of the ISO
slip when braking, less a small speed band against sensor noise, see
SLIP_TOLERANCE). The vehicle speed v comes from one of two references:

* ``measured``: the vehicle-speed sensor, as the paper's ABS (Sec. V-A);
* ``estimated``: a reference built from the wheel speeds and the
  accelerometer, in the spirit of Savaresi & Tanelli (2010), Ch. 5: when the
  car is not braking, the undriven front wheels roll freely and give the
  speed; while braking, the accelerometer integrates the speed forward and the
  fastest wheel is a lower bound (no wheel turns faster than the car rolls
  when all four brake), with a slow pull towards it that cancels the
  accelerometer's bias.
"""

from __future__ import annotations

import numba as nb

SOURCE_MEASURED = 0
SOURCE_ESTIMATED = 1
SOURCES = {"measured": SOURCE_MEASURED, "estimated": SOURCE_ESTIMATED}

#: A braking slip beyond this is a locked wheel: the ABS's lock prediction
#: (:func:`frabs.abs.shape.will_lock`) and the simulator's lock statistics use it.
LOCKED_SLIP = 0.95
#: Below this speed [m/s] slip is computed as if the car moved at it (no division by ~0).
SLIP_SPEED_FLOOR = 1.0
#: Speed difference [m/s] the slip ignores: lambda = (v - omega r - dv_tol) / v. The
#: measured speeds carry about 0.05 m/s of error (0.13 m/s white noise over the 10 ms
#: mean, a per-run offset of 0.03 m/s, wheel-speed noise; SensorParams), which at a
#: few m/s is a slip of 0.01-0.02 -- half the ice beta's lambda_max. Without the band
#: the logic reads noise as slip at low speed and lowers the torque until the car
#: creeps down a slope instead of stopping (found by the standard campaign). 0.1 m/s
#: is about twice that error; production ABS likewise bound their slip thresholds
#: by a wheel-speed difference (Bosch, Automotive Handbook, "Antilock braking
#: system"; Burckhardt, Fahrwerktechnik: Radschlupf-Regelsysteme, 1993).
SLIP_TOLERANCE = 0.1
#: Pull of the estimated reference towards the fastest wheel while braking [1/s].
REFERENCE_GAIN = 2.0
#: Fastest rise of the reference while braking [m/s^2]: a wheel spinning back up after a
#: slip cycle overshoots the car's speed, and the car does not speed up while braking.
REFERENCE_MAX_RISE = 1.0


@nb.njit(cache=True, _nrt=False, inline="always")
def braking_slip(omega, radius, speed):
    """Braking slip magnitude of one wheel [-], zero in traction."""
    v = max(speed, SLIP_SPEED_FLOOR)
    slip = (v - omega * radius - SLIP_TOLERANCE) / v
    return slip if slip > 0.0 else 0.0


@nb.njit(cache=True, _nrt=False, inline="always")
def reference_step(v_ref, omegas, radius, acc, braking, h):
    """Advance the estimated vehicle speed [m/s] by one step ``h``.

    ``omegas`` are the measured wheel speeds (fl, fr, rl, rr), ``acc`` the
    measured longitudinal acceleration [m/s^2], ``braking`` whether the brakes
    act.
    """
    fastest = max(max(omegas[0], omegas[1]), max(omegas[2], omegas[3])) * radius
    if not braking:
        return 0.5 * (omegas[0] + omegas[1]) * radius  # free-rolling front wheels
    predicted = v_ref + h * acc
    if fastest >= predicted:  # a wheel faster than predicted: believe it only as far as the
        return min(fastest, v_ref + h * REFERENCE_MAX_RISE)  # car can speed up while braking
    return predicted + REFERENCE_GAIN * h * (fastest - predicted)
