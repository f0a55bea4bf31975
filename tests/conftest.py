"""Shared helpers for the tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from frabs import scenarios

AUTHORS = Path(__file__).resolve().parents[2] / "shared" / "data" / "authors"


def make_scenario(
    program,
    *,
    v0,
    duration=30.0,
    friction="dry",
    slope=0.0,
    steer=None,
    stop=False,
    hold=1.0,
    sensors=False,
    log_rate=20.0,
    event_pedal=0.5,
):
    """A scenario built in memory (same validation as a file)."""
    raw = {
        "name": "test-scenario",
        "duration_s": duration,
        "log_rate_hz": log_rate,
        "initial_speed": v0,
        "sensors": sensors,
        "road": {"friction": friction, "slope": slope},
        "driver": {"program": program},
        "stop": {"on_standstill": stop, "hold_s": hold},
        "events": {"brake_pedal": event_pedal},
    }
    if steer is not None:
        raw["driver"]["steer"] = steer
    return scenarios.resolve(raw)


@pytest.fixture
def authors_dir() -> Path:
    if not AUTHORS.exists():
        pytest.skip("the authors' telemetry is not present")
    return AUTHORS
