"""Generated C99 of the whole online stack: Q MS-NNs, the MSPRT and the adaptive four-state ABS.

:func:`generate_c` packs the friction-aware ABS exactly as the simulator runs
it (:func:`frabs.sim.controllers.make_controller`: the rules' header, the ABS
table of :func:`frabs.abs.standard.pack`, the estimator's ``ep`` of
:func:`frabs.estimation.pack.pack_estimator`, the peak read's parameters; the
state behind the input guard of :mod:`frabs.abs.guard`) and writes it as
``static const double`` arrays next to the C of the kernels, which
:mod:`numba2c` (the translator, a package of its own) translates from the numba
kernels the simulator runs
(the entry points :data:`STACK_KERNEL` and :data:`NET_KERNEL`; the IntEnum
layouts reach the C as enum constants). The templates in ``frabs/deploy/c/``
hold only the public API around them. Two files come out: ``frabs_abs.h``
(the API) and ``frabs_abs.c``; docs/deploy.md describes them.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from importlib import resources
from pathlib import Path

import numpy as np

from frabs.errors import FrabsError
from numba2c import INCLUDES, TranslationError, c_double, comment_safe, translate
from numba2c.literals import c_real
from numba2c.literals import precision as real_type

#: The kernel the whole stack's C is translated from (module, function, argument types):
#: one 1 ms step of the adaptive ABS, ``(p, s, meas, requested, command, flags)``.
STACK_KERNEL = ("frabs.abs.guard", "guarded_adaptive_step", ("f8[:]",) * 6)
#: The kernel of one net's C:
#: ``net_predict(ep, net, es, pb_at, te_at, ring, head, work_at, v, theta)``.
NET_KERNEL = (
    "frabs.estimation.nets",
    "net_predict",
    ("f8[:]", "i8", "f8[:]", "i8", "i8", "i8", "i8", "i8", "f8", "f8"),
)
#: ``--precision`` -> the C type of the build's reals.
PRECISIONS = {"double": "double", "single": "float"}
#: File-scope names of the templates, kept clear of the translated ones.
_TEMPLATE_NAMES = (
    "P",
    "S0",
    "ROADS",
    *(
        f"HELD_{name}"
        for name in (
            "COMMAND",
            "FLAGS",
            "REJECTED",
            "LAST",
            "SAME",
            "PEDAL",
            "PEDAL_REQUEST",
            "PEDAL_SAME",
            "REQUEST",
            "MEAS",
            "N",
        )
    ),
)
HEADER_NAME = "frabs_abs.h"
SOURCE_NAME = "frabs_abs.c"
NET_HEADER_NAME = "frabs_net.h"
NET_SOURCE_NAME = "frabs_net.c"
DRIVER_NAME = "driver.c"
_TEMPLATES = "deploy/c"


@dataclass(frozen=True)
class CSource:
    """The two generated files and what they were built from.

    Attributes
    ----------
    header, source : str
        Text of the header and the source (``frabs_abs.h``, ``frabs_abs.c`` for the whole
        stack; ``frabs_net.h``, ``frabs_net.c`` for one net).
    info : dict
        ``q``, ``roads``, ``archs``, ``steps_per_ts``, ``ts_s``, ``dt_s``,
        ``param_doubles``, ``state_doubles`` (of ``frabs_state``) ...
    params, state : ndarray of float64
        The packed controller arrays written into the C file (for checks).
    """

    header: str
    source: str
    info: dict = field(hash=False)
    params: np.ndarray = field(repr=False, hash=False)
    state: np.ndarray = field(repr=False, hash=False)
    header_name: str = HEADER_NAME
    source_name: str = SOURCE_NAME

    @property
    def files(self) -> dict[str, str]:
        """File name -> text."""
        return {self.header_name: self.header, self.source_name: self.source}

    @property
    def digest(self) -> str:
        """SHA-256 of the two files."""
        h = hashlib.sha256()
        for name, text in self.files.items():
            h.update(name.encode() + b"\0" + text.encode() + b"\0")
        return h.hexdigest()

    def write(self, directory: str | os.PathLike) -> list[Path]:
        """Write both files into ``directory`` (created if missing); each appears whole or not
        at all, and both are in place before the call returns."""
        from frabs.fileio import atomic_path

        directory = Path(directory)
        if directory.exists() and not directory.is_dir():
            raise FrabsError(f"{directory}: exists and is not a directory")
        paths = []
        for name, text in self.files.items():
            with atomic_path(directory / name) as tmp:
                tmp.write_text(text)
            paths.append(directory / name)
        return paths


def template(name: str) -> str:
    """Text of a C template shipped in ``frabs/deploy/c``."""
    return (resources.files("frabs") / _TEMPLATES / name).read_text()


def c_string(text: str) -> str:
    """A C string literal of ``text`` (printable ASCII kept, everything else escaped)."""
    out = []
    for byte in text.encode():
        ch = chr(byte)
        if ch in '"\\':
            out.append("\\" + ch)
        elif 32 <= byte < 127 and ch != "?":  # '?': no trigraphs
            out.append(ch)
        else:
            out.append(f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def _enum(prefix: str, members: Iterable[tuple[str, int]]) -> str:
    body = ",\n".join(f"    {prefix}{name} = {int(value)}" for name, value in members)
    return "enum {\n" + body + "\n};"


def guard_defines() -> str:
    """``#define``s of the input guard's status and fault bits and its fallback time
    (:mod:`frabs.abs.guard`: the C names drop the ``STATUS_`` prefix)."""
    from frabs.abs import guard

    lines = ["#define FRABS_OK 0u"]
    for name in dir(guard):
        value = getattr(guard, name)
        if name.startswith("STATUS_") and name != "STATUS_REJECTED":
            lines.append(f"#define FRABS_{name.removeprefix('STATUS_')} {value}u")
    for name in dir(guard):
        if name.startswith("FAULT_"):
            lines.append(f"#define FRABS_{name} {getattr(guard, name)}u")
    lines.append(f"#define FRABS_FALLBACK_TIME {c_double(guard.FALLBACK_TIME)} /* [s] */")
    return "\n".join(lines)


def _int_enum(prefix: str, enum: type[IntEnum]) -> str:
    return _enum(prefix, ((m.name, m.value) for m in enum))


def _array(
    name: str, values: np.ndarray, sections: Sequence[tuple[int, str]], real: str | None = None
) -> str:
    """``static const double name[] = {...};`` with a comment at each section start; with
    ``real`` (the stack's): ``frabs_real`` and literals of that C type."""
    starts = dict(sections)
    ctype = "double" if real is None else "frabs_real"
    real = real or "double"
    lines = [f"static const {ctype} {name}[{len(values)}] = {{"]
    row: list[str] = []

    def flush() -> None:
        if row:
            lines.append("    " + " ".join(row))
            row.clear()

    for i, value in enumerate(values):
        if i in starts:
            flush()
            lines.append(f"    /* [{i}] {comment_safe(starts[i])} */")
        with real_type(real):
            item = c_real(value) + ","
        if row and sum(len(r) + 1 for r in row) + len(item) > 92:
            flush()
        row.append(item)
    flush()
    lines.append("};")
    return "\n".join(lines)


def _fill(text: str, values: dict[str, str]) -> str:
    """Replace every ``@KEY@`` of a template in one pass (inserted text is not rescanned)."""

    def value(match: re.Match) -> str:
        if match.group(1) not in values:  # pragma: no cover - a template/codegen mismatch
            raise FrabsError(f"internal error: no value for template field {match.group(0)}")
        return values[match.group(1)]

    return re.sub(r"@([A-Z0-9_]+)@", value, text)


@functools.cache
def kernels(entry: tuple, real: str = "double") -> object:
    """The C of the kernels of ``entry`` (:data:`STACK_KERNEL` or :data:`NET_KERNEL`) with
    float64 as C's ``real``, translated once per process (:func:`numba2c.translate`; the
    API's ``frabs_`` names and the templates' are kept clear)."""
    module, name, args = entry
    kernel = getattr(importlib.import_module(module), name)
    try:
        return translate(
            [(kernel, args)],
            reserved=_TEMPLATE_NAMES,
            reserved_prefixes=("frabs_", "FRABS_"),
            real=real,
        )
    except TranslationError as exc:
        raise FrabsError(f"the C translator refused a kernel: {exc}") from exc


def _kernel_fields(program) -> dict[str, str]:
    """Template fields of a translation: the code, its list of kernels, its libm calls."""
    listing = "\n".join(f" *   {comment_safe(line)}" for line in reversed(program.functions))
    libm = sorted(program.libm - {"fabs", "fabsf"})  # a compiler builtin, never a call
    return {
        "INCLUDES": INCLUDES,
        "KERNELS": program.code.rstrip("\n"),
        "KERNEL_LIST": listing,
        "LIBM": ", ".join(libm) if libm else "nothing",
    }


def _model_line(model, info=None) -> str:
    """One banner line: label, friction, architecture, window, Ts, source."""
    cfg = model.config
    label = info.label if info is not None else (cfg.road_name or "unlabelled")
    mu = info.mu if info is not None else cfg.road_mu
    friction = f" (mu = {mu:g})" if mu is not None else ""
    source = info.source if info is not None else model.source
    return f"{label}{friction}, {cfg.arch}, n = {cfg.n}, Ts = {cfg.Ts:g} s, from {source}"


def generate_net_c(model) -> CSource:
    """Generate the C of one trained network: ``frabs_net.h`` and ``frabs_net.c``.

    Parameters
    ----------
    model : TrainedModel or model directory
        Any architecture of :mod:`frabs.msnn`.

    Returns
    -------
    CSource
        ``frabs_net_predict(brake_pedal[n], motor_torque[n], speed, slope)``: the
        acceleration [m/s^2], as ``TrainedModel.predict_windows``.
    """
    from frabs import __version__
    from frabs.estimation.pack import load_models, pack_net

    (model,) = load_models([model])
    cfg = model.config
    block = pack_net(model, 0)
    banner = " * " + comment_safe("Road model: " + _model_line(model))
    common = {"VERSION": __version__, "BANNER": banner}
    header = _fill(template("frabs_net.h.in"), {**common, "N": str(cfg.n), "TS": c_double(cfg.Ts)})
    program = kernels(NET_KERNEL)
    source = _fill(
        template("frabs_net.c.in"),
        {
            **common,
            **_kernel_fields(program),
            "PARAMS": _array("P", block, [(0, f"{cfg.arch} (NF header, then its arrays)")]),
            "PREDICT": program.entries[0],
            "ROAD": c_string(cfg.road_name or ""),
        },
    )
    info = {
        "arch": cfg.arch,
        "road": cfg.road_name,
        "n": cfg.n,
        "ts_s": float(cfg.Ts),
        "param_doubles": len(block),
        "source": str(model.source),
    }
    return CSource(
        header=header,
        source=source,
        info=info,
        params=block,
        state=np.zeros(0),
        header_name=NET_HEADER_NAME,
        source_name=NET_SOURCE_NAME,
    )


def generate_c(
    models: Sequence,
    params=None,
    *,
    knowledge=None,
    rules=None,
    label: str = "adaptive",
    precision: str = "double",
    **options,
) -> CSource:
    """Generate the C of the friction-aware ABS for these road models and ABS parameters.

    Parameters
    ----------
    models : sequence of TrainedModel or model directories
        The ``Q >= 2`` road models (any architecture of :mod:`frabs.msnn`, one ``Ts``,
        each with a road label).
    params : AbsParams, optional
        The ABS table (default: the tuned one shipped with frabs).
    knowledge : ControllerKnowledge, optional
        The nominal car the controller is calibrated for (its step is ``frabs_step``'s);
        default the documented car at 1 ms.
    rules : Rules, optional
        The rules (default: every rule, the ``extended`` preset; ``paper``: none).
    label : str
        The mode's name in the banner (``adaptive``, ``paper`` ...).
    precision : str
        ``double`` (the numba kernels' bits) or ``single``: the same code in ``float``
        (``frabs_real``), for FPUs without double support.
    **options
        Options of the estimator (``method``, ``sigma``, ``window``, ``threshold``,
        ``initial``).

    Returns
    -------
    CSource
    """
    from frabs import __version__
    from frabs.abs.adaptive_layout import AdaptiveParam
    from frabs.abs.guard import Held
    from frabs.abs.knowledge import ControllerKnowledge
    from frabs.abs.outputs import Flag
    from frabs.abs.params import load
    from frabs.abs.rules import Rules, rule_names
    from frabs.abs.standard import AbsParam, RoadField
    from frabs.estimation import layout
    from frabs.estimation.layout import EP, ModelField
    from frabs.estimation.pack import load_models, model_infos
    from frabs.sim.controllers import make_controller
    from frabs.vehicle.measurements import Meas

    if precision not in PRECISIONS:
        raise FrabsError(f"unknown --precision '{precision}' (use double or single)")
    real = PRECISIONS[precision]
    loaded = load_models(models)
    infos = model_infos(loaded)
    params = params or load()
    knowledge = knowledge or ControllerKnowledge()
    rules = rules or Rules()
    ctrl = make_controller("adaptive", knowledge, params, models=loaded, rules=rules, **options)
    p = np.asarray(ctrl.params, dtype=np.float64)
    s0 = np.asarray(ctrl.state, dtype=np.float64)
    est_at = int(p[AdaptiveParam.EST_AT])
    abs_at = int(p[AdaptiveParam.ABS_AT])
    ep = p[est_at : est_at + int(p[AdaptiveParam.EST_LEN])]
    q = len(loaded)
    method = next(k for k, v in layout.METHODS.items() if v == int(ep[EP.METHOD]))
    sections = [(0, "header (AdaptiveParam)"), (abs_at, "ABS (AbsParam), then one row per road")]
    for j, road in enumerate(params.roads):
        row = abs_at + AbsParam.ROADS + j * RoadField.N
        sections.append((row, f"beta of road {j}: {road.road} (RoadField)"))
    sections.append((est_at, f"estimator (EP): {method}, then one row per model (ModelField)"))
    for i, (model, info) in enumerate(zip(loaded, infos, strict=True)):
        net = est_at + int(ep[EP.MODELS + i * layout.MODEL_FIELDS + ModelField.NET])
        sections.append((net, f"net {i}: {info.label}, {model.config.arch}, n = {model.config.n}"))
    sections.append((int(p[AdaptiveParam.PEAK_AT]), "peak read (PeakParam), then the tire"))
    state_sections = [(0, "held outputs (Held)"), (Held.N, "adaptive state (AdaptiveState)")]
    active = [name.replace("_", "-") for name in rules.active()]
    off = [name for name in rule_names() if name not in active]
    banner = [
        f"Mode: {label}; road models (Q = {q}), in selection order:",
        *(
            f"  {i}: {_model_line(m, info)}"
            for i, (m, info) in enumerate(zip(loaded, infos, strict=True))
        ),
        f"Estimator: {method}, sigma_e = {ep[EP.SIGMA]:g} m/s^2, N_s = {int(ep[EP.WINDOW])}, "
        f"L_th = {ep[EP.THRESHOLD]:g}, initial model {int(ep[EP.INITIAL])}"
        + ("" if rules.use_estimator else " (frozen: not run)"),
        f"ABS table: {', '.join(params.names())} ({params.provenance or 'frabs'})",
        f"Rules on: {', '.join(active) or 'none (the published scheme)'}",
        f"Rules off: {', '.join(off) or 'none'}",
        f"Calibrated for: wheel radius {knowledge.vehicle.wheel_radius:g} m, brake lag "
        f"{knowledge.brake_lag:g} s; every rule constant is in P (header, by name)",
    ]
    banner_text = "\n".join(" * " + comment_safe(line) for line in banner)
    meas_enum = f"#define FRABS_N_MEAS {int(Meas.N)}\n" + _int_enum("FRABS_MEAS_", Meas)
    common = {"VERSION": __version__, "BANNER": banner_text}
    header = _fill(
        template("frabs_abs.h.in"),
        {
            **common,
            "Q": str(q),
            "N_ROADS": str(len(params.roads)),
            "DT": c_double(knowledge.dt),
            "TS": c_double(ep[EP.TS]),
            "STEPS_PER_TS": str(int(p[AdaptiveParam.STEPS_PER_TS])),
            "STATE_DOUBLES": str(len(s0)),
            "MEAS_ENUM": meas_enum,
            "FLAG_ENUM": f"#define FRABS_N_FLAGS {int(Flag.N)}\n" + _int_enum("FRABS_FLAG_", Flag),
            "GUARD_DEFINES": guard_defines(),
            "REAL": real,
            "PRECISION": precision,
        },
    )
    labels = ", ".join(c_string(info.label) for info in infos)
    program = kernels(STACK_KERNEL, real)
    source = _fill(
        template("frabs_abs.c.in"),
        {
            **common,
            **_kernel_fields(program),
            "PARAMS": "/* P: the controller's parameters */\n" + _array("P", p, sections, real),
            "STATE0": "/* S0: its initial state */\n" + _array("S0", s0, state_sections, real),
            "ZERO": "0.0" if real == "double" else "0.0f",
            "ROADS": f"static const char *const ROADS[FRABS_Q] = {{{labels}}};",
            "HELD": _int_enum("HELD_", Held),
            "STEP": program.entries[0],
        },
    )
    info = {
        "mode": label,
        "q": q,
        "roads": [i.label for i in infos],
        "mus": [i.mu for i in infos],
        "archs": [m.config.arch for m in loaded],
        "sources": [i.source for i in infos],
        "method": method,
        "rules": active,
        "steps_per_ts": int(p[AdaptiveParam.STEPS_PER_TS]),
        "ts_s": float(ep[EP.TS]),
        "dt_s": float(knowledge.dt),
        "param_doubles": len(p),
        "state_doubles": len(s0),
        "libm": sorted(program.libm - {"fabs", "fabsf"}),
        "real": real,
        "precision": precision,
    }
    return CSource(header=header, source=source, info=info, params=p, state=s0)
