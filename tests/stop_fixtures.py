"""A straight full stop as a scenario, for the tests that brake on a given road."""

from __future__ import annotations

from frabs import scenarios


def straight_stop(friction, steer, v0=25.0, sensors=False, name="stop"):
    """Cruise at ``v0`` [m/s] for 0.5 s, then the brake pedal to 0.9 over 0.2 s and held to
    standstill, on ``friction`` (a scenario's road.friction) with ``steer`` (driver.steer)."""
    raw = {
        "name": name,
        "duration_s": 12.0,
        "initial_speed": v0,
        "sensors": sensors,
        "road": {"friction": friction},
        "driver": {
            "program": [
                {"t": 0.0, "speed": v0},
                {"t": 0.5, "speed": v0},
                {"t": 0.5, "brake": 0.0},
                {"t": 0.7, "brake": 0.9},
                {"t": 12.0, "brake": 0.9},
            ],
            "steer": steer,
        },
        "stop": {"on_standstill": True, "hold_s": 0.0},
    }
    return scenarios.resolve(raw, name)
