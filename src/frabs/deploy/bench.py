"""Latency of one full online step in four runtimes: PyTorch eager, onnxruntime, numba, C.

All four are timed on the same recorded inputs: the ``test`` drive run in
closed loop with the adaptive ABS (Python controller), its readings logged
at every 1 ms step (:func:`frabs.deploy.replay.record`). A *full step* is a
step in which the estimator runs: the Q nets on their windows, then (for
numba and C) the MSPRT and the four ABS state machines. Figures are medians
over those steps [µs]:

``step_us_c``
    The generated C (``frabs_step``), timed in C by ``frabs_driver_bench``
    with ``clock_gettime`` around each call (its ~0.06 µs cost included),
    over ``passes`` replays of the whole drive at the 1 kHz cadence (the 49
    ABS-only steps between two estimator steps run too, untimed in the
    median); one ctypes call for the whole timing loop.
``step_us_python``
    frabs' compiled step, numba: the kernel the simulator's loop runs for this
    controller (:func:`frabs.abs.guard.guarded_adaptive_step`, the adaptive step
    behind the input guard, as the C's ``frabs_step``), called from Python once per
    1 ms step on the controller's own state, timed with ``perf_counter_ns``
    around each call (the dispatch from Python included).
``step_us_numba``
    The same numba step timed in compiled code, as the simulator's loop calls it (its
    entry, :mod:`frabs.sim.entries`, by address) and as the C is timed: a compiled loop
    over the rows with ``clock_gettime`` around each call, no Python in between.
``step_us_torch``
    The Q nets in PyTorch eager (``frabs.msnn.torch_models``: the fuzzy
    features in numpy, then the forward pass without autograd), one window
    each, one thread.
``step_us_onnx``
    The Q exported graphs in onnxruntime (CPU, one thread), one window each.

The torch and onnx figures are the nets alone: the MSPRT and the ABS logic,
which they do not contain, cost less than ``step_us_c`` altogether.
"""

from __future__ import annotations

import platform
import time

import numpy as np

#: The paper's figure for one MS-NN in C++ [µs] (Sec. VI).
PAPER_US_ONE_NET = 20.0
#: Our latency budgets [µs per full step]: C for the ECU, Python for the host loop.
TARGET_US_C = 2.0
TARGET_US_PYTHON = 10.0


def _cpu() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:  # pragma: no cover - not Linux
        pass
    return platform.processor() or platform.machine()


def _series(meas: np.ndarray, rows: np.ndarray, n: int) -> list:
    """Batch-one windows of ``n`` samples ending at each of ``rows`` (taps at the estimator's
    steps; the first sample repeated before the start)."""
    from frabs.msnn.windows import Windows
    from frabs.vehicle.measurements import Meas

    pb = meas[rows, Meas.BRAKE_PEDAL]
    te = meas[rows, Meas.MOTOR_TORQUE]
    pad = lambda x: np.concatenate([np.full(n - 1, x[0]), x])  # noqa: E731
    pb, te = pad(pb), pad(te)
    out = []
    one = np.zeros(1)
    for j, row in enumerate(rows):
        out.append(
            Windows(
                pb[None, j : j + n].copy(),
                te[None, j : j + n].copy(),
                meas[row : row + 1, Meas.SPEED].copy(),
                meas[row : row + 1, Meas.SLOPE].copy(),
                one,
                one,
                one.astype(int),
                np.ones(1, bool),
            )
        )
    return out


def _median_us(ns) -> float:
    return float(np.median(ns)) / 1e3


def time_torch(models, windows: list[list]) -> np.ndarray:
    """Nanoseconds per step of the Q nets in PyTorch eager (``windows[q][step]``)."""
    from frabs.errors import require

    torch = require("torch", "the PyTorch benchmark")

    from frabs.msnn.torch_models import make_arch, to_tensors

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        nets = []
        for model in models:
            w = {}
            for name, value in model.weights.items():
                value = np.array(value, dtype=float)
                w[name] = float(value) if value.ndim == 0 else torch.as_tensor(value)
            nets.append((make_arch(model.config), w))
        steps = len(windows[0])
        ns = np.zeros(steps)
        clock = time.perf_counter_ns
        with torch.no_grad():
            for k in range(-min(20, steps), steps):  # 20 warm-up steps
                t0 = clock()
                for (arch, w), series in zip(nets, windows, strict=True):
                    arch.forward(w, to_tensors(arch.features(series[k])))
                if k >= 0:
                    ns[k] = clock() - t0
        return ns
    finally:
        torch.set_num_threads(threads)


def time_onnx(models, windows: list[list]) -> np.ndarray:
    """Nanoseconds per step of the Q exported graphs in onnxruntime."""
    from frabs.deploy.onnx_export import _onnxruntime, build_onnx

    ort = _onnxruntime()
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    sessions = [
        ort.InferenceSession(
            build_onnx(m).SerializeToString(), options, providers=["CPUExecutionProvider"]
        )
        for m in models
    ]
    steps = len(windows[0])
    ns = np.zeros(steps)
    clock = time.perf_counter_ns
    for k in range(-min(20, steps), steps):
        t0 = clock()
        for session, series in zip(sessions, windows, strict=True):
            win = series[k]
            session.run(
                ["acceleration"],
                {"brake_pedal": win.pb, "motor_torque": win.te, "speed": win.v, "slope": win.theta},
            )
        if k >= 0:
            ns[k] = clock() - t0
    return ns


def time_python(
    controller, meas: np.ndarray, requested: np.ndarray, state: np.ndarray | None = None
) -> np.ndarray:
    """Nanoseconds of every call of the numba ``guarded_adaptive_step`` from Python over the
    rows (the controller's state holds the guard's block first, then the adaptive ABS's).

    ``state``: the state stepped, in place (default: a copy of the controller's)."""
    from frabs.abs.guard import guarded_adaptive_step
    from frabs.abs.outputs import Flag

    params = controller.params
    state = controller.state.copy() if state is None else state
    command, flags = np.zeros(4), np.zeros(Flag.N)
    guarded_adaptive_step(params, state.copy(), meas[0], requested[0], command, flags)  # load
    ns = np.zeros(meas.shape[0])
    clock = time.perf_counter_ns
    for k in range(meas.shape[0]):
        m, r = meas[k], requested[k]
        t0 = clock()
        guarded_adaptive_step(params, state, m, r, command, flags)
        ns[k] = clock() - t0
    return ns


def _clock_gettime():
    """libc's ``clock_gettime(clockid, struct timespec *)``, for compiled code."""
    import ctypes
    import ctypes.util

    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    fn = libc.clock_gettime
    fn.argtypes = [ctypes.c_int, ctypes.c_void_p]
    fn.restype = ctypes.c_int
    return fn


_CLOCK_MONOTONIC = 1  # <time.h> on Linux


def time_compiled(controller, meas: np.ndarray, requested: np.ndarray) -> np.ndarray:
    """Nanoseconds of every call of the controller's entry (its numba step, as the loop
    calls it) over the rows, timed in compiled code with ``clock_gettime`` around each call
    (the C figure's clock); on a copy of the controller's state."""
    import numba as nb

    from frabs.abs.outputs import Flag
    from frabs.sim.native import call_entry

    clock = _clock_gettime()

    @nb.njit  # not cached: the clock's address is this process's
    def timed(entry, params, state, meas, requested, command, flags, ts, ns):
        for k in range(meas.shape[0]):
            clock(_CLOCK_MONOTONIC, ts.ctypes.data)
            t0 = ts[0] * 1_000_000_000 + ts[1]
            call_entry(entry, params, state, meas[k], np.nan, requested[k], command, flags)
            clock(_CLOCK_MONOTONIC, ts.ctypes.data)
            ns[k] = ts[0] * 1_000_000_000 + ts[1] - t0

    meas = np.ascontiguousarray(meas, dtype=np.float64)
    requested = np.ascontiguousarray(requested, dtype=np.float64)
    command, flags = np.zeros(4), np.zeros(Flag.N)
    ts, ns = np.zeros(2, np.int64), np.zeros(meas.shape[0], np.int64)

    def replay(rows: int) -> None:  # from the controller's initial state
        hook = controller.hook()
        step = (hook.entry, hook.params, hook.state)
        timed(*step, meas[:rows], requested[:rows], command, flags, ts, ns[:rows])

    replay(1)  # compiles the timing loop: not timed
    replay(meas.shape[0])
    return ns.astype(float)


def run_bench(
    models,
    params=None,
    *,
    steps: int = 500,
    passes: int = 5,
    seed: int = 0,
    scenario: str = "test",
    **options,
) -> dict:
    """Time the four runtimes on the recorded drive; the figures of the module docstring.

    Parameters
    ----------
    models : sequence of TrainedModel or model directories
        The road models (as for the adaptive ABS).
    params : AbsParams, optional
        The ABS table (default: the tuned one).
    steps : int
        Estimator steps timed for PyTorch and onnxruntime (the first ones of the drive).
    passes : int
        Replays of the whole drive for the C timing.
    seed : int
        Sensor-noise seed of the recorded drive.
    scenario : str
        The drive.
    **options
        Options of the adaptive controller and the estimator.
    """
    from frabs import scenarios
    from frabs.abs.knowledge import ControllerKnowledge
    from frabs.deploy.c_runtime import STRICT_FLAGS, CStack
    from frabs.deploy.replay import record
    from frabs.errors import FrabsError
    from frabs.estimation.pack import load_models
    from frabs.sim.controllers import make_controller

    if steps < 1 or passes < 1:
        raise FrabsError("--steps and --passes must be positive")
    knowledge = ControllerKnowledge()
    nets = load_models(models)
    python = make_controller("adaptive", knowledge, params, models=nets, **options)
    stack = CStack.build(nets, params, knowledge=knowledge, **options)
    rec = record(scenarios.load(scenario), python, seed=seed)
    rows = np.arange(rec.meas.shape[0])
    every = stack.steps_per_ts
    full = (rows > 0) & (rows % every == 0)  # the steps in which the estimator runs
    ns_c, mean_c, clock_c = stack.time_steps(rec.meas, rec.requested, passes)
    ns_py = time_python(python, rec.meas, rec.requested)
    ns_numba = time_compiled(python, rec.meas, rec.requested)
    est_rows = rows[full][:steps]
    windows = [_series(rec.meas, est_rows, m.config.n) for m in nets]
    ns_torch = time_torch(nets, windows)
    ns_onnx = time_onnx(nets, windows)
    return {
        "step_us_torch": _median_us(ns_torch),
        "step_us_onnx": _median_us(ns_onnx),
        "step_us_python": _median_us(ns_py[full]),
        "step_us_numba": _median_us(ns_numba[full]),
        "step_us_numba_abs_only": _median_us(ns_numba[~full]),
        "step_us_c": _median_us(ns_c[:, full]),
        "step_us_c_p99": float(np.percentile(ns_c[:, full], 99)) / 1e3,
        "step_us_c_abs_only": _median_us(ns_c[:, ~full]),
        "step_us_c_mean": mean_c / 1e3,
        "step_us_python_abs_only": _median_us(ns_py[~full]),
        "clock_us": clock_c / 1e3,
        "paper_us_one_net": PAPER_US_ONE_NET,
        "target_us_c": TARGET_US_C,
        "target_us_python": TARGET_US_PYTHON,
        "q": len(nets),
        "archs": [m.config.arch for m in nets],
        "scenario": scenario,
        "rows": int(rec.meas.shape[0]),
        "full_steps": int(full.sum()),
        "passes_c": passes,
        "steps_torch_onnx": int(len(est_rows)),
        "compiler_flags": " ".join(STRICT_FLAGS),
        "cpu": _cpu(),
        "seed": seed,
    }
