"""The input guard around a controller step: sensor faults are found before they reach the
logic, the brakes are held, then handed back to the driver, and the logic resumes when the
readings are valid again.

Every step each channel is screened (:func:`screen`): a reading that is not finite, a
pedal outside [0, 1], a negative or non-finite torque request, a frozen reading, or a
pedal that stays put while the driver's request moves (:data:`PEDAL_DRIFT`). A missing
sample (a dropout) reaches the controller as NaN.

**Frozen readings: plausibility between channels.** A reading that keeps exactly the same
value for :data:`FROZEN_TIME` while the car brakes above :data:`FROZEN_MIN_SPEED` (speed,
acceleration, each wheel speed) is suspect, and exact repetition is only one clue. A
noise-free or quantised signal repeats as a matter of course: a bus signal holds one
value until the quantity moves by its resolution (0.01 m/s^2 of a steady deceleration is
a long wait), and an ideal sensor of a test bench or a co-simulation reads -7.0 for as
long as the car decelerates at 7 m/s^2. So a suspect reading is at fault when

* it had been **lively** before it stopped: it moved back against its previous move on
  at least :data:`LIVELY_MIN` of the steps (an EWMA over :data:`LIVELY_TIME`), which
  white noise does on two steps in three and a trend, a quantised or a noise-free signal
  almost never: a noisy sensor that stops dead is stuck; or
* it is **implausible against the other channels**, as production ABS and ESC units check
  their sensors against each other: a speed held while the accelerometer says the car
  slowed by more than :data:`HOLD_DV` plus :data:`ACC_TRUST` per second of the hold; a
  wheel speed held while the vehicle speed moved by as much.

A held accelerometer that was not lively is no fault: the readings hold no yaw rate, and
in a yawing, sliding car the body-frame acceleration and the slope of the body-frame speed
part by yaw rate x lateral speed (split-mu stops of the ``standard`` spec: the speed falls
at 8-18 m/s^2 while the accelerometer reads about 0), so nothing tells a stuck
accelerometer from a spinning car.

A steady, consistent signal is not a fault. Then:

* **one wheel speed at fault**, its axle mate good: the step is accepted and the logic
  reads that wheel at its mate's speed (status :data:`STATUS_WHEEL_SUBSTITUTED`): the
  other wheels keep their own readings and all four keep modulating;
* **the vehicle speed at fault**, the accelerometer good: for up to
  :data:`SPEED_RECKON_TIME` the logic reads the last valid speed moved on by the measured
  acceleration (status :data:`STATUS_SPEED_RECKONED`);
* **any other fault** (the accelerometer, the pedal, the motor torque, the slope, a
  request, both wheels of an axle, a speed fault beyond its reckoning): the step is
  rejected. The logic's state is left as it was (a NaN would otherwise poison its filters
  for good) and the outputs of the last accepted step are repeated: a hold, as the
  four-state logic's own hold phases;
* **a fault longer than** :data:`FALLBACK_TIME`: the brakes are never left at a held
  torque. Each wheel gets the driver's request (its last valid one where the request
  itself is at fault), the plain braking of a car whose ABS has switched itself off and
  lit its warning lamp (status :data:`STATUS_FALLBACK`, ABS flags off);
* the first step whose readings are valid again resumes the logic from its held state.

The flags carry the step's status bits (``Flag.STATUS``) and the channels at fault
(``Flag.FAULTS``, :data:`FAULT_SPEED` ...). The guard's own state sits in the first block of
the controller's state (:data:`Held`), so the generated C (:mod:`frabs.deploy`) and the
simulator run the same guard, translated from these kernels.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from frabs.abs.adaptive import adaptive_step
from frabs.abs.adaptive_layout import AdaptiveParam
from frabs.abs.outputs import Flag
from frabs.abs.standard import REQUEST_MIN, AbsParam, standard_step
from frabs.layout import layout
from frabs.vehicle.measurements import Meas

#: Status bits of a step (0: accepted with every reading valid).
STATUS_NONFINITE = 1  # a reading or a request is NaN or infinite (a dropout reads NaN)
STATUS_PEDAL_RANGE = 2  # the brake pedal lies outside [0, 1]
STATUS_NEGATIVE_REQUEST = 4  # a requested torque below 0
STATUS_FROZEN = 8  # a reading frozen while it must move (FROZEN_TIME, PEDAL_DRIFT)
STATUS_WHEEL_SUBSTITUTED = 16  # accepted: a faulty wheel speed read at its axle mate's
STATUS_FALLBACK = 32  # a fault longer than FALLBACK_TIME: the driver's request passed through
STATUS_SPEED_RECKONED = 64  # accepted: the speed dead-reckoned from its last valid reading
#: Status bits of a rejected step (the logic does not run).
STATUS_REJECTED = STATUS_NONFINITE | STATUS_PEDAL_RANGE | STATUS_NEGATIVE_REQUEST | STATUS_FROZEN

#: Fault bits of the channels (``Flag.FAULTS``); the wheel speeds are FAULT_OMEGA_FL << i.
FAULT_SPEED = 1
FAULT_ACC = 2
FAULT_OMEGA_FL = 4  # then 8, 16, 32: front right, rear left, rear right
FAULT_WHEELS = 4 | 8 | 16 | 32
FAULT_PEDAL = 64
FAULT_MOTOR_TORQUE = 128
FAULT_SLOPE = 256
FAULT_REQUEST = 512

#: A reading that keeps the same value this long [s] while the car brakes is frozen. frabs
#: reads every sensor each 1 ms step; a production wheel-speed or speed signal arrives every
#: 10-20 ms, so 50 ms is 2.5-5 of its periods (a late message is no fault), while a braking
#: car's speed moves by 0.05 m/s in 50 ms even at 1 m/s^2 (several steps of a 0.01 m/s
#: signal) and a wheel under ABS cycling by metres per second. On the clean test drive (every
#: ABS mode, noisy sensors) and noise-free straight stops on four roads it never fires
#: (tests/test_guard_faults.py; the runs stay bit for bit as without the check).
FROZEN_TIME = 0.05
#: Frozen readings are looked for only above this speed [m/s] (the ABS lets go at 2.5 m/s,
#: and a car at rest reads a constant speed).
FROZEN_MIN_SPEED = 3.0
#: Time constant [s] of the EWMA of how often a reading turns back against its previous
#: move (2/3 of the steps for white noise; near 0 for a trend, a quantised or a noise-free
#: signal, whose turns are those of the car's own oscillations, a few per second).
LIVELY_TIME = 0.2
#: A reading that turned back on at least this share of the steps before it stopped is a
#: noisy sensor that is stuck: frozen on repetition alone. frabs's noisy sensors (white
#: noise at 1 kHz) turn on about 0.67; a CAN signal ramping with the pedal, on none.
LIVELY_MIN = 0.3
#: The speed change [m/s] a held reading may miss: a bus signal's resolution (opendbc's
#: wheel and vehicle speed signals: 0.01-0.0625 km/h, at most 0.017 m/s) with margin.
HOLD_DV = 0.1
#: What the accelerometer may be off by [m/s^2] when it judges a held speed: its offset
#: (SensorParams.acc_bias 0.05 per run; MEMS accelerometers of ESC units are specified to a
#: few tenths of a m/s^2 of zero-g offset; the robust campaign draws +-0.3).
ACC_TRUST = 0.5
#: The pedal reading is frozen when it keeps its value for FROZEN_TIME while the driver's
#: front request stands more than this fraction of itself (and REQUEST_MIN) away from where
#: it was when the pedal last moved (the request follows the pedal: the pedal is its cause).
PEDAL_DRIFT = 0.1
#: A fault longer than this [s] hands the brakes to the driver. The four-state logic holds a
#: torque until the slip answers; without a valid reading nothing answers, and a torque held
#: above what the road carries locks the wheel in J omega / dT: a front wheel of our car
#: (J = 1.0 kg m^2, VehicleParams) at 25 m/s (82 rad/s) with 1000 N m too much in ~0.08 s.
#: Beyond that, plain braking is what the driver asks and what a car whose ABS has switched
#: itself off gives: the regulations ask a sensor anomaly to light a warning signal and the
#: service brake to keep a residual performance (Directive 71/320/EEC, Annex X, 4.1 and 4.5;
#: UN ECE R13-H, Annex 6).
FALLBACK_TIME = 0.1
#: A faulty speed reading is replaced by the last valid one moved on by the accelerometer for
#: this long [s]. The error grows with the accelerometer's offset: at 0.1 m/s^2 (twice the
#: per-run offset of frabs's sensor, SensorParams.acc_bias) 0.05 m/s in 0.5 s, half the
#: slip's tolerance band (frabs.abs.slip.SLIP_TOLERANCE); at the few tenths of a m/s^2 of an
#: uncalibrated ESC accelerometer, about the band.
SPEED_RECKON_TIME = 0.5

#: Readings screened for a frozen value: speed, acceleration, the four wheel speeds (their
#: Meas indices are consecutive, their fault bits 1 << c).
_WATCHED = 6

Held = layout(
    "Held",
    [
        ("COMMAND", 4, "brake torque commands of the last accepted step [N m]"),
        ("FLAGS", int(Flag.N), "its flags (frabs.abs.outputs.Flag)"),
        ("REJECTED", 1, "rejected steps in a row"),
        ("LAST", _WATCHED, "the last speed, acceleration and wheel speed readings"),
        ("SAME", _WATCHED, "steps each has kept its value while the car brakes"),
        ("MOVE", _WATCHED, "each reading's last non-zero change from one step to the next"),
        ("LIVELY", _WATCHED, "EWMA of each reading's turns against its last move [-]"),
        ("HOLD_LIVELY", _WATCHED, "that EWMA when the reading's hold began [-]"),
        (
            "HOLD_REF",
            _WATCHED,
            "each hold's reference: the speed's integrated acc [m/s], the "
            "wheels' speed estimate at the hold's start [m/s]",
        ),
        ("PEDAL", 1, "the last brake pedal reading [-]"),
        ("PEDAL_REQUEST", 1, "the front request when the pedal reading last moved [N m]"),
        ("PEDAL_SAME", 1, "steps the pedal has stayed put while the request moved"),
        ("REQUEST", 4, "the last valid torque request of each wheel [N m]"),
        ("V_EST", 1, "the speed estimate: the last valid reading, moved on by the acc [m/s]"),
        ("RECKONED", 1, "steps the speed estimate has been moved on by the accelerometer"),
        ("MEAS", int(Meas.N), "the readings handed to the logic (substitutes in place)"),
    ],
    doc="The guard's block at the start of a guarded controller's state.",
)


@nb.njit(cache=True, _nrt=False, inline="always")
def input_status(meas, requested):
    """Status bits of one step's inputs that need no history (0: all finite and in range)."""
    status = 0
    finite = (
        math.isfinite(meas[Meas.SPEED])
        and math.isfinite(meas[Meas.ACC])
        and math.isfinite(meas[Meas.OMEGA_FL])
        and math.isfinite(meas[Meas.OMEGA_FR])
        and math.isfinite(meas[Meas.OMEGA_RL])
        and math.isfinite(meas[Meas.OMEGA_RR])
        and math.isfinite(meas[Meas.BRAKE_PEDAL])
        and math.isfinite(meas[Meas.MOTOR_TORQUE])
        and math.isfinite(meas[Meas.SLOPE])
    )
    if not finite:
        status |= STATUS_NONFINITE
    for i in range(4):
        if not math.isfinite(requested[i]):
            status |= STATUS_NONFINITE
        elif requested[i] < 0.0:
            status |= STATUS_NEGATIVE_REQUEST
    pedal = meas[Meas.BRAKE_PEDAL]
    if math.isfinite(pedal) and (pedal < 0.0 or pedal > 1.0):
        status |= STATUS_PEDAL_RANGE
    return status


@nb.njit(cache=True, _nrt=False, inline="always")
def _count_repeats(s, meas, requested, h):
    """Count the steps each watched reading has kept its value while the car brakes, follow
    how lively each is, and carry each hold's reference (the module docstring)."""
    speed = meas[Meas.SPEED]
    if not math.isfinite(speed):
        speed = s[Held.LAST]
    braking = requested[0] > REQUEST_MIN or requested[2] > REQUEST_MIN
    moving = braking and speed > FROZEN_MIN_SPEED
    rate = h / LIVELY_TIME
    for c in range(_WATCHED):
        x = meas[Meas.SPEED + c]
        wheel_at_rest = c >= 2 and x == 0.0  # a locked wheel reads zero, it is no fault
        held = x == s[Held.LAST + c]
        if moving and held and not wheel_at_rest:
            if s[Held.SAME + c] == 0.0:  # a hold begins: its liveliness and reference
                s[Held.HOLD_LIVELY + c] = s[Held.LIVELY + c]
                s[Held.HOLD_REF + c] = 0.0 if c < 2 else s[Held.V_EST]
            s[Held.SAME + c] += 1.0
        else:
            s[Held.SAME + c] = 0.0
        move = x - s[Held.LAST + c]
        turned = 0.0
        if move != 0.0 and math.isfinite(move):
            turned = 1.0 if move * s[Held.MOVE + c] < 0.0 else 0.0
            s[Held.MOVE + c] = move
        s[Held.LIVELY + c] += (turned - s[Held.LIVELY + c]) * rate
        s[Held.LAST + c] = x
    acc = meas[Meas.ACC]
    if s[Held.SAME] > 0.0 and math.isfinite(acc):
        s[Held.HOLD_REF] += h * acc  # the speed change the accelerometer saw in the hold


@nb.njit(cache=True, _nrt=False, inline="always")
def _implausible(s, c, h):
    """Whether held reading ``c`` contradicts the other channels (the module docstring; an
    accelerometer never does)."""
    span = s[Held.SAME + c] * h
    if c == 0:  # the speed, against the integrated acceleration
        return abs(s[Held.HOLD_REF]) > HOLD_DV + ACC_TRUST * span
    if c == 1:
        return False
    moved = abs(s[Held.V_EST] - s[Held.HOLD_REF + c])  # a wheel, against the vehicle speed
    return moved > HOLD_DV + ACC_TRUST * span


@nb.njit(cache=True, _nrt=False, inline="always")
def _count_pedal_drift(s, meas, requested):
    """Count the steps the pedal reading has stayed put while the driver's front request
    moved away from where it was when the pedal last moved."""
    pedal = meas[Meas.BRAKE_PEDAL]
    request = requested[0]
    if pedal != s[Held.PEDAL] or not math.isfinite(request):
        s[Held.PEDAL] = pedal
        s[Held.PEDAL_REQUEST] = request
        s[Held.PEDAL_SAME] = 0.0
        return
    before = s[Held.PEDAL_REQUEST]
    drift = abs(request - before)
    if drift > REQUEST_MIN and drift > PEDAL_DRIFT * max(request, before):
        s[Held.PEDAL_SAME] += 1.0
    else:
        s[Held.PEDAL_SAME] = 0.0


@nb.njit(cache=True, _nrt=False, inline="always")
def _reckon_speed(s, meas, faults, h):
    """Carry the speed estimate: the reading while it is valid and moving, else the last one
    moved on by the accelerometer (NaN when the accelerometer is at fault too)."""
    repeating = s[Held.SAME] > 0.0
    if faults & FAULT_SPEED == 0 and not repeating:
        s[Held.V_EST] = meas[Meas.SPEED]
        s[Held.RECKONED] = 0.0
    elif faults & FAULT_ACC == 0:
        s[Held.V_EST] += h * meas[Meas.ACC]
        s[Held.RECKONED] += 1.0
    else:
        s[Held.V_EST] = math.nan


@nb.njit(cache=True, _nrt=False, inline="always")
def screen(s, meas, requested, h):
    """Screen one step's inputs; returns ``(status, faults)`` (bits :data:`STATUS_NONFINITE`
    ..., :data:`FAULT_SPEED` ...) and leaves in ``s[Held.MEAS:]`` the readings the logic is
    to get: ``meas``, with a faulty wheel read at its axle mate's speed and a faulty speed
    dead-reckoned (the module docstring)."""
    status = input_status(meas, requested)
    faults = 0
    frozen_steps = FROZEN_TIME / h - 0.5
    _count_repeats(s, meas, requested, h)
    _count_pedal_drift(s, meas, requested)
    for c in range(_WATCHED):
        if s[Held.SAME + c] > frozen_steps and (
            s[Held.HOLD_LIVELY + c] >= LIVELY_MIN or _implausible(s, c, h)
        ):
            faults |= 1 << c
            status |= STATUS_FROZEN
        if not math.isfinite(meas[Meas.SPEED + c]):
            faults |= 1 << c
    pedal = meas[Meas.BRAKE_PEDAL]
    if not (pedal >= 0.0 and pedal <= 1.0):
        faults |= FAULT_PEDAL
    elif s[Held.PEDAL_SAME] > frozen_steps:
        faults |= FAULT_PEDAL
        status |= STATUS_FROZEN
    if not math.isfinite(meas[Meas.MOTOR_TORQUE]):
        faults |= FAULT_MOTOR_TORQUE
    if not math.isfinite(meas[Meas.SLOPE]):
        faults |= FAULT_SLOPE
    for i in range(4):
        if math.isfinite(requested[i]) and requested[i] >= 0.0:
            s[Held.REQUEST + i] = requested[i]
        else:
            faults |= FAULT_REQUEST
    for j in range(Meas.N):
        s[Held.MEAS + j] = meas[j]
    _reckon_speed(s, meas, faults, h)
    handled = 0
    reckoned = s[Held.RECKONED] * h <= SPEED_RECKON_TIME + 0.5 * h
    if faults & FAULT_SPEED != 0 and math.isfinite(s[Held.V_EST]) and reckoned:
        s[Held.MEAS + Meas.SPEED] = s[Held.V_EST]
        handled |= FAULT_SPEED
    wheels = faults & FAULT_WHEELS
    for i in range(4):
        own = FAULT_OMEGA_FL << i
        mate = FAULT_OMEGA_FL << (i ^ 1)
        if wheels & own != 0 and wheels & mate == 0:
            s[Held.MEAS + Meas.OMEGA_FL + i] = meas[Meas.OMEGA_FL + (i ^ 1)]
            handled |= own
    if faults != 0 and handled == faults:  # every fault has a substitute: accepted
        status = 0
        if handled & FAULT_SPEED != 0:
            status |= STATUS_SPEED_RECKONED
        if handled & FAULT_WHEELS != 0:
            status |= STATUS_WHEEL_SUBSTITUTED
    return status, faults


@nb.njit(cache=True, _nrt=False, inline="always")
def _release(s, status, faults, h, command, flags):
    """The outputs to the caller: the logic's (held while rejected), or after a fault longer
    than FALLBACK_TIME the driver's last valid request; the status and faults among the
    flags. Returns the status."""
    for i in range(Flag.N):
        flags[i] = s[Held.FLAGS + i]
    fallback = s[Held.REJECTED] > FALLBACK_TIME / h + 0.5
    if fallback:
        status |= STATUS_FALLBACK
        for i in range(4):
            command[i] = s[Held.REQUEST + i]
        flags[Flag.ABS_FRONT] = 0.0
        flags[Flag.ABS_REAR] = 0.0
    else:
        for i in range(4):
            command[i] = s[Held.COMMAND + i]
    flags[Flag.STATUS] = status
    flags[Flag.FAULTS] = faults
    return status


@nb.njit(cache=True, _nrt=False)
def guarded_adaptive_step(p, s, meas, requested, command, flags):
    """:func:`frabs.abs.adaptive.adaptive_step` behind the input guard; returns the status.

    ``s`` is the guard's block (:data:`Held`) followed by the adaptive ABS's state.
    """
    h = p[int(p[AdaptiveParam.ABS_AT]) + AbsParam.DT]
    status, faults = screen(s, meas, requested, h)
    if status & STATUS_REJECTED == 0:
        core = s[Held.N :]
        seen = s[Held.MEAS : Held.MEAS + Meas.N]
        held_command = s[Held.COMMAND : Held.COMMAND + 4]
        held_flags = s[Held.FLAGS : Held.FLAGS + Flag.N]
        adaptive_step(p, core, seen, requested, held_command, held_flags)
        s[Held.REJECTED] = 0.0
    else:
        s[Held.REJECTED] += 1.0
    return _release(s, status, faults, h, command, flags)


@nb.njit(cache=True, _nrt=False)
def guarded_standard_step(p, s, meas, true_mu, requested, command, flags):
    """:func:`frabs.abs.standard.standard_step` behind the input guard; returns the status."""
    h = p[AbsParam.DT]
    status, faults = screen(s, meas, requested, h)
    if status & STATUS_REJECTED == 0:
        core = s[Held.N :]
        seen = s[Held.MEAS : Held.MEAS + Meas.N]
        held_command = s[Held.COMMAND : Held.COMMAND + 4]
        held_flags = s[Held.FLAGS : Held.FLAGS + Flag.N]
        standard_step(p, core, seen, true_mu, requested, held_command, held_flags)
        s[Held.REJECTED] = 0.0
    else:
        s[Held.REJECTED] += 1.0
    return _release(s, status, faults, h, command, flags)


def held_state(core: np.ndarray, beta: float, selected: float, mu_hat: float) -> np.ndarray:
    """A guarded controller's initial state: the guard's block (no command, the flags of no
    step yet, no reading seen) followed by ``core``."""
    held = np.zeros(Held.N)
    held[Held.FLAGS + Flag.BETA] = beta
    held[Held.FLAGS + Flag.SELECTED] = selected
    held[Held.FLAGS + Flag.MU_HAT] = mu_hat
    held[Held.FLAGS + Flag.MU_BETA] = np.nan
    held[Held.LAST : Held.LAST + _WATCHED] = np.nan  # no reading yet: nothing repeats
    held[Held.PEDAL] = np.nan
    held[Held.V_EST] = np.nan
    return np.concatenate([held, core])
