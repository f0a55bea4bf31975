"""Generated C99 of the whole online stack: Q MS-NNs, the MSPRT and the adaptive four-state ABS.

:func:`generate_c` packs the adaptive controller exactly as the simulator
runs it (:func:`frabs.abs.adaptive.adaptive_controller`: the estimator's
``ep`` of :func:`frabs.estimation.pack.pack_estimator`, the ABS table of
:func:`frabs.abs.controller.pack`, the adaptive header) and writes it as
``static const double`` arrays into a C transcription of the numba kernels
(templates in ``frabs/deploy/c/``). The array layouts reach the C code as
enums generated from the Python ``IntEnum`` definitions, so the two can
never disagree. Two files come out: ``frabs_abs.h`` (the API) and
``frabs_abs.c``; docs/deploy.md describes them.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from importlib import resources
from pathlib import Path

import numpy as np

from frabs.errors import FrabsError

HEADER_NAME = "frabs_abs.h"
SOURCE_NAME = "frabs_abs.c"
NET_HEADER_NAME = "frabs_net.h"
NET_SOURCE_NAME = "frabs_net.c"
DRIVER_NAME = "driver.c"
#: Doubles of the C state after the Python controller's state: 4 torques, 5 flags, 1 count.
HELD_DOUBLES = 10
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


def c_double(x: float) -> str:
    """A C literal that parses to exactly ``x`` (shortest round-trip repr)."""
    x = float(x)
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    text = repr(x)
    return text if any(c in text for c in ".en") else text + ".0"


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


def _comment_safe(text: str) -> str:
    """``text`` for the inside of a C block comment: ASCII, no ``*/`` nor ``/*`` (-Wcomment)."""
    return text.encode("ascii", "replace").decode().replace("*/", "* /").replace("/*", "/ *")


def _enum(prefix: str, members: Iterable[tuple[str, int]]) -> str:
    body = ",\n".join(f"    {prefix}{name} = {int(value)}" for name, value in members)
    return "enum {\n" + body + "\n};"


def _int_enum(prefix: str, enum: type[IntEnum]) -> str:
    return _enum(prefix, ((m.name, m.value) for m in enum))


def _array(name: str, values: np.ndarray, sections: Sequence[tuple[int, str]]) -> str:
    """``static const double name[] = {...};`` with a comment at each section start."""
    starts = dict(sections)
    lines = [f"static const double {name}[{len(values)}] = {{"]
    row: list[str] = []

    def flush() -> None:
        if row:
            lines.append("    " + " ".join(row))
            row.clear()

    for i, value in enumerate(values):
        if i in starts:
            flush()
            lines.append(f"    /* [{i}] {_comment_safe(starts[i])} */")
        item = c_double(value) + ","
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


def _net_constants(models: Sequence, ring: int) -> tuple[list, list]:
    """Integer and double constants the net kernels (``nets.c.in``) need."""
    from frabs.estimation import layout, nets

    centers = [
        max(len(m.config.hyper.brake_centers_resolved), len(m.config.hyper.torque_centers_resolved))
        for m in models
        if m.config.arch in ("msnn", "msnn-fl")
    ]
    integers = [
        ("ARCH_MSNN", layout.ARCH_MSNN),
        ("ARCH_MSNN_FL", layout.ARCH_MSNN_FL),
        ("ARCH_MSNN18", layout.ARCH_MSNN18),
        ("ARCH_GPNN", layout.ARCH_GPNN),
        ("FRABS_RING", ring),  # the longest window: the input ring buffers
        ("FRABS_CENTERS", max(centers, default=1)),  # the most membership centers of a net
    ]
    doubles = [
        ("FAR", nets._FAR, "virtual outer neighbours of the membership centers"),
        ("LIMIT_X_MAX", nets._LIMIT_X_MAX, "demand-to-limit ratio clip (msnn-fl)"),
    ]
    return integers, doubles


def _constants(integers: Sequence[tuple[str, int]], doubles: Sequence[tuple]) -> str:
    """An enum of the integers and a ``#define`` (with its note) per double."""
    defines = (f"#define {name} ({c_double(value)}) /* {note} */" for name, value, note in doubles)
    return _enum("", integers) + "\n" + "\n".join(defines)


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
    from frabs.estimation.layout import NF
    from frabs.estimation.pack import load_models, pack_net

    (model,) = load_models([model])
    cfg = model.config
    block = pack_net(model, 0)
    banner = " * " + _comment_safe("Road model: " + _model_line(model))
    common = {"VERSION": __version__, "BANNER": banner}
    header = _fill(template("frabs_net.h.in"), {**common, "N": str(cfg.n), "TS": c_double(cfg.Ts)})
    integers, doubles = _net_constants([model], cfg.n)
    source = _fill(
        template("frabs_net.c.in"),
        {
            **common,
            "ENUMS": _int_enum("NF_", NF),
            "CONSTANTS": _constants(integers, doubles),
            "PARAMS": _array("P", block, [(0, f"{cfg.arch} (NF header, then its arrays)")]),
            "NET_KERNELS": template("nets.c.in"),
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
    vehicle=None,
    dt: float = 1e-3,
    **options,
) -> CSource:
    """Generate the C of the adaptive ABS for these road models and ABS parameters.

    Parameters
    ----------
    models : sequence of TrainedModel or model directories
        The ``Q >= 2`` road models, as for :func:`frabs.abs.adaptive.adaptive_controller`
        (any architecture of :mod:`frabs.msnn`, one ``Ts``, each with a road label).
    params : AbsParams, optional
        The ABS table (default: the tuned one shipped with frabs).
    vehicle : VehicleParams, optional
        The car (its wheel radius enters the slip); default the documented car.
    dt : float
        Step of ``frabs_step`` [s] (the simulator's 1 ms).
    **options
        Options of ``adaptive_controller`` and of the estimator (``method``, ``sigma``,
        ``window``, ``threshold``, ``initial``, ``start``, ``spare_time``, ``probe_hold``,
        ``guard``, ``deep``).

    Returns
    -------
    CSource
    """
    from frabs import __version__
    from frabs.abs import adaptive, controller, fsm, slip
    from frabs.abs.adaptive import AH, AV, adaptive_controller
    from frabs.abs.controller import AP, AS, RF
    from frabs.abs.params import load
    from frabs.abs.peak import PK, PW
    from frabs.estimation import layout
    from frabs.estimation.layout import EP, ES, MF, NF
    from frabs.estimation.pack import load_models, model_infos
    from frabs.vehicle.measurements import Meas
    from frabs.vehicle.params import VehicleParams
    from frabs.vehicle.tire import MF as TIRE

    loaded = load_models(models)
    infos = model_infos(loaded)
    params = params or load()
    vehicle = vehicle or VehicleParams()
    ctrl = adaptive_controller(vehicle, loaded, params, dt=dt, **options)
    p = np.asarray(ctrl.params, dtype=np.float64)
    s0 = np.asarray(ctrl.state, dtype=np.float64)
    est_at = int(p[AH.EST_AT])
    ep = p[est_at : est_at + int(p[AH.EST_LEN])]
    q = len(loaded)
    method = next(k for k, v in layout.METHODS.items() if v == int(ep[EP.METHOD]))
    sections = [(0, "adaptive header (AH)"), (int(p[AH.ABS_AT]), "ABS (AP), then one row per road")]
    for j, road in enumerate(params.roads):
        row = int(p[AH.ABS_AT]) + AP.ROADS + j * controller.ROAD_FIELDS
        sections.append((row, f"beta of road {j}: {road.road} (RF)"))
    sections.append((est_at, f"estimator (EP): {method}, then one row per model (MF)"))
    for i, (model, info) in enumerate(zip(loaded, infos, strict=True)):
        net = est_at + int(ep[EP.MODELS + i * layout.MODEL_FIELDS + MF.NET])
        sections.append((net, f"net {i}: {info.label}, {model.config.arch}, n = {model.config.n}"))
    state_sections = [(0, "adaptive state (AV)"), (AV.N, "ABS state (AS)")]
    state_sections.append((AV.N + AS.N, "estimator state (ES), rings and history"))
    banner = [
        f"Road models (Q = {q}), in selection order:",
        *(
            f"  {i}: {_model_line(m, info)}"
            for i, (m, info) in enumerate(zip(loaded, infos, strict=True))
        ),
        f"Estimator: {method}, sigma_e = {ep[EP.SIGMA]:g} m/s^2, N_s = {int(ep[EP.WINDOW])}, "
        f"L_th = {ep[EP.THRESHOLD]:g}, initial model {int(ep[EP.INITIAL])}",
        f"ABS table: {', '.join(params.names())} ({params.provenance or 'frabs'})",
        f"Adaptive rules: start model {int(p[AH.START])}, spare time {p[AH.SPARE_TIME]:g} s "
        f"(chained {p[AH.CHAIN_SPARE_TIME]:g} s), probe hold {p[AH.PROBE_HOLD]:g} s, "
        f"one class down {'on' if p[AH.ONE_DOWN] > 0 else 'off'}, doubt {p[AH.DOUBT]:g}, "
        f"freeze below {p[AH.FREEZE_SPEED]:g} m/s, peak read {p[AH.PEAK_DELAY]:g} s after a "
        f"crossing (bias {p[AH.PEAK_BIAS]:g}, beta placed at the read + "
        f"{p[AH.INTERP_BIAS]:g}, per side on a split road: reads {adaptive.SPLIT_GAP:g} "
        f"apart, the high side at most {adaptive.SPLIT_CAP:g} above), "
        f"raise back to T_bmin at {p[int(p[AH.ABS_AT]) + AP.RAISE]:g} k; "
        f"wheel radius {vehicle.wheel_radius:g} m",
    ]
    banner_text = "\n".join(" * " + _comment_safe(line) for line in banner)
    meas_enum = f"#define FRABS_N_MEAS {len(Meas)}\n" + _int_enum("FRABS_MEAS_", Meas)
    common = {"VERSION": __version__, "BANNER": banner_text}
    header = _fill(
        template("frabs_abs.h.in"),
        {
            **common,
            "Q": str(q),
            "N_ROADS": str(len(params.roads)),
            "DT": c_double(dt),
            "TS": c_double(ep[EP.TS]),
            "STEPS_PER_TS": str(int(p[AH.STEPS_PER_TS])),
            "CORE_DOUBLES": str(len(s0)),
            "HELD_DOUBLES": str(HELD_DOUBLES),
            "MEAS_ENUM": meas_enum,
        },
    )
    enums = "\n".join(
        _int_enum(prefix, enum)
        for prefix, enum in (
            ("AH_", AH),
            ("AV_", AV),
            ("AP_", AP),
            ("RF_", RF),
            ("AS_", AS),
            ("EP_", EP),
            ("MF_", MF),
            ("NF_", NF),
            ("ES_", ES),
            ("PK_", PK),
            ("PW_", PW),
            ("TIRE_", TIRE),
        )
    )
    net_integers, net_doubles = _net_constants(loaded, int(ep[EP.RING]))
    integers = [
        *net_integers,
        ("METHOD_WTA", layout.METHOD_WTA),
        ("METHOD_MSPRT", layout.METHOD_MSPRT),
        ("FLAG_INPUTS", layout.FLAG_INPUTS),
        ("FLAG_ACC", layout.FLAG_ACC),
        ("MODEL_FIELDS", layout.MODEL_FIELDS),
        ("ROAD_FIELDS", controller.ROAD_FIELDS),
        ("SELECT_FIXED", controller.SELECT_FIXED),
        ("SELECT_ORACLE", controller.SELECT_ORACLE),
        ("SELECT_ADAPTIVE", controller.SELECT_ADAPTIVE),
        ("SOURCE_MEASURED", slip.SOURCE_MEASURED),
        ("SOURCE_ESTIMATED", slip.SOURCE_ESTIMATED),
        ("RAISE", fsm.RAISE),
        ("HOLD_HIGH", fsm.HOLD_HIGH),
        ("LOWER", fsm.LOWER),
        ("HOLD_LOW", fsm.HOLD_LOW),
    ]
    doubles = [
        *net_doubles,
        ("E", math.e, "Euler's number"),
        ("HARD_PEDAL", adaptive.HARD_PEDAL, "[-] a hard braking"),
        ("REQUEST_MIN", controller.REQUEST_MIN, "[N m] brake released below"),
        ("SPEED_FILTER_TIME", controller.SPEED_FILTER_TIME, "[s] speed low-pass"),
        ("SLIP_SPEED_FLOOR", slip.SLIP_SPEED_FLOOR, "[m/s] slip speed floor"),
        ("SLIP_TOLERANCE", slip.SLIP_TOLERANCE, "[m/s] speed band the slip ignores"),
        ("RECOVERY_SLIP_RATE", fsm.RECOVERY_SLIP_RATE, "[1/s] recovery hold: slip rise allowed"),
        ("LOCKED_SLIP", fsm.LOCKED_SLIP, "[-] a locked wheel's slip"),
        ("CEILING_SLIP", controller.CEILING_SLIP, "[-] slip ceiling of the fast release"),
        ("CEILING_RATE_FACTOR", controller.CEILING_RATE_FACTOR, "[-] its rate factor"),
        ("FALL_AWAY", controller.FALL_AWAY, "[-] road fell away: excess over applied torque"),
        ("FALL_STEPS", float(controller.FALL_STEPS), "[steps] ... growing this long"),
        ("DUMP_RATE_FACTOR", controller.DUMP_RATE_FACTOR, "[-] then dumped at once"),
        ("SPLIT_GAP", adaptive.SPLIT_GAP, "[-] front reads this far apart: a split road"),
        ("SPLIT_CAP", adaptive.SPLIT_CAP, "[-] high side's beta at most this above the low"),
        (
            "OMEGA_RATE_FILTER_TIME",
            controller.OMEGA_RATE_FILTER_TIME,
            "[s] wheel acceleration low-pass",
        ),
        ("REFERENCE_GAIN", slip.REFERENCE_GAIN, "[1/s] speed reference pull"),
        ("REFERENCE_MAX_RISE", slip.REFERENCE_MAX_RISE, "[m/s^2] speed reference rise"),
    ]
    constants = _constants(integers, doubles)
    labels = ", ".join(c_string(info.label) for info in infos)
    blocks = [int(ep[EP.MODELS + i * layout.MODEL_FIELDS + MF.NET]) for i in range(q)]
    cases = "\n".join(
        f"    case {i}: /* {_comment_safe(info.label)}, {m.config.arch} */\n"
        f"        return net_predict(P + {est_at}, {block}, es, pb_at, te_at, ring, head, v,"
        " theta);"
        for i, (m, info, block) in enumerate(zip(loaded, infos, blocks, strict=True))
    )
    nets_code = (
        "/* Prediction of model i: net_predict on its block of P (constant offsets). */\n"
        "static double model_predict(int i, const double *es, int pb_at, int te_at, int ring, "
        "int head,\n                            double v, double theta)\n{\n"
        f"    switch (i) {{\n{cases}\n    default:\n        return NAN;\n    }}\n}}"
    )
    source = _fill(
        template("frabs_abs.c.in"),
        {
            **common,
            "ENUMS": enums,
            "CONSTANTS": constants,
            "NET_KERNELS": template("nets.c.in"),
            "PARAMS": "/* P: the adaptive controller's parameters */\n" + _array("P", p, sections),
            "STATE0": "/* S0: its initial state */\n" + _array("S0", s0, state_sections),
            "ROADS": f"static const char *const ROADS[FRABS_Q] = {{{labels}}};",
            "NETS": nets_code,
        },
    )
    info = {
        "q": q,
        "roads": [i.label for i in infos],
        "mus": [i.mu for i in infos],
        "archs": [m.config.arch for m in loaded],
        "sources": [i.source for i in infos],
        "method": method,
        "steps_per_ts": int(p[AH.STEPS_PER_TS]),
        "ts_s": float(ep[EP.TS]),
        "dt_s": float(dt),
        "param_doubles": len(p),
        "state_doubles": len(s0) + HELD_DOUBLES,
    }
    return CSource(header=header, source=source, info=info, params=p, state=s0)
