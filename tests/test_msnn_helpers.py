"""Synthetic drive logs for the MS-NN tests (and a check that they are valid telemetry)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from frabs.telemetry import Telemetry, read_telemetry, validate_frame, write_telemetry

#: A simple car for the synthetic logs: mass [kg], drag [kg/m], rolling [-], radius [m],
#: drive gain [-], brake torque at full pedal over all wheels [N m].
CAR = {"m": 1500.0, "k_d": 0.35, "c_r": 0.012, "r": 0.32, "drive": 8.0, "brake": 6000.0}


def synthetic_frame(
    samples: int = 1200, rate: float = 20.0, seed: int = 0, slope: bool = False
) -> pd.DataFrame:
    """A driver chasing random target speeds with pedal steps; first-order actuator lag."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate
    hold = max(1, int(round(1.5 * rate)))
    alpha = dt / (dt + 0.1)
    theta = (
        np.repeat(rng.uniform(-0.04, 0.04, samples // hold + 1), hold)[:samples]
        if slope
        else np.zeros(samples)
    )
    brake = np.zeros(samples)
    torque = np.zeros(samples)
    speed = np.zeros(samples)
    acc = np.zeros(samples)
    b = q = 0.0
    v = 15.0
    brake_cmd = torque_cmd = 0.0
    for k in range(samples):
        if k % hold == 0:  # new random target speed and pedal effort
            target = rng.uniform(6.0, 30.0)
            effort = rng.uniform(0.2, 1.0)
            brake_cmd = 0.6 * effort if v > target else 0.0
            torque_cmd = 0.0 if v > target else 250.0 * effort
        b += alpha * (brake_cmd - b)
        q += alpha * (torque_cmd - q)
        force = (CAR["drive"] * q - CAR["brake"] * b) / CAR["r"] - CAR["k_d"] * v * v
        a = force / CAR["m"] - 9.81 * CAR["c_r"] * np.cos(theta[k]) - 9.81 * np.sin(theta[k])
        brake[k], torque[k], speed[k], acc[k] = b, q, v, a
        v = max(v + a * dt, 1.0)
    data = {
        "time": dt * np.arange(1, samples + 1),
        "brake_pedal": brake,
        "gas_pedal": torque / 300.0,
        "speed": speed + rng.normal(0.0, 0.05, samples),
        "acc": acc + rng.normal(0.0, 0.05, samples),
        "motor_torque": torque,
    }
    if slope:
        data["slope"] = theta
    return pd.DataFrame(data)


def synthetic_log(
    samples: int = 1200,
    rate: float = 20.0,
    seed: int = 0,
    slope: bool = False,
    source: str = "synthetic",
) -> Telemetry:
    """A validated in-memory log."""
    frame = synthetic_frame(samples, rate, seed, slope)
    return Telemetry(validate_frame(frame, source), source)


def write_log(path: Path, **kwargs) -> Path:
    """A synthetic log written to ``path`` (.csv or .parquet)."""
    return write_telemetry(synthetic_frame(**kwargs), path)


def test_synthetic_log_is_valid_telemetry(tmp_path):
    path = write_log(tmp_path / "log.csv", samples=300, seed=3, slope=True)
    tel = read_telemetry(path, expected_rate_hz=20.0)
    assert tel.samples == 300
    assert tel.has("slope")
    assert tel.column("brake_pedal").max() <= 1.0
    assert tel.column("acc").min() < -0.5 < 0.5 < tel.column("acc").max()
