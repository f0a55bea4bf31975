"""``frabs estimate``: JSON contract, the output log, one-line errors and nothing written."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from cli_helpers import one_json
from cli_helpers import run_cli as run
from estimation_fixtures import drive_frame, relabel, road_models, unlabelled, with_ts
from frabs.estimation import estimate_log
from frabs.telemetry import read_telemetry, write_telemetry


@pytest.fixture(scope="module")
def model_dirs(tmp_path_factory):
    root = tmp_path_factory.mktemp("models")
    paths = []
    for model in road_models("msnn-fl"):
        paths.append(model.save(root / model.config.road_name))
    return paths


@pytest.fixture
def drive(tmp_path):
    return write_telemetry(drive_frame(600), tmp_path / "drive.csv")


def test_estimate_json_and_output_log(capsys, tmp_path, model_dirs, drive):
    out = tmp_path / "est.parquet"
    code, stdout, _ = run(
        capsys, "estimate", "--models", *model_dirs, "--data", drive, "--method", "msprt",
        "--out", out, "--sigma", "0.7", "--window", "3", "--threshold", "0.4", "--json",
    )  # fmt: skip
    assert code == 0
    doc = one_json(stdout)
    for key in ("switches", "samples", "wall_s", "accuracy", "accuracy_braking", "changes"):
        assert key in doc
    assert doc["samples"] == 600 and doc["method"] == "msprt"
    assert (doc["sigma"], doc["window"], doc["threshold"]) == (0.7, 3, 0.4)
    assert [m["label"] for m in doc["models"]] == ["dry", "wet", "snow", "ice"]
    assert doc["changes"][0]["to_mu"] == 0.5 and doc["changes"][0]["time"] == pytest.approx(15.05)
    tel = read_telemetry(out, required=("time",))
    for col in ("time", "selected", "selected_road", "mu_hat", *doc["likelihood_columns"]):
        assert tel.has(col)
    lik = tel.frame[doc["likelihood_columns"]].to_numpy()
    np.testing.assert_allclose(lik.sum(axis=1), 1.0, rtol=1e-12)
    assert int(np.count_nonzero(np.diff(tel.column("selected")))) == doc["switches"]
    names = np.array(["dry", "wet", "snow", "ice"])
    assert list(tel.frame["selected_road"]) == list(names[tel.column("selected").astype(int)])
    # the same as the Python batch function
    ref = estimate_log(model_dirs, drive, sigma=0.7, window=3, threshold=0.4)
    assert np.array_equal(ref.selected, tel.column("selected").astype(int))


def test_wta_switches_more_and_plain_summary(capsys, tmp_path, model_dirs, drive):
    code, stdout, _ = run(capsys, "estimate", "--models", *model_dirs, "--data", drive, "--json")
    msprt = one_json(stdout)
    code, stdout, _ = run(
        capsys, "estimate", "--models", *model_dirs, "--data", drive, "--method", "wta", "--json"
    )
    wta = one_json(stdout)
    assert code == 0 and wta["switches"] > msprt["switches"]
    code, stdout, _ = run(capsys, "estimate", "--models", *model_dirs, "--data", drive)
    assert code == 0 and "switches" in stdout and not stdout.lstrip().startswith("{")


def test_duplicate_roads_get_unique_columns(capsys, tmp_path, model_dirs, drive):
    extra = relabel(road_models("msnn-fl")[1], "wet", scale=0.5).save(tmp_path / "wet2")
    out = tmp_path / "est.csv"
    code, stdout, _ = run(
        capsys, "estimate", "--models", model_dirs[0], model_dirs[1], extra, "--data", drive,
        "--out", out, "--json",
    )  # fmt: skip
    assert code == 0
    doc = one_json(stdout)
    assert doc["likelihood_columns"] == ["likelihood_dry", "likelihood_wet", "likelihood_wet_2"]
    assert "note" in doc
    assert set(doc["likelihood_columns"]) <= set(pd.read_csv(out).columns)


def _nan_log(path):
    frame = drive_frame(100)
    for col in ("brake_pedal", "motor_torque", "speed", "acc"):
        frame[col] = np.nan
    frame.to_csv(path, index=False)
    return path


@pytest.mark.parametrize(
    "case",
    ["nan_log", "mismatched_ts", "one_model", "unknown_method", "not_a_model", "unlabelled",
     "bad_out", "two_logs", "rate"],
)  # fmt: skip
def test_bad_input_is_one_line_and_writes_nothing(capsys, tmp_path, model_dirs, drive, case):
    models = list(model_dirs)
    data = [drive]
    extra: list = []
    out = tmp_path / "est.csv"
    if case == "nan_log":
        data = [_nan_log(tmp_path / "nan.csv")]
    elif case == "mismatched_ts":
        models[1] = with_ts(road_models("msnn-fl")[1], 0.1).save(tmp_path / "slow")
    elif case == "one_model":
        models = models[:1]
    elif case == "unknown_method":
        extra = ["--method", "bayes"]
    elif case == "not_a_model":
        (tmp_path / "empty").mkdir()
        models[2] = tmp_path / "empty"
    elif case == "unlabelled":
        models[3] = unlabelled(road_models("msnn-fl")[3]).save(tmp_path / "nolabel")
    elif case == "bad_out":
        out = tmp_path / "est.txt"
    elif case == "two_logs":
        data = [drive, drive]
    elif case == "rate":
        frame = drive_frame(200)
        frame["time"] = frame["time"] / 2  # 40 Hz
        data = [write_telemetry(frame, tmp_path / "fast.csv")]
    code, stdout, stderr = run(
        capsys, "estimate", "--models", *models, "--data", *data, "--out", out, *extra, "--json"
    )
    assert code != 0 and stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr
    assert not out.exists()


def test_resample_option(capsys, tmp_path, model_dirs):
    frame = drive_frame(400)
    frame["time"] = frame["time"] / 2  # 40 Hz
    data = write_telemetry(frame, tmp_path / "fast.csv")
    code, stdout, _ = run(
        capsys, "estimate", "--models", *model_dirs, "--data", data, "--resample", "--json"
    )
    assert code == 0 and one_json(stdout)["samples"] == 200
