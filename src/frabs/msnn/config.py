"""Hyperparameters, nominal vehicle values and the saved-model configuration.

Everything here is plain Python and numpy (no torch), so a saved model can be
validated and run by :mod:`frabs.msnn.reference` on a machine without torch.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from frabs.errors import FrabsError
from frabs.road import MU_MAX, MU_MIN

#: Architectures, in the order the documentation presents them.
ARCHITECTURES: tuple[str, ...] = ("msnn", "msnn-fl", "msnn18", "gpnn")

#: Architectures built on eq. (5) (they learn physical parameters).
PHYSICAL_ARCHITECTURES: frozenset[str] = frozenset({"msnn", "msnn-fl"})

#: Gravitational acceleration [m/s^2] (standard gravity, rounded as in the paper's eq. 2).
GRAVITY = 9.81

#: Time constant [s] of the exponentially decaying tap profile that initialises the
#: FIR local models: a brake or drive actuation lag of the order of 0.1 s.
INIT_FIR_TAU_S = 0.1

#: Names of the learnable physical parameters of eq. (5), in a fixed order.
PHYSICAL_NAMES: tuple[str, ...] = ("m", "c_v", "k_d", "c_r", "I_wf", "I_wr")

#: SI unit of every physical parameter (``mu_lim`` only in ``msnn-fl``).
PHYSICAL_UNITS: dict[str, str] = {
    "m": "kg",
    "c_v": "N s/m",
    "k_d": "kg/m",
    "c_r": "-",
    "I_wf": "kg m^2",
    "I_wr": "kg m^2",
    "mu_lim": "-",
}


def _meta(unit: str, symbol: str, source: str) -> dict[str, str]:
    return {"unit": unit, "symbol": symbol, "source": source}


@dataclass(frozen=True)
class VehicleNominal:
    """Nominal values that initialise the model-based part of the MS-NN.

    The defaults describe a generic C-segment rear-wheel-drive electric car;
    pass the simulated vehicle's own values when they are known. Each field's
    ``metadata`` holds its unit, the paper's symbol and where the default
    comes from. Wheel radii are constants of eq. (5), not learned.
    """

    m: float = field(
        default=1800.0,
        metadata=_meta(
            "kg",
            "m",
            "C-segment BEV with driver: VW ID.3 Pro curb mass 1794-1934 kg (Volkswagen data)",
        ),
    )
    c_v: float = field(
        default=5.0,
        metadata=_meta(
            "N s/m",
            "c_v",
            "small positive placeholder for the speed-proportional resistance; it is one "
            "to two orders of magnitude below the aerodynamic drag at highway speed "
            "(Gillespie, Fundamentals of Vehicle Dynamics, 1992, ch. 4)",
        ),
    )
    k_d: float = field(
        default=0.38,
        metadata=_meta(
            "kg/m",
            "k_d",
            "0.5*rho*Cd*A with rho = 1.2 kg/m^3 (air at 20 C) and Cd*A = 0.267*2.36 m^2 "
            "(VW ID.3, Volkswagen data)",
        ),
    )
    c_r: float = field(
        default=0.011,
        metadata=_meta(
            "-",
            "c_r",
            "passenger-car tyre on asphalt, 0.010-0.015 (Gillespie 1992, sec. 4.2; "
            "Wong, Theory of Ground Vehicles, 4th ed., table 1.1)",
        ),
    )
    I_wf: float = field(
        default=1.0,
        metadata=_meta(
            "kg m^2",
            "I_wf",
            "one front wheel and tyre, 16-17 inch passenger-car assembly, typically 0.8-1.2 kg m^2",
        ),
    )
    I_wr: float = field(
        default=2.0,
        metadata=_meta(
            "kg m^2",
            "I_wr",
            "one rear wheel and tyre (1.0) plus half the motor rotor inertia reflected "
            "through the reduction, about 0.03 kg m^2 * 9^2 / 2",
        ),
    )
    r_f: float = field(
        default=0.33,
        metadata=_meta(
            "m",
            "r_f",
            "215/55 R17 tyre: 17*25.4/2 + 0.55*215 mm = 334 mm unloaded (ISO 4000-1 size code)",
        ),
    )
    r_r: float = field(default=0.33, metadata=_meta("m", "r_r", "same tyre size front and rear"))
    brake_gain_front: float = field(
        default=4900.0,
        metadata=_meta(
            "N m",
            "-",
            "front-axle brake torque at full pedal: 1.2 g for 1800 kg at r = 0.33 m with a "
            "70/30 front/rear balance (typical bias, Limpert, Brake Design and Safety, 3rd ed.)",
        ),
    )
    brake_gain_rear: float = field(
        default=2100.0,
        metadata=_meta("N m", "-", "rear-axle share (30 %) of the same full-pedal torque"),
    )
    drive_gain: float = field(
        default=9.0,
        metadata=_meta(
            "-",
            "-",
            "wheel torque per motor torque: single-speed BEV reductions are 9-11.5:1 "
            "(Tesla Model 3 9.03, VW ID.3 11.5)",
        ),
    )

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], source: str = "nominal") -> VehicleNominal:
        """Build from a mapping; unknown keys and non-positive values are errors."""
        if not isinstance(data, Mapping):
            raise FrabsError(f"{source}: expected an object of nominal vehicle values")
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise FrabsError(
                    f"{source}: unknown nominal value '{key}' (known: {', '.join(sorted(known))})"
                )
        values = {}
        for key, value in data.items():
            values[key] = _positive(value, f"{source}: '{key}'")
        return cls(**values)

    def to_dict(self) -> dict[str, float]:
        """The values as a plain dict (JSON-ready)."""
        return {k: float(v) for k, v in asdict(self).items()}

    @staticmethod
    def units() -> dict[str, str]:
        """Unit of every field."""
        return {f.name: f.metadata["unit"] for f in fields(VehicleNominal)}


@dataclass(frozen=True)
class Hyper:
    """Hyperparameters of an architecture (Table 1 of the paper for the defaults).

    Attributes
    ----------
    Ts : float
        Sampling time of the input windows [s].
    n : int
        Length of the input windows [samples].
    N : int
        Number of neuro-fuzzy local models for the brake pedal (``msnn*``).
    M : int
        Number of neuro-fuzzy local models for the motor torque (``msnn*``).
    w : int
        Neurons of the data-driven layers F1 and F3 (``msnn*``).
    brake_centers, torque_centers : tuple of float or None
        Centers of the triangular memberships on the normalised input
        (``p_b / brake_scale`` and ``T_e / torque_scale``), strictly
        increasing; ``None`` means ``N`` (``M``) evenly spaced centers on [0, 1].
    fl_sharpness : float
        Exponent ``p`` of the smooth friction limit (``msnn-fl`` only).
    width : int
        Neurons of the hidden layer of ``gpnn`` (n_n = 10 in Sec. VI-D).
    """

    Ts: float = 0.05
    n: int = 10
    N: int = 4
    M: int = 3
    w: int = 5
    brake_centers: tuple[float, ...] | None = None
    torque_centers: tuple[float, ...] | None = None
    fl_sharpness: float = 8.0
    width: int = 10

    def __post_init__(self) -> None:
        _positive(self.Ts, "hyperparameter Ts")
        if not (1e-4 <= float(self.Ts) <= 10.0):
            raise FrabsError(f"hyperparameter Ts = {self.Ts:g} s outside [1e-4, 10] s")
        for name, low, high in (
            ("n", 1, 1000),
            ("N", 1, 50),
            ("M", 1, 50),
            ("w", 1, 1000),
            ("width", 1, 10000),
        ):
            _int_in(getattr(self, name), low, high, f"hyperparameter {name}")
        _positive(self.fl_sharpness, "hyperparameter fl_sharpness")
        if not (1.0 <= float(self.fl_sharpness) <= 64.0):
            raise FrabsError(f"hyperparameter fl_sharpness = {self.fl_sharpness:g} outside [1, 64]")
        for name, count in (("brake_centers", self.N), ("torque_centers", self.M)):
            centers = getattr(self, name)
            if centers is not None:
                _check_centers(centers, count, f"hyperparameter {name}")

    @property
    def brake_centers_resolved(self) -> tuple[float, ...]:
        """Brake membership centers (explicit, or ``N`` evenly spaced on [0, 1])."""
        return _centers(self.brake_centers, self.N)

    @property
    def torque_centers_resolved(self) -> tuple[float, ...]:
        """Torque membership centers (explicit, or ``M`` evenly spaced on [0, 1])."""
        return _centers(self.torque_centers, self.M)

    def for_arch(self, arch: str) -> dict[str, Any]:
        """The hyperparameters that ``arch`` uses, with centers resolved (JSON-ready)."""
        out: dict[str, Any] = {"Ts": float(self.Ts), "n": int(self.n)}
        if arch in PHYSICAL_ARCHITECTURES:
            out.update(
                N=int(self.N),
                M=int(self.M),
                w=int(self.w),
                brake_centers=list(self.brake_centers_resolved),
                torque_centers=list(self.torque_centers_resolved),
            )
            if arch == "msnn-fl":
                out["fl_sharpness"] = float(self.fl_sharpness)
        elif arch == "gpnn":
            out["width"] = int(self.width)
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], source: str = "hyperparameters") -> Hyper:
        """Build from a mapping (for example the ``hyper`` block of a saved config)."""
        if not isinstance(data, Mapping):
            raise FrabsError(f"{source}: expected an object")
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise FrabsError(f"{source}: unknown hyperparameter '{key}'")
        values = dict(data)
        for key in ("brake_centers", "torque_centers"):
            if values.get(key) is not None:
                if not isinstance(values[key], (list, tuple)):
                    raise FrabsError(f"{source}: '{key}' must be a list of numbers")
                values[key] = tuple(_number(c, f"{source}: '{key}'") for c in values[key])
        for key in ("n", "N", "M", "w", "width"):
            if key in values:
                values[key] = _int_in(values[key], -(10**9), 10**9, f"{source}: '{key}'")
        for key in ("Ts", "fl_sharpness"):
            if key in values:
                values[key] = _number(values[key], f"{source}: '{key}'")
        return cls(**values)


def _centers(centers: tuple[float, ...] | None, count: int) -> tuple[float, ...]:
    if centers is not None:
        return tuple(float(c) for c in centers)
    if count == 1:
        return (0.0,)
    return tuple(float(c) for c in np.linspace(0.0, 1.0, count))


def _check_centers(centers: Any, count: int, what: str) -> None:
    values = [_number(c, what) for c in centers]
    if len(values) != count:
        raise FrabsError(f"{what}: {len(values)} centers given for {count} local models")
    if any(b <= a for a, b in zip(values, values[1:], strict=False)):
        raise FrabsError(f"{what}: centers must be strictly increasing, got {values}")
    if values[0] < 0.0 or values[-1] > 1.5:
        raise FrabsError(f"{what}: centers must lie in [0, 1.5] (normalised input), got {values}")


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise FrabsError(f"{what} must be a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise FrabsError(f"{what} must be finite, got {value!r}")
    return out


def _positive(value: Any, what: str) -> float:
    out = _number(value, what)
    if out <= 0.0:
        raise FrabsError(f"{what} must be positive, got {out:g}")
    return out


def _int_in(value: Any, low: int, high: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise FrabsError(f"{what} must be an integer, got {value!r}")
    if not (low <= int(value) <= high):
        raise FrabsError(f"{what} = {value} outside [{low}, {high}]")
    return int(value)


def check_road(name: Any, mu: Any, what: str = "road label") -> tuple[str, float]:
    """Validate a road label (a short name and a friction coefficient in range)."""
    if not isinstance(name, str) or not name.strip() or len(name) > 64 or "\n" in name:
        raise FrabsError(f"{what}: name must be a short non-empty string, got {name!r}")
    value = _number(mu, f"{what}: mu")
    if not (MU_MIN <= value <= MU_MAX):
        raise FrabsError(f"{what}: mu {value:g} outside [{MU_MIN:g}, {MU_MAX:g}]")
    return name, value


#: Keys of the ``normalisation`` block of a saved config.
NORMALISATION_KEYS: tuple[str, ...] = ("brake_scale", "torque_scale", "speed_scale")

#: Keys of the ``constants`` block (fixed, not learned, quantities of eq. 5).
CONSTANT_KEYS: tuple[str, ...] = ("r_f", "r_r", "g")

#: Keys of a saved configuration (:meth:`ModelConfig.to_dict`, the config part of model.json).
CONFIG_KEYS: tuple[str, ...] = (
    "arch",
    "Ts",
    "n",
    "hyper",
    "normalisation",
    "constants",
    "nominal",
    "road",
    "training",
)


@dataclass(frozen=True)
class ModelConfig:
    """Everything but the weights that a trained network needs to run.

    Attributes
    ----------
    arch : str
        One of :data:`ARCHITECTURES`.
    hyper : Hyper
        Hyperparameters (``Ts``, ``n`` and the architecture's own).
    brake_scale : float
        Full-scale brake pedal [-] (1: the pedal already spans [0, 1], Fig. 3).
    torque_scale : float
        Maximum motor torque of the training data [N m]; the torque inputs are
        divided by it (Fig. 3).
    speed_scale : float
        Maximum speed of the training data [m/s] (benchmarks' speed input).
    r_f, r_r : float
        Wheel radii of eq. (5) [m] (constants).
    g : float
        Gravitational acceleration [m/s^2].
    nominal : VehicleNominal
        Initial physical values the network was trained from.
    road_name : str or None
        Label of the road the network was trained on (``dry``, ``mu0.6``...).
    road_mu : float or None
        Friction coefficient of that road [-].
    training : dict
        Provenance and scores of the training run (informative).
    """

    arch: str
    hyper: Hyper
    brake_scale: float
    torque_scale: float
    speed_scale: float
    r_f: float
    r_r: float
    g: float
    nominal: VehicleNominal
    road_name: str | None = None
    road_mu: float | None = None
    training: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if self.arch not in ARCHITECTURES:
            raise FrabsError(f"unknown architecture '{self.arch}' (use {', '.join(ARCHITECTURES)})")
        # canonical hyperparameters: only the architecture's own, membership centers explicit
        object.__setattr__(self, "hyper", Hyper.from_mapping(self.hyper.for_arch(self.arch)))
        for name in NORMALISATION_KEYS + CONSTANT_KEYS:
            _positive(getattr(self, name), name)
        if (self.road_name is None) != (self.road_mu is None):
            raise FrabsError("road label needs both a name and a friction coefficient")
        if self.road_name is not None:
            check_road(self.road_name, self.road_mu)

    @property
    def Ts(self) -> float:
        """Sampling time of the input windows [s]."""
        return float(self.hyper.Ts)

    @property
    def n(self) -> int:
        """Window length [samples]."""
        return int(self.hyper.n)

    @property
    def rate_hz(self) -> float:
        """Sample rate the network expects [Hz]."""
        return 1.0 / self.Ts

    @property
    def normalisation(self) -> dict[str, float]:
        """Input scales."""
        return {k: float(getattr(self, k)) for k in NORMALISATION_KEYS}

    @property
    def constants(self) -> dict[str, float]:
        """Fixed quantities of eq. (5)."""
        return {k: float(getattr(self, k)) for k in CONSTANT_KEYS}

    @property
    def road(self) -> dict[str, Any] | None:
        """``{"name", "mu"}`` or None."""
        if self.road_name is None:
            return None
        return {"name": self.road_name, "mu": float(self.road_mu)}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the configuration part of ``model.json``, keys :data:`CONFIG_KEYS`)."""
        hyper = self.hyper.for_arch(self.arch)
        return {
            "arch": self.arch,
            "Ts": hyper.pop("Ts"),
            "n": hyper.pop("n"),
            "hyper": hyper,
            "normalisation": self.normalisation,
            "constants": self.constants,
            "nominal": self.nominal.to_dict(),
            "road": self.road,
            "training": dict(self.training),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "config") -> ModelConfig:
        """Validate and build from :meth:`to_dict` output; one-line errors name the key."""
        if not isinstance(data, Mapping):
            raise FrabsError(f"{source}: expected a JSON object")
        _exact_keys(data, set(CONFIG_KEYS), source)
        arch = data["arch"]
        if arch not in ARCHITECTURES:
            raise FrabsError(f"{source}: unknown architecture {arch!r}")
        hyper_block = data["hyper"]
        if not isinstance(hyper_block, Mapping):
            raise FrabsError(f"{source}: 'hyper' must be an object")
        allowed = set(Hyper().for_arch(arch)) - {"Ts", "n"}
        _exact_keys(hyper_block, allowed, f"{source}: hyper")
        hyper = Hyper.from_mapping(
            {"Ts": data["Ts"], "n": data["n"], **hyper_block}, f"{source}: hyper"
        )
        norm = data["normalisation"]
        consts = data["constants"]
        for block, keys, name in (
            (norm, NORMALISATION_KEYS, "normalisation"),
            (consts, CONSTANT_KEYS, "constants"),
        ):
            if not isinstance(block, Mapping):
                raise FrabsError(f"{source}: '{name}' must be an object")
            _exact_keys(block, set(keys), f"{source}: {name}")
            for key in keys:
                _positive(block[key], f"{source}: {name}.{key}")
        road = data["road"]
        road_name = road_mu = None
        if road is not None:
            if not isinstance(road, Mapping):
                raise FrabsError(f"{source}: 'road' must be an object or null")
            _exact_keys(road, {"name", "mu"}, f"{source}: road")
            road_name, road_mu = check_road(road["name"], road["mu"], f"{source}: road")
        training = data["training"]
        if not isinstance(training, Mapping):
            raise FrabsError(f"{source}: 'training' must be an object")
        return cls(
            arch=arch,
            hyper=hyper,
            nominal=VehicleNominal.from_mapping(data["nominal"], f"{source}: nominal"),
            road_name=road_name,
            road_mu=road_mu,
            training=dict(training),
            **{k: float(norm[k]) for k in NORMALISATION_KEYS},
            **{k: float(consts[k]) for k in CONSTANT_KEYS},
        )


def _exact_keys(block: Mapping[str, Any], expected: set[str], source: str) -> None:
    keys = set(block)
    unknown = sorted(keys - expected)
    if unknown:
        raise FrabsError(f"{source}: unknown key '{unknown[0]}'")
    missing = sorted(expected - keys)
    if missing:
        raise FrabsError(f"{source}: missing key '{missing[0]}'")
