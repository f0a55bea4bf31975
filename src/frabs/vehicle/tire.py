"""The Magic Formula tire model: MF 6.1/6.2 and MF 5.2 (PAC2002) force equations.

Longitudinal and lateral force in pure and combined slip, with load and
inflation-pressure dependence, camber terms and the scaling factors,
transcribed from H. B. Pacejka, *Tire and Vehicle Dynamics*, 3rd ed. (2012),
Sec. 4.3.2, eqs. (4.E1)-(4.E67) (the force equations of MF-Tyre 6.1; the
pressure terms of I. J. M. Besselink, A. J. C. Schmeitz & H. B. Pacejka,
"An improved Magic Formula/Swift tyre model that can handle inflation pressure
changes", Vehicle System Dynamics 48 sup. 1, 2010). Turn slip is not modelled
(its factors zeta_i = 1). MF 6.2 evaluates its forces with the same equations
(as the MFeval implementation of the MF-Tyre manual does).

One kernel serves every tire kind: the row of coefficients carries a
:class:`TireKind` code, and the few terms where MF 5.2 (MF-Tyre 5.2 / MSC
Adams PAC2002) differs are chosen by it at run time, so the compiled
simulation loop compiles once whatever tire it runs:

* the horizontal shift of the lateral force takes MF 5.2's camber term
  p_Hy3 gamma_y instead of MF 6's (K_yg0 gamma - S_Vyg) / K_ya (eq. 4.E27);
* MF 5.2 has no degressive friction scaling: A_mu = 1 makes lambda' = lambda
  in eq. (4.E8);
* camber is scaled by LGAX, LGAY (MF 5.2; 1 in MF 6), and MF 5.2's cornering
  stiffness is eq. (4.E25) with p_Ky4 = 2, p_Ky5 = 0 (``frabs.vehicle.tir``
  writes the row so).

Sign convention: ISO-W (TYDEX W axes), the convention of TIR files and of
Table A3.1. The slip ``kappa`` is positive in traction; ``tan_alpha`` is
tan(alpha) = V_cy / |V_cx| (the contact point sliding to the left gives a
positive slip angle and a negative lateral force); forces act on the tire in
wheel axes x forward, y left. ``docs/conventions.md`` sets this against the
car's axes. The row's SIDE says on which side of a car the tire was measured
(TYRESIDE); a tire on the other side is its mirror image (``mirror=True`` for
the left wheels of a right-side tire): the lateral offsets (conicity,
ply-steer) then cancel between left and right.

The road friction scale ``mu`` multiplies lambda_mux and lambda_muy
(eqs. 4.E7-4.E8), which is how a TIR file's LMUX, LMUY are meant to be used.
A row ends with a road block (:data:`ROAD_AT`): a table of factors on the
longitudinal slip stiffness K_xkappa over ``mu`` (a :class:`frabs.road.RoadModel`;
empty by default, so the road scales the peak alone), applied as a road-dependent
lambda_Kxk.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntEnum

import numba as nb
import numpy as np

from frabs.errors import FrabsError
from frabs.vehicle.tire_data import DEFAULT_TIRE, SOURCE

#: Index of each Magic Formula coefficient in the array the kernels receive.
MagicFormula = IntEnum("MagicFormula", [(name, i) for i, name in enumerate(DEFAULT_TIRE)])
#: Where a row's road block starts: the number of points, their frictions (ascending),
#: then the factors on K_xkappa there (:func:`road_stiffness`).
ROAD_AT = len(MagicFormula)
#: Points a road block holds at most.
ROAD_POINTS = 8
#: Length of a coefficient row: the Magic Formula entries, then the road block.
ROW_LENGTH = ROAD_AT + 1 + 2 * ROAD_POINTS


class TireKind(IntEnum):
    """Equation set of a coefficient row (its ``KIND`` entry)."""

    MF6 = 0  # Pacejka 2012 Sec. 4.3.2: MF-Tyre 6.1 / 6.2 (FITTYP 61, 62), Table A3.1
    MF52 = 1  # MF-Tyre 5.2 / MSC Adams PAC2002 (FITTYP 52)


class Relax(IntEnum):
    """How a row gives the relaxation lengths (its ``RELAX`` entry)."""

    STIFFNESS = 0  # sigma = slip stiffness / carcass stiffness (Pacejka 2012, Sec. 7.2)
    LENGTHS = 1  # MF 5.2's p_Tx, p_Ty relaxation-length equations


_EPS = 1e-6  # epsilon_x, epsilon_y, epsilon_K of eqs. (4.E16), (4.E26), (4.E27)


@dataclass(frozen=True)
class TireSet:
    """A named Magic Formula coefficient row with its source.

    Attributes
    ----------
    name : str
        What it is called (a built-in name or the file it was read from).
    source : str
        Where the coefficients come from.
    coefficients : Mapping[str, float]
        Name -> value for every entry of :data:`MagicFormula`.
    """

    name: str
    source: str
    coefficients: Mapping[str, float]

    @property
    def kind(self) -> TireKind:
        """The equation set of the row."""
        return TireKind(int(self.coefficients["KIND"]))

    @property
    def nominal_load(self) -> float:
        """Nominal load F_z0 [N] (FNOMIN)."""
        return float(self.coefficients["FZ0"])


#: Today's default: Table A3.1 (205/60R15) with the MF 6 equations at its nominal pressure.
DEFAULT_TIRE_SET = TireSet("pacejka-a3.1", SOURCE, DEFAULT_TIRE)


def coefficient_array(coefficients: Mapping[str, float] | TireSet | None = None) -> np.ndarray:
    """The coefficient set as a float array indexed by :data:`MagicFormula` (then an empty
    road block, :data:`ROAD_AT`); checks the keys and values."""
    if coefficients is None:
        coefficients = DEFAULT_TIRE
    elif isinstance(coefficients, TireSet):
        coefficients = coefficients.coefficients
    names = set(MagicFormula.__members__)
    unknown = sorted(set(coefficients) - names)
    missing = sorted(names - set(coefficients))
    if unknown:
        raise FrabsError(f"unknown tire coefficient '{unknown[0]}'")
    if missing:
        raise FrabsError(f"missing tire coefficient '{missing[0]}'")
    row = np.zeros(ROW_LENGTH, dtype=np.float64)
    for name, i in MagicFormula.__members__.items():
        value = coefficients[name]
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
            raise FrabsError(f"tire coefficient '{name}' must be a number, got {value!r}")
        if not math.isfinite(float(value)):
            raise FrabsError(f"tire coefficient '{name}' must be finite, got {value!r}")
        row[i] = float(value)
    if row[MagicFormula.KIND] not in [float(k) for k in TireKind]:
        raise FrabsError(f"tire coefficient 'KIND' must be one of {[int(k) for k in TireKind]}")
    if row[MagicFormula.SIDE] not in (1.0, -1.0):
        raise FrabsError("tire coefficient 'SIDE' must be 1 (right) or -1 (left)")
    if not (row[MagicFormula.FZ0] > 0.0 and row[MagicFormula.LFZ0] > 0.0):
        raise FrabsError("tire coefficients 'FZ0' and 'LFZ0' must be positive")
    return row


def with_road_model(rows: np.ndarray, model) -> np.ndarray:
    """A copy of coefficient rows (one row or a stack) with the road block of ``model`` (a
    :class:`frabs.road.RoadModel` or its name)."""
    from frabs.road import road_model

    model = road_model(model)
    out = np.array(rows, dtype=np.float64, copy=True)
    block = out[..., ROAD_AT:]
    block[...] = 0.0
    pairs = sorted(model.stiffness)  # ascending in mu
    if len(pairs) > ROAD_POINTS:
        raise FrabsError(f"road model {model.name}: at most {ROAD_POINTS} points")
    block[..., 0] = len(pairs)
    for j, (mu, factor) in enumerate(pairs):
        block[..., 1 + j] = mu
        block[..., 1 + ROAD_POINTS + j] = factor
    return out


@nb.njit(cache=True, inline="always")
def road_stiffness(c, mu):
    """The road block's factor on K_xkappa at friction scale ``mu``: linear between its
    points, held beyond them (1 without a block)."""
    n = int(c[ROAD_AT])
    if n == 0:
        return 1.0
    xs = ROAD_AT + 1
    ys = xs + ROAD_POINTS
    if mu <= c[xs]:
        return c[ys]
    for j in range(1, n):
        if mu <= c[xs + j]:
            t = (mu - c[xs + j - 1]) / (c[xs + j] - c[xs + j - 1])
            return c[ys + j - 1] + t * (c[ys + j] - c[ys + j - 1])
    return c[ys + n - 1]


@nb.njit(cache=True, inline="always")
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@nb.njit(cache=True, inline="always")
def _eps_like(x):
    """epsilon with the sign of the quantity it keeps from zero (Pacejka 2012, p. 177; as
    MFeval, whose outputs match TNO's MF-Tyre): C_y D_y < 0 for an ISO-W lateral peak."""
    return _EPS if x >= 0.0 else -_EPS


@nb.njit(cache=True, inline="always")
def _mf_sin(b, c, d, e, x):
    """D sin(C atan(Bx - E (Bx - atan(Bx)))): the Magic Formula curve."""
    bx = b * x
    return d * math.sin(c * math.atan(bx - e * (bx - math.atan(bx))))


@nb.njit(cache=True, inline="always")
def _mf_cos(b, c, e, x):
    """cos(C atan(Bx - E (Bx - atan(Bx)))): the combined-slip weighting function."""
    bx = b * x
    if e == 0.0:  # exact shortcut, saves an atan (E = 0 in Table A3.1)
        return math.cos(c * math.atan(bx))
    return math.cos(c * math.atan(bx - e * (bx - math.atan(bx))))


@nb.njit(cache=True, inline="always")
def _sin_n_atan(n, z):
    """sin(n atan(z)); for n = 2 the exact identity 2z / (1 + z^2) saves two calls."""
    if n == 2.0:
        return 2.0 * z / (1.0 + z * z)
    return math.sin(n * math.atan(z))


@nb.njit(cache=True, inline="always")
def _reference(fz, c):
    """Scaled nominal load F_z0' [N] and normalised load change df_z (eqs. 4.E1-4.E2a)."""
    fz0 = c[MagicFormula.FZ0] * c[MagicFormula.LFZ0]
    return fz0, (fz - fz0) / fz0


@nb.njit(cache=True, inline="always")
def _kxk(fz, dfz, c):
    """Longitudinal slip stiffness K_xkappa [N] (eq. 4.E15, with its pressure factor)."""
    dpi = c[MagicFormula.DPI]
    return (
        fz
        * (c[MagicFormula.PKX1] + c[MagicFormula.PKX2] * dfz)
        * math.exp(c[MagicFormula.PKX3] * dfz)
        * (1.0 + c[MagicFormula.PPX1] * dpi + c[MagicFormula.PPX2] * dpi * dpi)
        * c[MagicFormula.LKX]
    )


@nb.njit(cache=True, inline="always")
def _kya(fz, fz0, gy, c):
    """Cornering stiffness K_yalpha [N/rad] at camber term ``gy`` (eq. 4.E25, pressure)."""
    dpi = c[MagicFormula.DPI]
    return (
        c[MagicFormula.PKY1]
        * fz0
        * (1.0 + c[MagicFormula.PPY1] * dpi)
        * (1.0 - c[MagicFormula.PKY3] * abs(gy))
        * _sin_n_atan(
            c[MagicFormula.PKY4],
            fz
            / (
                (c[MagicFormula.PKY2] + c[MagicFormula.PKY5] * gy * gy)
                * (1.0 + c[MagicFormula.PPY2] * dpi)
                * fz0
            ),
        )
        * c[MagicFormula.LKY]
    )


@nb.njit(cache=True, inline="always")
def slip_stiffness(fz, c):
    """Longitudinal slip stiffness K_xkappa [N] (eq. 4.E15) and cornering stiffness
    K_yalpha [N/rad] at zero camber (eq. 4.E25), at vertical load ``fz`` [N]."""
    fz = max(fz, 0.0)
    fz0, dfz = _reference(fz, c)
    return _kxk(fz, dfz, c), _kya(fz, fz0, 0.0, c)


@nb.njit(cache=True)
def peak_forces(fz, mu, c):
    """Peak longitudinal and lateral force magnitudes D_x, |D_y| [N] at zero camber
    (eqs. 4.E12-4.E13, 4.E22-4.E23, with the pressure factors of MF 6), at load ``fz`` [N]
    and road friction scale ``mu``; the same for every tire kind."""
    fz = max(fz, 0.0)
    fz0, dfz = _reference(fz, c)
    dpi = c[MagicFormula.DPI]
    dx = (
        (c[MagicFormula.PDX1] + c[MagicFormula.PDX2] * dfz)
        * (1.0 + c[MagicFormula.PPX3] * dpi + c[MagicFormula.PPX4] * dpi * dpi)
        * c[MagicFormula.LMUX]
        * mu
        * fz
    )
    dy = (
        (c[MagicFormula.PDY1] + c[MagicFormula.PDY2] * dfz)
        * (1.0 + c[MagicFormula.PPY3] * dpi + c[MagicFormula.PPY4] * dpi * dpi)
        * c[MagicFormula.LMUY]
        * mu
        * fz
    )
    return abs(dx), abs(dy)


@nb.njit(cache=True, inline="always")  # four a step
def relaxation_lengths(fz, kxk, kya, gamma, c, cx_car, cy_car):
    """Relaxation lengths sigma_kappa, sigma_alpha [m] at load ``fz`` [N].

    ``kxk`` [N] and ``kya`` [N/rad, magnitude] are the tire's slip stiffnesses
    there, ``gamma`` [rad] the camber. A row with RELAX = LENGTHS uses MF 5.2's
    equations (MF-Tyre 5.2 manual, as MFeval transcribes them)::

        sigma_kappa = F_z (p_Tx1 + p_Tx2 df_z) exp(-p_Tx3 df_z) LSGKP R_0 / F_z0
        sigma_alpha = p_Ty1 sin(2 atan(F_z / (p_Ty2 F_z0'))) (1 - p_Ky3 |gamma_y|) R_0 LFZ0 LSGAL

    otherwise sigma = slip stiffness / carcass stiffness (Pacejka 2012, Sec. 7.2;
    MF 6.1, Besselink et al. 2010, eq. 19), with the tire file's carcass
    stiffness and its load and pressure terms, or the car's ``cx_car``,
    ``cy_car`` [N/m] when the row has none.
    """
    if int(c[MagicFormula.RELAX]) == Relax.LENGTHS:
        fz = max(fz, 0.0)
        fz0, dfz = _reference(fz, c)
        r0 = c[MagicFormula.R0]
        gy = c[MagicFormula.SIDE] * math.sin(gamma) * c[MagicFormula.LGAY]
        s_k = (
            fz
            * (c[MagicFormula.PTX1] + c[MagicFormula.PTX2] * dfz)
            * math.exp(-c[MagicFormula.PTX3] * dfz)
            * c[MagicFormula.LSGKP]
            * r0
            / c[MagicFormula.FZ0]
        )
        s_a = (
            c[MagicFormula.PTY1]
            * math.sin(2.0 * math.atan(fz / (c[MagicFormula.PTY2] * fz0)))
            * (1.0 - c[MagicFormula.PKY3] * abs(gy))
            * r0
            * c[MagicFormula.LFZ0]
            * c[MagicFormula.LSGAL]
        )
        return s_k, s_a
    cx = cx_car
    cy = cy_car
    if c[MagicFormula.CX] > 0.0 or c[MagicFormula.CY] > 0.0:
        _, dfz = _reference(max(fz, 0.0), c)
        dpi = c[MagicFormula.DPI]
        if c[MagicFormula.CX] > 0.0:
            cx = (
                c[MagicFormula.CX]
                * (1.0 + c[MagicFormula.PCFX1] * dfz + c[MagicFormula.PCFX2] * dfz * dfz)
                * (1.0 + c[MagicFormula.PCFX3] * dpi)
            )
        if c[MagicFormula.CY] > 0.0:
            cy = (
                c[MagicFormula.CY]
                * (1.0 + c[MagicFormula.PCFY1] * dfz + c[MagicFormula.PCFY2] * dfz * dfz)
                * (1.0 + c[MagicFormula.PCFY3] * dpi)
            )
    return kxk / cx, kya / cy


@nb.njit(cache=True, inline="always")
def mf_forces(kappa, tan_alpha, gamma, fz, mu, c, mirror):
    """Tire forces in combined slip.

    Parameters
    ----------
    kappa : float
        Longitudinal slip [-], positive in traction.
    tan_alpha : float
        tan of the slip angle [-], ISO-W sign.
    gamma : float
        Camber angle [rad], positive when the top of the wheel leans outwards
        (the same static camber on both sides of the car).
    fz : float
        Vertical load [N]; negative values (wheel lift) count as zero.
    mu : float
        Road friction scale [-], multiplies lambda_mux and lambda_muy.
    c : ndarray
        Coefficients indexed by :data:`MagicFormula`.
    mirror : bool
        The wheel is on the left side of the car.

    Returns
    -------
    fx, fy : float
        Longitudinal and lateral force in the wheel frame [N] (eqs. 4.E50, 4.E58).
    kxk, kya : float
        Longitudinal slip stiffness [N] and cornering stiffness [N/rad] at this load.
    """
    if fz <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    side = c[MagicFormula.SIDE]  # +1: the coefficients are of a right-side tire
    if side < 0.0:
        mirror = not mirror
    sgn = -1.0 if mirror else 1.0
    a = sgn * tan_alpha  # alpha* of eq. (4.E3) for the measured tire
    # gamma* of eq. (4.E4): a camber leaning outwards is a positive ISO-W inclination on the
    # right side of the car and a negative one on the left, whose mirror image is positive
    gs = side * math.sin(gamma)
    gx = gs * c[MagicFormula.LGAX]  # MF 5.2's camber scalings (1 in MF 6)
    gy = gs * c[MagicFormula.LGAY]
    fz0, dfz = _reference(fz, c)  # (4.E1), (4.E2a)
    dpi = c[MagicFormula.DPI]  # (4.E2b)
    a_mu = c[MagicFormula.A_MU]
    lmux = c[MagicFormula.LMUX] * mu  # (4.E7) with lambda_muV = 0
    lmuy = c[MagicFormula.LMUY] * mu
    lmux_p = a_mu * lmux / (1.0 + (a_mu - 1.0) * lmux)  # (4.E8)
    lmuy_p = a_mu * lmuy / (1.0 + (a_mu - 1.0) * lmuy)

    # ---- longitudinal, pure slip (4.E9)-(4.E18)
    shx = (c[MagicFormula.PHX1] + c[MagicFormula.PHX2] * dfz) * c[MagicFormula.LHX]
    kx = kappa + shx
    cx = c[MagicFormula.PCX1] * c[MagicFormula.LCX]
    mux = (
        (c[MagicFormula.PDX1] + c[MagicFormula.PDX2] * dfz)
        * (1.0 + c[MagicFormula.PPX3] * dpi + c[MagicFormula.PPX4] * dpi * dpi)
        * (1.0 - c[MagicFormula.PDX3] * gx * gx)
        * lmux
    )
    dx = mux * fz
    ex = (
        (c[MagicFormula.PEX1] + c[MagicFormula.PEX2] * dfz + c[MagicFormula.PEX3] * dfz * dfz)
        * (1.0 - c[MagicFormula.PEX4] * _sign(kx))
        * c[MagicFormula.LEX]
    )
    ex = min(ex, 1.0)
    kxk = _kxk(fz, dfz, c)
    if c[ROAD_AT] > 0.0:  # the road's own lambda_Kxk (frabs.road.RoadModel)
        kxk *= road_stiffness(c, mu)
    bx = kxk / (cx * dx + _eps_like(cx * dx))
    svx = fz * (c[MagicFormula.PVX1] + c[MagicFormula.PVX2] * dfz) * c[MagicFormula.LVX] * lmux_p
    fx0 = _mf_sin(bx, cx, dx, ex, kx) + svx

    # ---- lateral, pure slip (4.E19)-(4.E30)
    cy = c[MagicFormula.PCY1] * c[MagicFormula.LCY]
    muy = (
        (c[MagicFormula.PDY1] + c[MagicFormula.PDY2] * dfz)
        * (1.0 + c[MagicFormula.PPY3] * dpi + c[MagicFormula.PPY4] * dpi * dpi)
        * (1.0 - c[MagicFormula.PDY3] * gy * gy)
        * lmuy
    )
    dy = muy * fz
    kya = _kya(fz, fz0, gy, c)
    by = kya / (cy * dy + _eps_like(cy * dy))
    svyg = (
        fz
        * (c[MagicFormula.PVY3] + c[MagicFormula.PVY4] * dfz)
        * gy
        * c[MagicFormula.LKYC]
        * lmuy_p
    )
    if int(c[MagicFormula.KIND]) == TireKind.MF52:
        shy = (c[MagicFormula.PHY1] + c[MagicFormula.PHY2] * dfz) * c[MagicFormula.LHY] + c[
            MagicFormula.PHY3
        ] * gy
    else:
        kyg0 = (
            fz
            * (c[MagicFormula.PKY6] + c[MagicFormula.PKY7] * dfz)
            * (1.0 + c[MagicFormula.PPY5] * dpi)
            * c[MagicFormula.LKYC]
        )
        shy = (c[MagicFormula.PHY1] + c[MagicFormula.PHY2] * dfz) * c[MagicFormula.LHY] + (
            kyg0 * gy - svyg
        ) / (kya + _eps_like(kya))
    ay = a + shy
    ey = (
        (c[MagicFormula.PEY1] + c[MagicFormula.PEY2] * dfz)
        * (
            1.0
            + c[MagicFormula.PEY5] * gy * gy
            - (c[MagicFormula.PEY3] + c[MagicFormula.PEY4] * gy) * _sign(ay)
        )
        * c[MagicFormula.LEY]
    )
    ey = min(ey, 1.0)
    svy = (
        fz * (c[MagicFormula.PVY1] + c[MagicFormula.PVY2] * dfz) * c[MagicFormula.LVY] * lmuy_p
        + svyg
    )
    fy0 = _mf_sin(by, cy, dy, ey, ay) + svy

    # ---- longitudinal, combined slip (4.E50)-(4.E57); cos(atan(x)) = 1/sqrt(1+x^2)
    if a == 0.0:
        fx = fx0  # G_xa = 1 identically at zero slip angle (eq. 4.E51 over 4.E52)
    else:
        rbx2k = c[MagicFormula.RBX2] * kappa
        bxa = (
            (c[MagicFormula.RBX1] + c[MagicFormula.RBX3] * gs * gs)
            / math.sqrt(1.0 + rbx2k * rbx2k)
            * c[MagicFormula.LXAL]
        )
        cxa = c[MagicFormula.RCX1]
        exa = min(c[MagicFormula.REX1] + c[MagicFormula.REX2] * dfz, 1.0)
        shxa = c[MagicFormula.RHX1]
        gxa = _mf_cos(bxa, cxa, exa, a + shxa) / _mf_cos(bxa, cxa, exa, shxa)
        fx = gxa * fx0

    # ---- lateral, combined slip (4.E58)-(4.E67)
    rby2a = c[MagicFormula.RBY2] * (a - c[MagicFormula.RBY3])
    byk = (
        (c[MagicFormula.RBY1] + c[MagicFormula.RBY4] * gs * gs)
        / math.sqrt(1.0 + rby2a * rby2a)
        * c[MagicFormula.LYKA]
    )
    cyk = c[MagicFormula.RCY1]
    eyk = min(c[MagicFormula.REY1] + c[MagicFormula.REY2] * dfz, 1.0)
    shyk = c[MagicFormula.RHY1] + c[MagicFormula.RHY2] * dfz
    if kappa == 0.0:
        gyk = 1.0  # identically at zero longitudinal slip (eq. 4.E59 over 4.E60)
    else:
        gyk = _mf_cos(byk, cyk, eyk, kappa + shyk) / _mf_cos(byk, cyk, eyk, shyk)
    rvy4a = c[MagicFormula.RVY4] * a
    dvyk = (
        muy
        * fz
        * (c[MagicFormula.RVY1] + c[MagicFormula.RVY2] * dfz + c[MagicFormula.RVY3] * gs)
        / math.sqrt(1.0 + rvy4a * rvy4a)
    )
    svyk = (
        dvyk
        * math.sin(c[MagicFormula.RVY5] * math.atan(c[MagicFormula.RVY6] * kappa))
        * c[MagicFormula.LVYKA]
    )
    fy = gyk * fy0 + svyk

    return fx, sgn * fy, kxk, abs(kya)


@nb.njit(cache=True)
def _forces_vec(kappa, tan_alpha, gamma, fz, mu, c, mirror):
    n = kappa.shape[0]
    fx = np.empty(n)
    fy = np.empty(n)
    for i in range(n):
        fx[i], fy[i], _, _ = mf_forces(kappa[i], tan_alpha[i], gamma[i], fz[i], mu[i], c, mirror)
    return fx, fy


#: Slips on the grid (0 to 1) on which :meth:`Tire.braking_characteristics` finds the peak.
PEAK_POINTS = 20001
#: Every how many grid points the peak is looked for first (PEAK_POINTS - 1 divides by it).
PEAK_STRIDE = 50


class Tire:
    """The Magic Formula tire as a small Python object over the compiled kernel.

    Parameters
    ----------
    coefficients
        A :class:`TireSet` or name -> value for every entry of :data:`MagicFormula`;
        default Pacejka's Table A3.1 set.
    road_model
        How the road acts on it besides the friction scale (:data:`frabs.road.ROAD_MODELS`;
        default ``peak``: the peak alone).
    """

    def __init__(
        self, coefficients: Mapping[str, float] | TireSet | None = None, road_model=None
    ) -> None:
        self.coefficients = coefficient_array(coefficients)
        if road_model is not None:
            self.coefficients = with_road_model(self.coefficients, road_model)

    @property
    def nominal_load(self) -> float:
        """Nominal load F_z0 [N]."""
        return float(self.coefficients[MagicFormula.FZ0])

    def forces(self, kappa, tan_alpha=0.0, fz=None, mu=1.0, gamma=0.0, mirror=False):
        """Longitudinal and lateral force [N] (arrays broadcast together)."""
        fz = self.nominal_load if fz is None else fz
        arrays = np.broadcast_arrays(
            *(np.asarray(v, dtype=float) for v in (kappa, tan_alpha, gamma, fz, mu))
        )
        shape = arrays[0].shape
        flat = [np.ascontiguousarray(a).ravel() for a in arrays]
        fx, fy = _forces_vec(*flat, self.coefficients, bool(mirror))
        return fx.reshape(shape), fy.reshape(shape)

    def longitudinal_curve(self, mu=1.0, fz=None, points=2001):
        """Braking side of the pure longitudinal characteristic at load ``fz``.

        Returns slip magnitudes |kappa| in [0, 1] and friction |F_x|/F_z there.
        """
        fz = self.nominal_load if fz is None else float(fz)
        slip = np.linspace(0.0, 1.0, points)
        return slip, self._braking_friction(slip, fz, mu)

    def braking_characteristics(self, mu=1.0, fz=None) -> dict[str, float]:
        """``mu_peak``, ``slip_peak`` and ``mu_slide`` (locked wheel) of the braking side.

        The peak is the largest friction on a grid of :data:`PEAK_POINTS` slips in [0, 1]
        (the first, if several are equal). The curve is evaluated on every
        :data:`PEAK_STRIDE`-th point of the grid first; where those samples rise to one
        peak and fall after it, only the grid points between that peak's two neighbours
        are evaluated next (the same points, so the same values, as the whole grid: the
        peak of a curve with one peak lies between them); otherwise the whole grid.
        """
        fz = self.nominal_load if fz is None else float(fz)
        slip = np.linspace(0.0, 1.0, PEAK_POINTS)
        coarse = self._braking_friction(slip[::PEAK_STRIDE], fz, mu)
        j = int(np.argmax(coarse))
        rises = np.diff(coarse)
        if np.all(rises[:j] >= 0.0) and np.all(rises[j:] <= 0.0):
            lo = max(j - 1, 0) * PEAK_STRIDE
            hi = min(j + 1, coarse.size - 1) * PEAK_STRIDE
        else:
            lo, hi = 0, PEAK_POINTS - 1
        friction = self._braking_friction(slip[lo : hi + 1], fz, mu)
        k = int(np.argmax(friction))
        return {
            "mu_peak": float(friction[k]),
            "slip_peak": float(slip[lo + k]),
            "mu_slide": float(coarse[-1]),  # the grid's last point: slip 1
        }

    def _braking_friction(self, slip: np.ndarray, fz: float, mu: float) -> np.ndarray:
        """|F_x| / F_z at braking slips ``slip`` (magnitudes) and load ``fz`` [N]."""
        fx, _ = self.forces(-slip, 0.0, fz, mu)
        return np.abs(fx) / fz
