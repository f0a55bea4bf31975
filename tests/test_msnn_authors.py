"""The networks on the paper authors' published telemetry (shared/data/authors)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from frabs.msnn import train
from frabs.telemetry import read_telemetry

AUTHORS = Path(__file__).resolve().parents[2] / "shared" / "data" / "authors"

#: RMSE [m/s^2] of the authors' own setup on the held-out pedal logs (issue 4).
AUTHORS_RMSE = {"dry": 0.48, "wet": 0.60, "snow": 0.46, "ice": 0.45}


@pytest.fixture(scope="module")
def authors() -> Path:
    if not (AUTHORS / "dry_noise.csv").exists():
        pytest.skip("the authors' telemetry is not present")
    return AUTHORS


def test_authors_logs_train_and_score(authors):
    train_log = read_telemetry(authors / "ice_noise.csv", expected_rate_hz=20.0)
    held_out = read_telemetry(authors / "ice_pedal_noise.csv", expected_rate_hz=20.0)
    result = train([train_log], "msnn-fl", epochs=2, road="ice")
    assert result.report["samples"] == 6000 - 9
    scores = result.model.evaluate(held_out)
    assert scores["samples"] == 1000 - 9 and np.isfinite(scores["rmse"])
    assert result.model.config.road_mu == 0.25
    assert result.model.config.torque_scale == pytest.approx(train_log.column("motor_torque").max())


@pytest.mark.slow
def test_must_show_1_msnn_fl_beats_the_authors_and_the_benchmarks(authors):
    rmse = {}
    for road in AUTHORS_RMSE:
        train_log = read_telemetry(authors / f"{road}_noise.csv")
        held_out = read_telemetry(authors / f"{road}_pedal_noise.csv")
        for arch in ("msnn-fl", "msnn18", "gpnn"):
            model = train([train_log], arch, road=road, seed=0).model
            rmse[arch, road] = model.evaluate(held_out)["rmse"]
    for road, reference in AUTHORS_RMSE.items():
        assert rmse["msnn-fl", road] <= 0.9 * reference, (road, rmse["msnn-fl", road])
    wins = sum(rmse["msnn-fl", r] < min(rmse["msnn18", r], rmse["gpnn", r]) for r in AUTHORS_RMSE)
    assert wins >= 3, rmse
