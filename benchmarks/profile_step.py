"""Where one full online step spends its time, kernel by kernel, in numba and in the generated C.

Run::

    python benchmarks/profile_step.py --models M-DRY M-WET M-SNOW M-ICE [--reps 20] [--json]

The ``test`` drive is recorded with the adaptive ABS (as ``frabs bench`` does); the
controller's state is saved just before each of its full steps (the steps in which the
estimator runs). Each kernel is then called alone on every saved state, ``reps`` times, in a
compiled loop (numba) or a C loop (the generated ``frabs_abs.c`` included by a small
harness, built with the strict flags), and timed around the whole loop: mean ns per call,
the cost of copying a state first (for the kernels that write it) subtracted.

Rows (µs per full step):

``nets``
    The Q ``net_predict`` calls on the windows of the saved states.
``msprt``, ``wta``
    The selection (errors, evidences, the method, the friction estimate:
    ``_evidence_step``) with the MSPRT, or with WTA.
``estimator``
    ``estimator_step`` whole (push, nets, selection).
``full_step``
    The guarded adaptive step at a full step (what ``frabs bench`` times), in the loop.
``abs_only``
    The same at the step after (no estimator).
``glue``
    ``full_step - abs_only - estimator``: the rules around the estimator's choice.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba as nb
import numpy as np

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include "frabs_abs.c"
#include <string.h>
#include <time.h>

static double now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

/* kernel: 0 nets, 1 selection, 2 estimator_step, 3 full guarded step, 4 copy only */
double prof_run(int kernel, double *snaps, long nsnap, long width, const double *meas,
                const double *requested, long reps, long est_off, long ep_off, const double *pe_in)
{
    static double work[4096];
    double command[4], flags[FRABS_N_FLAGS];
    volatile double sink = 0.0;
    const double *pe = (pe_in != NULL) ? pe_in : (P + ep_off);
    long r, k;
    int64_t i, q = (int64_t)pe[EP_Q];
    double t0 = now_ns();
    for (r = 0; r < reps; r++) {
        for (k = 0; k < nsnap; k++) {
            double *snap = snaps + k * width;
            const double *m = meas + k * FRABS_N_MEAS;
            if (kernel == 0) {
                double *es = snap + est_off;
                int64_t head = (int64_t)es[ES_HEAD];
                double v = m[FRABS_MEAS_SPEED], theta = m[FRABS_MEAS_SLOPE];
#if NET_TRIG
                int64_t work_at = (int64_t)pe[EP_ES_WORK] + 2;
                es[work_at - 2] = cos(theta);
                es[work_at - 1] = sin(theta);
#endif
                for (i = 0; i < q; i++) {
                    int64_t net = (int64_t)pe[EP_MODELS + i * MODEL_FIELDS + ModelField_NET];
                    sink += net_predict(pe, net, es, (int64_t)pe[EP_ES_PB], (int64_t)pe[EP_ES_TE],
                                        (int64_t)pe[EP_RING], head, NET_TAIL);
                }
                continue;
            }
            memcpy(work, snap, (size_t)width * sizeof(double));
            if (kernel == 1) {
                sink += (double)evidence_step(pe, work + est_off, m[FRABS_MEAS_ACC], 0);
            } else if (kernel == 2) {
                sink += (double)estimator_step(pe, work + est_off, m[FRABS_MEAS_BRAKE_PEDAL],
                                               m[FRABS_MEAS_MOTOR_TORQUE], m[FRABS_MEAS_SPEED],
                                               m[FRABS_MEAS_SLOPE], m[FRABS_MEAS_ACC]);
            } else if (kernel == 3) {
                sink += (double)guarded_adaptive_step(P, work, m, requested + k * 4, command,
                                                      flags);
            } else {
                sink += work[0];
            }
        }
    }
    (void)sink;
    return (now_ns() - t0) / (double)(reps * nsnap);
}
"""


def _tail() -> tuple[str, str]:
    """The C arguments of ``net_predict`` after ``head``, in the form this tree's kernel takes
    (so that the script times the trees before and after the scratch and the slope's sine and
    cosine alike)."""
    from frabs.estimation.layout import EP

    if hasattr(EP, "ES_WORK"):
        return "1", "work_at, v, theta"
    return "0", "v, theta"


def _numba_kernels():
    from frabs.abs.guard import guarded_adaptive_step
    from frabs.estimation.kernels import _evidence_step, estimator_step
    from frabs.estimation.layout import EP, ES, MODEL_FIELDS, ModelField
    from frabs.estimation.nets import net_predict
    from frabs.vehicle.measurements import Meas

    if hasattr(EP, "ES_WORK"):
        work_field = int(EP.ES_WORK)

        @nb.njit
        def nets(pe, es, head, v, theta):
            pb_at, te_at, ring = int(pe[EP.ES_PB]), int(pe[EP.ES_TE]), int(pe[EP.RING])
            work_at = int(pe[work_field])
            work_at += 2
            es[work_at - 2] = math.cos(theta)
            es[work_at - 1] = math.sin(theta)
            out = 0.0
            for i in range(int(pe[EP.Q])):
                net = int(pe[EP.MODELS + i * MODEL_FIELDS + ModelField.NET])
                out += net_predict(pe, net, es, pb_at, te_at, ring, head, work_at, v, theta)
            return out
    else:

        @nb.njit
        def nets(pe, es, head, v, theta):
            pb_at, te_at, ring = int(pe[EP.ES_PB]), int(pe[EP.ES_TE]), int(pe[EP.RING])
            out = 0.0
            for i in range(int(pe[EP.Q])):
                net = int(pe[EP.MODELS + i * MODEL_FIELDS + ModelField.NET])
                out += net_predict(pe, net, es, pb_at, te_at, ring, head, v, theta)
            return out

    @nb.njit
    def run(kernel, snaps, meas, requested, reps, est_off, pe, p):
        work = np.empty(snaps.shape[1])
        command = np.zeros(4)
        flags = np.zeros(32)
        sink = 0.0
        for _ in range(reps):
            for k in range(snaps.shape[0]):
                m = meas[k]
                if kernel == 0:
                    es = snaps[k, est_off:]
                    sink += nets(pe, es, int(es[ES.HEAD]), m[Meas.SPEED], m[Meas.SLOPE])
                    continue
                work[:] = snaps[k]
                es = work[est_off:]
                if kernel == 1:
                    sink += _evidence_step(pe, es, m[Meas.ACC], 0)
                elif kernel == 2:
                    sink += estimator_step(
                        pe,
                        es,
                        m[Meas.BRAKE_PEDAL],
                        m[Meas.MOTOR_TORQUE],
                        m[Meas.SPEED],
                        m[Meas.SLOPE],
                        m[Meas.ACC],
                    )
                elif kernel == 3:
                    sink += guarded_adaptive_step(p, work, m, requested[k], command, flags)
                else:
                    sink += work[0]
        return sink

    return run


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--models", nargs="+", required=True)
    parser.add_argument("--reps", type=int, default=20)
    parser.add_argument("--rounds", type=int, default=5, help="best of this many")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)

    from frabs import scenarios
    from frabs.abs.adaptive_layout import AdaptiveParam, AdaptiveState
    from frabs.abs.guard import Held, guarded_adaptive_step
    from frabs.abs.knowledge import ControllerKnowledge
    from frabs.abs.outputs import Flag
    from frabs.deploy.c_codegen import generate_c
    from frabs.deploy.c_runtime import STRICT_FLAGS, compiler
    from frabs.deploy.replay import record
    from frabs.estimation.pack import load_models, with_options
    from frabs.sim.controllers import make_controller

    knowledge = ControllerKnowledge()
    nets = load_models(args.models)
    ctrl = make_controller("adaptive", knowledge, None, models=nets)
    rec = record(scenarios.load("test"), ctrl, seed=0)
    p = np.asarray(ctrl.params, dtype=np.float64)
    every = int(p[AdaptiveParam.STEPS_PER_TS])
    est_at = int(p[AdaptiveParam.EST_AT])
    pe = p[est_at : est_at + int(p[AdaptiveParam.EST_LEN])].copy()
    pe_wta = with_options(pe, method="wta")
    est_off = Held.N + AdaptiveState.EST
    # the states before each full step, and the step after each (abs only)
    state = ctrl.state.copy()
    command, flags = np.zeros(4), np.zeros(Flag.N)
    full, after, rows_full, rows_after = [], [], [], []
    for k in range(rec.meas.shape[0]):
        if k > 0 and k % every == 0:
            full.append(state.copy())
            rows_full.append(k)
        elif k > 1 and k % every == 1:
            after.append(state.copy())
            rows_after.append(k)
        guarded_adaptive_step(p, state, rec.meas[k], rec.requested[k], command, flags)
    snaps = {"full": np.array(full), "after": np.array(after)}
    meas = {"full": rec.meas[rows_full].copy(), "after": rec.meas[rows_after].copy()}
    req = {"full": rec.requested[rows_full].copy(), "after": rec.requested[rows_after].copy()}

    # (name, kernel, which snapshots, estimator parameters)
    jobs = [
        ("nets", 0, "full", pe),
        ("msprt", 1, "full", pe),
        ("wta", 1, "full", pe_wta),
        ("estimator", 2, "full", pe),
        ("full_step", 3, "full", pe),
        ("abs_only", 3, "after", pe),
        ("copy", 4, "full", pe),
    ]
    run = _numba_kernels()
    best_nb = {}
    best_c = {}
    with tempfile.TemporaryDirectory(prefix="frabs-prof-") as tmp:
        generate_c(nets).write(tmp)
        trig, tail = _tail()
        harness = HARNESS.replace("NET_TRIG", trig).replace("NET_TAIL", tail)
        (Path(tmp) / "prof.c").write_text(harness)
        lib_path = Path(tmp) / "libprof.so"
        cmd = [compiler(), *STRICT_FLAGS, "-fPIC", "-shared", "-o", str(lib_path), "prof.c", "-lm"]
        subprocess.run(cmd, cwd=tmp, check=True)
        lib = ctypes.CDLL(str(lib_path))
        dp = ctypes.POINTER(ctypes.c_double)
        lib.prof_run.restype = ctypes.c_double
        lib.prof_run.argtypes = [ctypes.c_int, dp, ctypes.c_long, ctypes.c_long, dp, dp]
        lib.prof_run.argtypes += [ctypes.c_long, ctypes.c_long, ctypes.c_long, dp]

        def ptr(a):
            return a.ctypes.data_as(dp)

        for _name, kernel, which, ep in jobs:
            run(kernel, snaps[which][:2], meas[which][:2], req[which][:2], 1, est_off, ep, p)
        for _ in range(args.rounds):
            for name, kernel, which, ep in jobs:
                s, m, r = snaps[which], meas[which], req[which]
                t0 = time.perf_counter_ns()
                run(kernel, s, m, r, args.reps, est_off, ep, p)
                ns = (time.perf_counter_ns() - t0) / (args.reps * s.shape[0])
                best_nb[name] = min(best_nb.get(name, np.inf), ns)
                ns_c = lib.prof_run(
                    kernel,
                    ptr(s),
                    s.shape[0],
                    s.shape[1],
                    ptr(m),
                    ptr(r),
                    args.reps,
                    est_off,
                    est_at,
                    ptr(ep) if ep is pe_wta else None,
                )
                best_c[name] = min(best_c.get(name, np.inf), ns_c)
    table = {}
    for label, best in (("numba", best_nb), ("c", best_c)):
        copy = best["copy"]
        us = {k: (v - (copy if k not in ("nets", "copy") else 0.0)) / 1e3 for k, v in best.items()}
        us["glue"] = us["full_step"] - us["abs_only"] - us["estimator"]
        table[label] = {k: round(v, 3) for k, v in us.items()}
    table["full_steps"] = len(full)
    table["reps"] = args.reps
    table["rounds"] = args.rounds
    if args.json:
        print(json.dumps(table))
    else:
        names = [k for k in table["numba"] if k != "copy"]
        print(f"{'µs per full step':<16}{'numba':>8}{'C':>8}")
        for k in names:
            print(f"{k:<16}{table['numba'][k]:>8.3f}{table['c'][k]:>8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
