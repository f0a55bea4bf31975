"""The generated C of the whole online stack: self-contained C99, parity with the Python
(numba) stack over recorded telemetry, every architecture and rule preset, bad inputs,
sanitizers."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from deploy_fixtures import recorded_drive, require_gcc, road_model_dirs, session_root
from estimation_fixtures import ROADS, base_model, relabel
from frabs.deploy.c_codegen import c_double, c_string, generate_c
from frabs.deploy.c_runtime import REPLAY_COLUMNS, SANITIZE_FLAGS, STRICT_FLAGS, CStack, compile_c
from frabs.deploy.replay import COLUMNS, replay
from frabs.sim.controllers import make_controller
from frabs.vehicle.measurements import Meas
from numba2c import INCLUDES


def adaptive_controller(models, **options):
    return make_controller("adaptive", models=models, **options)


TORQUES = slice(0, 4)
SELECTED = COLUMNS.index("selected")
BETA = COLUMNS.index("beta")
STATUS = COLUMNS.index("status")
REJECTED = REPLAY_COLUMNS.index("rejected")
#: libm functions the generated code may call (gcc merges sin and cos into sincos).
LIBM = {"exp", "log", "tanh", "cos", "sin", "sincos", "pow"}


@pytest.fixture(scope="module")
def gcc():
    return require_gcc()


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    return road_model_dirs(session_root(tmp_path_factory))


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    return recorded_drive(session_root(tmp_path_factory))


@pytest.fixture(scope="module")
def stack(gcc, models):
    return CStack.build(models)


def compile_object(gcc, directory, name: str) -> tuple[set[str], set[str]]:
    """Compile ``name`` strictly (and pedantic) to an object: its undefined and exported
    symbols."""
    obj = directory / (name.removesuffix(".c") + ".o")
    flags = [*STRICT_FLAGS, "-pedantic-errors", "-c", name, "-o", str(obj)]
    subprocess.run([gcc, *flags], cwd=directory, check=True, capture_output=True)
    nm = ["nm", "-u", str(obj)]
    undefined = set(subprocess.run(nm, capture_output=True, text=True, check=True).stdout.split())
    nm = ["nm", "-g", "--defined-only", str(obj)]
    defined = subprocess.run(nm, capture_output=True, text=True, check=True).stdout
    return undefined - {"U"}, {line.split()[-1] for line in defined.splitlines()}


def assert_parity(python: np.ndarray, c: np.ndarray) -> None:
    """Parity: identical selection and beta, torques within 1e-4 relative."""
    assert np.array_equal(c[:, SELECTED], python[:, SELECTED])
    assert np.array_equal(c[:, BETA], python[:, BETA])
    np.testing.assert_allclose(c[:, TORQUES], python[:, TORQUES], rtol=1e-4, atol=1e-9)
    np.testing.assert_allclose(c[:, 4:STATUS], python[:, 4:STATUS], rtol=1e-9, atol=1e-12)


def test_generated_files_are_self_contained_c99(gcc, models, tmp_path):
    source = generate_c(models)
    paths = source.write(tmp_path)
    assert sorted(p.name for p in paths) == ["frabs_abs.c", "frabs_abs.h"]
    code = source.source
    includes = [line for line in code.splitlines() if line.startswith("#include")]
    assert includes == ['#include "frabs_abs.h"', *INCLUDES.splitlines()]
    assert "#include" not in source.header
    for word in ("malloc", "calloc", "realloc", "free(", "static double s_", "printf"):
        assert word not in code
    undefined, exported = compile_object(gcc, tmp_path, "frabs_abs.c")
    assert undefined <= LIBM
    assert exported == {"frabs_init", "frabs_step", "frabs_step_meas", "frabs_road"}
    # the weights are constants of the file, the state a caller-owned struct
    assert "static const frabs_real P[" in code and "static const frabs_real S0[" in code
    assert "typedef double frabs_real;" in source.header
    assert f"#define FRABS_Q {len(models)}" in source.header


def test_c_matches_the_python_stack_over_recorded_telemetry(stack, models, drive):
    meas, requested = drive.meas, drive.requested
    python = replay(adaptive_controller(models), meas, requested)
    # the drive exercises the estimator and the ABS: several roads, both axles cycling
    assert len(np.unique(python[:, SELECTED])) >= 2
    assert (
        python[:, COLUMNS.index("abs_front")].any() and python[:, COLUMNS.index("abs_rear")].any()
    )
    api = stack.replay(meas, requested)  # frabs_step, the struct API (driver.c)
    assert not api[:, STATUS].any()
    assert_parity(python, api[:, : len(COLUMNS)])
    hook = replay(stack.controller(), meas, requested)  # frabs_step_meas via the loop's hook
    assert_parity(python, hook)
    assert stack.roads == ["dry", "wet", "snow", "ice"]


def _mixed_models():
    """Every architecture, different windows: dry msnn-fl (n 8), wet gpnn (n 10), snow msnn18
    (n 6), ice msnn (n 10)."""
    spec = (("dry", "msnn-fl", 8), ("wet", "gpnn", 10), ("snow", "msnn18", 6), ("ice", "msnn", 10))
    return [relabel(base_model(arch, n), road) for road, arch, n in spec]


@pytest.mark.parametrize(
    "kind, method",
    [("msnn-fl", "msprt"), ("msnn18", "msprt"), ("gpnn", "wta"), ("mixed", "msprt")],
)
def test_c_matches_python_for_every_architecture(gcc, drive, kind, method):
    if kind == "mixed":
        nets = _mixed_models()
    else:
        scales = (1.0, 0.8, 0.6, 0.4)
        roads = ("dry", "wet", "snow", "ice")
        nets = [relabel(base_model(kind), r, scale=s) for r, s in zip(roads, scales, strict=True)]
    rows = slice(30000, 50000)  # the first hard braking and what leads to it
    meas, requested = drive.meas[rows], drive.requested[rows]
    python = replay(adaptive_controller(nets, method=method), meas, requested)
    c = CStack.build(nets, method=method).replay(meas, requested)
    assert_parity(python, c[:, : len(COLUMNS)])


def _with_bad_rows(meas, requested):
    """Rows with bad inputs inserted after row ``at`` of each case; the expected status."""
    cases = [  # the rejected ones (a faulty speed or wheel speed has a substitute)
        (Meas.ACC, math.nan, None, 1),
        (Meas.ACC, math.inf, None, 1),
        (Meas.MOTOR_TORQUE, -math.inf, None, 1),
        (Meas.BRAKE_PEDAL, 1.5, None, 2),
        (Meas.BRAKE_PEDAL, -0.1, None, 2),
        (Meas.BRAKE_PEDAL, math.nan, None, 1),
        (Meas.MOTOR_TORQUE, math.nan, None, 1),
        (Meas.SLOPE, math.inf, None, 1),
        (None, None, (0, -5.0), 4),
        (None, None, (3, math.nan), 1),
        (Meas.BRAKE_PEDAL, 2.0, (1, -1.0), 2 | 4),
    ]
    out_meas, out_req, bad, status = [], [], [], []
    gap = len(meas) // (len(cases) + 1)
    for k in range(len(meas)):
        out_meas.append(meas[k])
        out_req.append(requested[k])
        bad.append(False)
        status.append(0)
        case = k // gap - 1
        if k % gap == 0 and 0 <= case < len(cases):
            index, value, req, code = cases[case]
            for _ in range(1 + case % 3):  # one to three bad rows in a row
                m, r = meas[k].copy(), requested[k].copy()
                if index is not None:
                    m[index] = value
                if req is not None:
                    r[req[0]] = req[1]
                out_meas.append(m)
                out_req.append(r)
                bad.append(True)
                status.append(code)
    return np.array(out_meas), np.array(out_req), np.array(bad), np.array(status)


@pytest.fixture(scope="module")
def bad_drive(drive):
    rows = slice(38000, 44000)  # around the first hard braking: the ABS is cycling
    return _with_bad_rows(drive.meas[rows], drive.requested[rows])


def test_bad_inputs_are_rejected_the_state_held_and_flagged(stack, drive, bad_drive):
    meas, requested, bad, status = bad_drive
    out = stack.replay(meas, requested)
    assert np.array_equal(out[:, STATUS].astype(int), status)
    good = out[~bad]
    clean = stack.replay(meas[~bad], requested[~bad])
    assert np.array_equal(good, clean)  # a rejected step changes nothing: as if never sent
    for k in np.nonzero(bad)[0]:
        j = k - 1
        while bad[j]:
            j -= 1
        # the outputs of the last accepted step are held, the rejections counted
        np.testing.assert_array_equal(out[k, :STATUS], out[j, :STATUS])
        assert out[k, REJECTED] == k - j
    assert bad.sum() > 10 and out[~bad, REJECTED].max() == 0
    # the array API reports the same status for a single bad step
    state = stack.new_state()
    row = meas[0].copy()
    row[Meas.BRAKE_PEDAL] = math.nan
    command, flags, code = stack.step_meas(state, row, requested[0])
    assert code == 1 and np.all(np.isfinite(command)) and np.all(command == 0.0)


def test_python_guards_bad_inputs_exactly_as_the_c(stack, models, bad_drive):
    """The guard is one kernel (frabs.abs.guard) for both runtimes: the same rejections,
    the same held outputs, the same modulation after the fault."""
    meas, requested, bad, status = bad_drive
    python = replay(adaptive_controller(models), meas, requested)
    c = stack.replay(meas, requested)
    assert np.array_equal(python[:, STATUS].astype(int), status)
    assert_parity(python, c[:, : len(COLUMNS)])


def test_sanitized_build_replays_bad_inputs_without_undefined_behaviour(
    gcc, stack, bad_drive, tmp_path
):
    meas, requested, _, _ = bad_drive
    program = compile_c(stack.source, tmp_path / "driver", flags=SANITIZE_FLAGS, shared=False)
    rows = np.hstack([meas, requested])
    assert rows.shape[1] == Meas.N + 4
    rows.astype(np.float64).tofile(tmp_path / "in.bin")
    run = subprocess.run(
        [str(program), str(tmp_path / "in.bin"), str(tmp_path / "out.bin")],
        capture_output=True,
        text=True,
        timeout=120,
        env={"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=1", "UBSAN_OPTIONS": "halt_on_error=1"},
    )
    assert run.returncode == 0, run.stderr
    assert run.stderr == "" and run.stdout.strip() == str(len(meas))
    out = np.fromfile(tmp_path / "out.bin").reshape(len(meas), len(REPLAY_COLUMNS))
    assert np.array_equal(out, stack.replay(meas, requested))


def test_init_resets_and_states_are_independent(stack, drive):
    rows = slice(39000, 41000)
    meas, requested = drive.meas[rows], drive.requested[rows]
    a, b = stack.new_state(), stack.new_state()
    for k in range(0, 500):
        stack.step_meas(a, meas[k], requested[k])
    fresh = stack.new_state()
    assert not np.array_equal(a, fresh, equal_nan=True) and np.array_equal(b, fresh, equal_nan=True)
    first = [stack.step_meas(b, meas[k], requested[k])[0] for k in range(50)]
    again = stack.new_state()
    second = [stack.step_meas(again, meas[k], requested[k])[0] for k in range(50)]
    np.testing.assert_array_equal(first, second)


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_c_literals_parse_to_the_same_double(x):
    text = c_double(x)
    if math.isnan(x):
        assert text == "NAN"
    elif math.isinf(x):
        assert text in ("INFINITY", "-INFINITY")
    else:
        assert float(text) == x and math.copysign(1.0, float(text)) == math.copysign(1.0, x)
        assert any(c in text for c in ".en")  # a double literal, never an int


def test_c_strings_and_comments_are_escaped(gcc, tmp_path):
    from frabs.msnn import TrainedModel

    assert c_string('a"b\\c\n?\u00e9') == '"a\\"b\\\\c\\012\\077\\303\\251"'
    nets = [relabel(base_model("msnn18"), road) for road in ("dry", "wet")]
    evil = TrainedModel(nets[1].config, dict(nets[1].weights), source="x */ int y; /* \u00e9")
    source = generate_c([nets[0], evil])
    assert source.source.count("/*") == source.source.count("*/")
    assert source.header.count("/*") == source.header.count("*/")
    source.write(tmp_path)
    subprocess.run(
        [gcc, *STRICT_FLAGS, "-c", "frabs_abs.c"], cwd=tmp_path, check=True, capture_output=True
    )


@pytest.mark.parametrize("arch", ["msnn", "msnn-fl", "msnn18", "gpnn"])
def test_one_net_c_matches_the_model_and_is_self_contained(gcc, arch, tmp_path):
    from frabs.deploy.c_codegen import generate_net_c
    from frabs.deploy.c_runtime import CNet
    from frabs.deploy.onnx_export import random_windows

    model = relabel(base_model(arch), "snow")
    source = generate_net_c(model)
    assert sorted(source.files) == ["frabs_net.c", "frabs_net.h"]
    source.write(tmp_path)
    undefined, exported = compile_object(gcc, tmp_path, "frabs_net.c")
    assert undefined <= LIBM
    assert exported == {"frabs_net_predict", "frabs_net_road"}
    net = CNet(source)
    assert net.road == "snow" and net.n == model.config.n
    win = random_windows(model.config, 300, seed=2)
    expected = model.predict_windows(win.pb, win.te, win.v, win.theta)
    np.testing.assert_allclose(
        net.predict_windows(win.pb, win.te, win.v, win.theta), expected, rtol=1e-12, atol=1e-12
    )
    # a non-finite input anywhere gives NAN, never a partial sum
    pb, te = win.pb[0].copy(), win.te[0].copy()
    assert math.isfinite(net.predict(pb, te, 10.0, 0.0))
    pb[3] = math.nan
    assert math.isnan(net.predict(pb, te, 10.0, 0.0))
    assert math.isnan(net.predict(win.pb[0], te * math.inf, 10.0, 0.0))
    assert math.isnan(net.predict(win.pb[0], win.te[0], math.nan, 0.0))
    assert math.isnan(net.predict(win.pb[0], win.te[0], 10.0, -math.inf))


def test_export_one_net_as_c_cli(gcc, tmp_path, capsys):
    from cli_helpers import one_json, run_cli

    model_dir = relabel(base_model("msnn"), "ice").save(tmp_path / "ice")
    out = tmp_path / "net"
    code, stdout, _ = run_cli(
        capsys, "export", "--model", model_dir, "--format", "c", "--out", out, "--json"
    )
    assert code == 0
    data = one_json(stdout)
    assert data["path"] == str(out) and data["road"] == "ice" and data["arch"] == "msnn"
    assert sorted(p.name for p in out.iterdir()) == ["frabs_net.c", "frabs_net.h"]


def test_the_stack_export_is_calibrated_for_the_car_it_names(tmp_path, capsys):
    from importlib import resources

    from cli_helpers import run_cli

    models = [relabel(base_model("msnn"), r).save(tmp_path / r) for r in ROADS]
    out = tmp_path / "suv_c"
    # another car needs a beta table of its own: refused before anything is written
    code, _, err = run_cli(
        capsys, "export", "--models", *models, "--format", "c", "--vehicle", "suv", "--out", out
    )
    assert code == 2 and "--abs-params" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    table = tmp_path / "abs.json"
    table.write_text((resources.files("frabs") / "data" / "abs_params.json").read_text())
    args = ["export", "--models", *models, "--format", "c", "--vehicle", "suv"]
    code, _, _ = run_cli(capsys, *args, "--abs-params", table, "--out", out)
    assert code == 0
    header = (out / "frabs_abs.h").read_text()
    assert "wheel radius 0.355 m" in header  # the SUV's rolling radius, not today's 0.305 m


def test_the_numba_timing_steps_the_loops_kernel_on_the_controllers_state(models, drive):
    from frabs.abs.adaptive_layout import AdaptiveState
    from frabs.abs.guard import Held
    from frabs.deploy.bench import time_python
    from frabs.estimation.layout import ES

    controller = adaptive_controller(models)
    rows = 1001
    state = controller.state.copy()
    ns = time_python(controller, drive.meas[:rows], drive.requested[:rows], state)
    assert ns.shape == (rows,) and (ns > 0).all()
    # the estimator ran every Ts (50 steps) in the adaptive block behind the guard's
    assert state[Held.N + AdaptiveState.EST + ES.STEPS] == (rows - 1) // 50
    assert state[Held.REJECTED] == 0.0
