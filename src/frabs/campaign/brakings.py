"""What each braking starts with: the row in force, when it engages, when the right row comes.

For a run's log and its braking events (:class:`frabs.sim.simulator.BrakingEvent`),
per braking, with t = 0 at its onset (the first log sample after the pedal passes the
scenario's event threshold: within 1 ms at the test drive's 1 kHz, 50 ms at 20 Hz):

``onset``
    the class whose beta row is in force at the onset (``abs_beta``), and ``right``,
    the class nearest the true friction there (the oracle's choice: the ABS table's
    row nearest the mean friction under the car);
``engaged_s``, ``at_engagement``
    the first sample with the ABS active on either axle, and the class then;
``latency_s``
    the first time the row in force is the right one (0: right at onset; None:
    never in the braking); the right class follows the road along the braking;
``right_share``
    the share of the braking's samples braked with the right row;
``changes``
    the changes of the row in force during the braking, ``[t, class]``;
``lock_s``, ``lock_wheel``, ``left_stable_s``, ``at_departure``
    for a braking with a lock (braking slip past :data:`frabs.abs.slip.LOCKED_SLIP`
    above 15 km/h): when and which wheel locked first, when that wheel last left
    stable slip before it (its braking slip passed the slip at the tire's peak on
    its own road, at the tire's nominal load), and the row in force then.

The resolution is the log's: 1 ms for the test drive's sweeps
(:mod:`frabs.paper.sweep`), 50 ms for a campaign's stops (the estimator's
Ts, on which its changes fall).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np

from frabs.abs.slip import LOCKED_SLIP
from frabs.sim.simulator import LOCK_SPEED

WHEELS = ("fl", "fr", "rl", "rr")
#: Changes of the row listed per braking at most (a braking with more lists the first).
MAX_CHANGES = 12


def nearest_rows(mu: np.ndarray, row_mus: Sequence[float]) -> np.ndarray:
    """Index of the row whose friction label is nearest each ``mu`` (the first of a tie)."""
    gaps = np.abs(np.asarray(mu, dtype=float)[:, None] - np.asarray(row_mus, dtype=float)[None])
    return np.argmin(gaps, axis=1)


@lru_cache(maxsize=32)
def _peaks(row: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Friction-scale grid, braking slip at the peak and peak friction of a tire row there."""
    from frabs.vehicle.tire import Tire

    tire = Tire()
    tire.coefficients = np.frombuffer(row, dtype=np.float64).copy()
    grid = np.round(np.arange(0.05, 1.2001, 0.025), 6)
    curves = [tire.braking_characteristics(float(m)) for m in grid]
    return (
        grid,
        np.array([c["slip_peak"] for c in curves]),
        np.array([c["mu_peak"] for c in curves]),
    )


def slip_peak_of(plant) -> Callable[[np.ndarray], np.ndarray]:
    """The braking slip at the peak of ``plant``'s front tire [-] as a function of the road's
    friction scale (with the plant's road model; at the tire's nominal load)."""
    grid, slips, _ = _peaks(plant.tire_array()[0].tobytes())
    return lambda mu: np.interp(mu, grid, slips)


def mu_peak_of(plant) -> Callable[[np.ndarray], np.ndarray]:
    """The peak friction of ``plant``'s front tire [-] as a function of the friction scale."""
    grid, _, peaks = _peaks(plant.tire_array()[0].tobytes())
    return lambda mu: np.interp(mu, grid, peaks)


def _column(tel, name: str) -> np.ndarray:
    """A column of a log (a frame or a mapping of arrays) as an array."""
    return np.asarray(tel[name])


def _class(names: Sequence[str], index: float) -> str | None:
    return names[int(index)] if index >= 0 else None


def braking_starts(
    tel,
    events: Sequence,
    row_names: Sequence[str],
    row_mus: Sequence[float],
    scenario,
    slip_peak: Callable[[np.ndarray], np.ndarray],
) -> list[dict]:
    """Per braking event of a run, what it started with (the module notes).

    Parameters
    ----------
    tel
        The run's log (columns ``time``, ``abs_beta``, ``mu``, ``x``, ``vx``,
        ``ABS_FRONT_ON_OFF``, ``ABS_REAR_ON_OFF``, ``slip_fl`` ... ``slip_rr``): its
        telemetry frame, or a mapping of its columns to arrays
        (:attr:`frabs.sim.simulator.SimResult.columns`).
    events
        Its braking events.
    row_names, row_mus
        The ABS table's classes in row order (``abs_beta`` indexes them) and their frictions.
    scenario
        The run's scenario (the friction under each wheel along the road).
    slip_peak
        Braking slip at the tire's peak as a function of the friction scale
        (:func:`slip_peak_of`).
    """
    time = _column(tel, "time")
    beta = _column(tel, "abs_beta")
    right_all = nearest_rows(_column(tel, "mu"), row_mus)
    engaged_all = (_column(tel, "ABS_FRONT_ON_OFF") > 0) | (_column(tel, "ABS_REAR_ON_OFF") > 0)
    out = []
    for number, event in enumerate(events, start=1):
        end = event.start_s + event.duration_s + 1e-9
        inside = np.flatnonzero((time >= event.start_s - 1e-9) & (time <= end))
        if inside.size == 0:
            continue
        t0 = time[inside[0]]  # the braking's first log sample: the onset, at the log's rate
        rows = beta[inside]
        right = right_all[inside]
        hit = rows == right
        engaged = np.flatnonzero(engaged_all[inside])
        moved = np.flatnonzero(np.diff(rows) != 0) + 1
        entry = {
            "event": number,
            "start_s": event.start_s,
            "onset": _class(row_names, rows[0]),
            "right": _class(row_names, right[0]),
            "engaged_s": float(time[inside[engaged[0]]] - t0) if engaged.size else None,
            "at_engagement": _class(row_names, rows[engaged[0]]) if engaged.size else None,
            "latency_s": float(time[inside[np.argmax(hit)]] - t0) if hit.any() else None,
            "right_share": float(hit.mean()),
            "changes": [
                [float(time[inside[k]] - t0), _class(row_names, rows[k])]
                for k in moved[:MAX_CHANGES]
            ],
            "lock": bool(event.wheel_lock),
            "lock_s": None,
            "lock_wheel": None,
            "left_stable_s": None,
            "at_departure": None,
        }
        if event.wheel_lock:
            entry.update(_departure(tel, inside, t0, beta, row_names, scenario, slip_peak))
        out.append(entry)
    return out


def _departure(tel, inside, t0, beta, row_names, scenario, slip_peak) -> dict:
    """The first lock of a braking and the row in force when that wheel left stable slip."""
    time = _column(tel, "time")
    fast = _column(tel, "vx")[inside] > LOCK_SPEED
    slips = np.stack([-_column(tel, f"slip_{w}")[inside] for w in WHEELS])
    locked = (slips > LOCKED_SLIP) & fast[None]
    if not locked.any():
        return {}
    first = locked.argmax(axis=1)
    first = np.where(locked.any(axis=1), first, np.iinfo(np.int64).max)
    wheel = int(np.argmin(first))
    at = int(first[wheel])
    x = _column(tel, "x")[inside[: at + 1]]
    side = scenario.friction_left if wheel % 2 == 0 else scenario.friction_right
    mu = np.interp(x, scenario.friction_x, side)
    stable = np.flatnonzero(slips[wheel, : at + 1] <= slip_peak(mu))
    left = int(stable[-1]) + 1 if stable.size else 0
    left = min(left, at)
    return {
        "lock_s": float(time[inside[at]] - t0),
        "lock_wheel": WHEELS[wheel],
        "left_stable_s": float(time[inside[left]] - t0),
        "at_departure": _class(row_names, beta[inside[left]]),
    }


def first_braking_columns(starts: list[dict]) -> dict:
    """A campaign row's columns of its first braking (:data:`COLUMNS`)."""
    if not starts:
        return {
            "onset_class": "",
            "right_class": "",
            "latency_s": math.nan,
            "right_share": math.nan,
            "departure_class": "",
        }
    first = starts[0]
    latency = first["latency_s"]
    return {
        "onset_class": first["onset"] or "",
        "right_class": first["right"] or "",
        "latency_s": math.nan if latency is None else float(latency),
        "right_share": float(first["right_share"]),
        "departure_class": first["at_departure"] or "",
    }


#: The columns :func:`first_braking_columns` adds to a campaign row, with their Arrow types.
COLUMNS: dict[str, str] = {
    "onset_class": "string",  # class whose beta is in force at the brake onset
    "right_class": "string",  # class nearest the true friction there
    "latency_s": "float64",  # [s] onset to the first sample braked with the right row (NaN: never)
    "right_share": "float64",  # [-] share of the braking braked with the right row
    "departure_class": "string",  # row in force when the first locking wheel left stable slip
}
