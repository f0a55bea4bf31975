"""The generated C in the simulator's closed loop, and the export/bench commands."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from cli_helpers import one_json, run_cli
from deploy_fixtures import require_gcc, road_model_dirs, session_root
from frabs import scenarios
from frabs.abs.knowledge import ControllerKnowledge
from frabs.deploy.c_runtime import STRICT_FLAGS, c_controller
from frabs.sim.controllers import make_controller, rules_of
from frabs.sim.simulator import simulate

KNOWN = ControllerKnowledge()


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    require_gcc()
    return road_model_dirs(session_root(tmp_path_factory))


@pytest.mark.parametrize(
    "name, overrides",
    [
        ("test", {}),
        ("straight-brake", {"road": "snow", "v0": 30.0}),
        # split friction: a beta per side and select-low at the rear (rule 9)
        ("straight-brake", {"road": [[0.0, 0.3, 0.9], [1000.0, 0.3, 0.9]], "v0": 25.0}),
    ],
)
@pytest.mark.parametrize("mode", ["adaptive", "paper"])
def test_c_controller_brakes_like_the_python_controller(models, name, overrides, mode):
    scenario = scenarios.load(name, **overrides)
    python = make_controller(mode, KNOWN, models=models)
    c = c_controller(KNOWN, models, rules=rules_of(mode), label=mode)
    python, c = (simulate(scenario, controller=ctrl, seed=4) for ctrl in (python, c))
    assert len(python.events) == len(c.events) >= 1
    for a, b in zip(python.events, c.events, strict=True):
        assert b.distance_m == pytest.approx(a.distance_m, rel=1e-3)  # within 0.1 %
        assert b.max_slip == pytest.approx(a.max_slip, rel=1e-3)
        assert b.wheel_lock == a.wheel_lock
    assert c.braking_distance_m == pytest.approx(python.braking_distance_m, rel=1e-3)
    # the C drove the whole run: the brake torques it commanded are in the telemetry
    torque = [f"final_brake_tw_{w}" for w in ("fl", "fr", "rl", "rr")]
    np.testing.assert_allclose(
        c.telemetry[torque].to_numpy(), python.telemetry[torque].to_numpy(), rtol=1e-4, atol=1e-6
    )


def test_simulate_controller_c_cli(models, capsys):
    args = ["simulate", "--scenario", "straight-brake", "--road", "wet", "--abs", "adaptive"]
    args += ["--models", *models, "--json"]
    code, out, _ = run_cli(capsys, *args)
    assert code == 0
    python = one_json(out)
    code, out, _ = run_cli(capsys, *args, "--controller", "c")
    assert code == 0
    c = one_json(out)
    assert python["controller"] == "python" and c["controller"] == "c"
    assert c["braking_distance_m"] == pytest.approx(python["braking_distance_m"], rel=1e-3)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--abs", "wet", "--controller", "c"], "use --abs adaptive"),
        (["--abs", "adaptive", "--controller", "fpga"], "unknown --controller 'fpga'"),
    ],
)
def test_simulate_controller_errors(models, capsys, extra, message):
    args = ["simulate", "--scenario", "straight-brake", *extra, "--json"]
    if "adaptive" in extra:
        args += ["--models", *models]
    code, out, err = run_cli(capsys, *args)
    assert code != 0 and out == "" and len(err.strip().splitlines()) == 1 and message in err


def test_export_c_writes_both_files_that_compile(models, tmp_path, capsys):
    out = tmp_path / "stack"
    code, stdout, _ = run_cli(
        capsys, "export", "--models", *models, "--format", "c", "--out", out, "--json"
    )
    assert code == 0
    data = one_json(stdout)
    assert sorted(p.name for p in out.iterdir()) == ["frabs_abs.c", "frabs_abs.h"]
    assert data["roads"] == ["dry", "wet", "snow", "ice"] and data["q"] == 4
    assert data["bytes"]["frabs_abs.c"] == (out / "frabs_abs.c").stat().st_size
    gcc = require_gcc()
    subprocess.run(
        [gcc, *STRICT_FLAGS, "-c", "frabs_abs.c"], cwd=out, check=True, capture_output=True
    )
    # the same models and options give the same files
    code, stdout, _ = run_cli(
        capsys, "export", "--models", *models, "--format", "c", "--out", tmp_path / "b", "--json"
    )
    assert one_json(stdout)["sha256"] == data["sha256"]


def test_export_c_bad_input(models, tmp_path, capsys):
    afile = tmp_path / "file"
    afile.write_text("x")
    cases = [
        (["--models", *models, "--format", "c", "--out", afile], "not a directory"),
        (
            ["--models", tmp_path / "no", models[0], "--format", "c", "--out", tmp_path / "o"],
            "no such",
        ),
        (["--format", "c", "--out", tmp_path / "o"], "missing option --models"),
        (["--models", models[0], "--format", "c", "--out", tmp_path / "o"], "at least 2"),
        (["--models", *models, "--format", "onnx", "--out", tmp_path / "o.onnx"], "--model DIR"),
    ]
    for args, message in cases:
        code, out, err = run_cli(capsys, "export", *args, "--json")
        assert code != 0 and out == "", args
        assert len(err.strip().splitlines()) == 1 and message in err, (args, err)
    assert not (tmp_path / "o").exists() and afile.read_text() == "x"


def test_bench_json_reports_the_four_runtimes(models, capsys):
    code, out, _ = run_cli(
        capsys, "bench", "--models", *models, "--steps", "30", "--passes", "1", "--json"
    )
    assert code == 0
    data = one_json(out)
    for key in ("step_us_torch", "step_us_onnx", "step_us_python", "step_us_numba", "step_us_c"):
        assert math.isfinite(data[key]) and data[key] > 0, key
    assert data["q"] == 4 and data["steps_torch_onnx"] == 30
    assert data["full_steps"] == data["rows"] // 50 - 1  # the estimator's steps of the drive
    assert data["paper_us_one_net"] == 20.0
    code, out, err = run_cli(capsys, "bench", "--models", *models, "--steps", "0", "--json")
    assert code != 0 and out == "" and "--steps" in err
