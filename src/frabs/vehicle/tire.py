"""The Magic Formula tire model (Pacejka '96 family, MF-Tyre 5.x equations).

Longitudinal and lateral force in pure and combined slip, with load
dependence, camber terms and the friction scaling factors, transcribed from
H. B. Pacejka, *Tire and Vehicle Dynamics*, 3rd ed. (2012), Sec. 4.3.2,
eqs. (4.E1)-(4.E67). Turn slip and inflation pressure are not modelled
(their factors zeta_i = 1, dp_i = 0); with zero camber the equations are
those of MF-Tyre 5.2 (PAC2002).

Sign convention: ISO, as the coefficient set of Table A3.1. The slip
``kappa`` is positive in traction; ``tan_alpha`` is tan(alpha) =
V_cy / |V_cx| (the contact point sliding to the left gives a positive slip
angle and, with this set, a negative lateral force). A tire on the left side
of the car is the mirror image of the measured one (``mirror=True``): the
lateral offsets (conicity, ply-steer) then cancel between left and right.

The road friction scale ``mu`` multiplies lambda_mux and lambda_muy
(eqs. 4.E7-4.E8, with A_mu = 10 for the offsets).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numba as nb
import numpy as np

from frabs.errors import FrabsError
from frabs.vehicle.tire_data import PACEJKA_TABLE_A3_1

#: Index of each Magic Formula coefficient in the array the kernels receive.
MF = IntEnum("MF", [(name, i) for i, name in enumerate(PACEJKA_TABLE_A3_1)])

_EPS = 1e-6  # epsilon_x, epsilon_y, epsilon_K of eqs. (4.E16), (4.E26), (4.E27)
_A_MU = 10.0  # A_mu of eq. (4.E8)


def coefficient_array(coefficients: dict[str, float] | None = None) -> np.ndarray:
    """The coefficient set as a float array indexed by :data:`MF`; checks the keys."""
    coefficients = PACEJKA_TABLE_A3_1 if coefficients is None else coefficients
    names = set(MF.__members__)
    unknown = sorted(set(coefficients) - names)
    missing = sorted(names - set(coefficients))
    if unknown:
        raise FrabsError(f"unknown tire coefficient '{unknown[0]}'")
    if missing:
        raise FrabsError(f"missing tire coefficient '{missing[0]}'")
    return np.array([float(coefficients[name]) for name in MF.__members__], dtype=np.float64)


@nb.njit(cache=True, inline="always")
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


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


@nb.njit(cache=True)
def slip_stiffness(fz, c):
    """Longitudinal slip stiffness K_xkappa [N] (eq. 4.E15) and cornering stiffness
    K_yalpha [N/rad] at zero camber (eq. 4.E25), at vertical load ``fz`` [N]."""
    fz = max(fz, 0.0)
    fz0 = c[MF.FZ0] * c[MF.LFZ0]
    dfz = (fz - fz0) / fz0
    kxk = fz * (c[MF.PKX1] + c[MF.PKX2] * dfz) * math.exp(c[MF.PKX3] * dfz) * c[MF.LKX]
    kya = c[MF.PKY1] * fz0 * _sin_n_atan(c[MF.PKY4], fz / (c[MF.PKY2] * fz0)) * c[MF.LKY]
    return kxk, kya


@nb.njit(cache=True)
def peak_forces(fz, mu, c):
    """Peak longitudinal and lateral force magnitudes D_x, |D_y| [N] at zero camber
    (eqs. 4.E12-4.E13, 4.E22-4.E23)."""
    fz = max(fz, 0.0)
    fz0 = c[MF.FZ0] * c[MF.LFZ0]
    dfz = (fz - fz0) / fz0
    dx = (c[MF.PDX1] + c[MF.PDX2] * dfz) * c[MF.LMUX] * mu * fz
    dy = (c[MF.PDY1] + c[MF.PDY2] * dfz) * c[MF.LMUY] * mu * fz
    return abs(dx), abs(dy)


@nb.njit(cache=True, inline="always")
def mf_forces(kappa, tan_alpha, gamma, fz, mu, c, mirror):
    """Tire forces in combined slip.

    Parameters
    ----------
    kappa : float
        Longitudinal slip [-], positive in traction.
    tan_alpha : float
        tan of the slip angle [-], ISO sign.
    gamma : float
        Camber angle [rad].
    fz : float
        Vertical load [N]; negative values (wheel lift) count as zero.
    mu : float
        Road friction scale [-], multiplies lambda_mux and lambda_muy.
    c : ndarray
        Coefficients indexed by :data:`MF`.
    mirror : bool
        Evaluate the mirror-image tire (left side of the car).

    Returns
    -------
    fx, fy : float
        Longitudinal and lateral force in the wheel frame [N] (eqs. 4.E50, 4.E58).
    kxk, kya : float
        Longitudinal slip stiffness [N] and cornering stiffness [N/rad] at this load.
    """
    if fz <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    sgn = -1.0 if mirror else 1.0
    a = sgn * tan_alpha  # alpha* of eq. (4.E3) for the measured tire
    gs = sgn * math.sin(gamma)  # gamma* of eq. (4.E4)
    fz0 = c[MF.FZ0] * c[MF.LFZ0]  # (4.E1)
    dfz = (fz - fz0) / fz0  # (4.E2)
    lmux = c[MF.LMUX] * mu  # (4.E7) with lambda_muV = 0
    lmuy = c[MF.LMUY] * mu
    lmux_p = _A_MU * lmux / (1.0 + (_A_MU - 1.0) * lmux)  # (4.E8)
    lmuy_p = _A_MU * lmuy / (1.0 + (_A_MU - 1.0) * lmuy)

    # ---- longitudinal, pure slip (4.E9)-(4.E18)
    shx = (c[MF.PHX1] + c[MF.PHX2] * dfz) * c[MF.LHX]
    kx = kappa + shx
    cx = c[MF.PCX1] * c[MF.LCX]
    mux = (c[MF.PDX1] + c[MF.PDX2] * dfz) * (1.0 - c[MF.PDX3] * gs * gs) * lmux
    dx = mux * fz
    ex = (
        (c[MF.PEX1] + c[MF.PEX2] * dfz + c[MF.PEX3] * dfz * dfz)
        * (1.0 - c[MF.PEX4] * _sign(kx))
        * c[MF.LEX]
    )
    ex = min(ex, 1.0)
    kxk = fz * (c[MF.PKX1] + c[MF.PKX2] * dfz) * math.exp(c[MF.PKX3] * dfz) * c[MF.LKX]
    bx = kxk / (cx * dx + _EPS)
    svx = fz * (c[MF.PVX1] + c[MF.PVX2] * dfz) * c[MF.LVX] * lmux_p
    fx0 = _mf_sin(bx, cx, dx, ex, kx) + svx

    # ---- lateral, pure slip (4.E19)-(4.E30)
    cy = c[MF.PCY1] * c[MF.LCY]
    muy = (c[MF.PDY1] + c[MF.PDY2] * dfz) * (1.0 - c[MF.PDY3] * gs * gs) * lmuy
    dy = muy * fz
    kya = (
        c[MF.PKY1]
        * fz0
        * (1.0 - c[MF.PKY3] * abs(gs))
        * _sin_n_atan(c[MF.PKY4], fz / ((c[MF.PKY2] + c[MF.PKY5] * gs * gs) * fz0))
        * c[MF.LKY]
    )
    by = kya / (cy * dy + _EPS)
    svyg = fz * (c[MF.PVY3] + c[MF.PVY4] * dfz) * gs * c[MF.LKYC] * lmuy_p
    kyg0 = fz * (c[MF.PKY6] + c[MF.PKY7] * dfz) * c[MF.LKYC]
    shy = (c[MF.PHY1] + c[MF.PHY2] * dfz) * c[MF.LHY] + (kyg0 * gs - svyg) / (kya + _EPS)
    ay = a + shy
    ey = (
        (c[MF.PEY1] + c[MF.PEY2] * dfz)
        * (1.0 + c[MF.PEY5] * gs * gs - (c[MF.PEY3] + c[MF.PEY4] * gs) * _sign(ay))
        * c[MF.LEY]
    )
    ey = min(ey, 1.0)
    svy = fz * (c[MF.PVY1] + c[MF.PVY2] * dfz) * c[MF.LVY] * lmuy_p + svyg
    fy0 = _mf_sin(by, cy, dy, ey, ay) + svy

    # ---- longitudinal, combined slip (4.E50)-(4.E57); cos(atan(x)) = 1/sqrt(1+x^2)
    if a == 0.0:
        fx = fx0  # G_xa = 1 identically at zero slip angle (eq. 4.E51 over 4.E52)
    else:
        rbx2k = c[MF.RBX2] * kappa
        bxa = (c[MF.RBX1] + c[MF.RBX3] * gs * gs) / math.sqrt(1.0 + rbx2k * rbx2k) * c[MF.LXAL]
        cxa = c[MF.RCX1]
        exa = min(c[MF.REX1] + c[MF.REX2] * dfz, 1.0)
        shxa = c[MF.RHX1]
        gxa = _mf_cos(bxa, cxa, exa, a + shxa) / _mf_cos(bxa, cxa, exa, shxa)
        fx = gxa * fx0

    # ---- lateral, combined slip (4.E58)-(4.E67)
    rby2a = c[MF.RBY2] * (a - c[MF.RBY3])
    byk = (c[MF.RBY1] + c[MF.RBY4] * gs * gs) / math.sqrt(1.0 + rby2a * rby2a) * c[MF.LYKA]
    cyk = c[MF.RCY1]
    eyk = min(c[MF.REY1] + c[MF.REY2] * dfz, 1.0)
    shyk = c[MF.RHY1] + c[MF.RHY2] * dfz
    if kappa == 0.0:
        gyk = 1.0  # identically at zero longitudinal slip (eq. 4.E59 over 4.E60)
    else:
        gyk = _mf_cos(byk, cyk, eyk, kappa + shyk) / _mf_cos(byk, cyk, eyk, shyk)
    rvy4a = c[MF.RVY4] * a
    dvyk = (
        muy
        * fz
        * (c[MF.RVY1] + c[MF.RVY2] * dfz + c[MF.RVY3] * gs)
        / math.sqrt(1.0 + rvy4a * rvy4a)
    )
    svyk = dvyk * math.sin(c[MF.RVY5] * math.atan(c[MF.RVY6] * kappa)) * c[MF.LVYKA]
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


class Tire:
    """The Magic Formula tire as a small Python object over the compiled kernel.

    Parameters
    ----------
    coefficients
        Name -> value; default Pacejka's Table A3.1 set.
    """

    def __init__(self, coefficients: dict[str, float] | None = None) -> None:
        self.coefficients = coefficient_array(coefficients)

    @property
    def nominal_load(self) -> float:
        """Nominal load F_z0 [N]."""
        return float(self.coefficients[MF.FZ0])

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
        fx, _ = self.forces(-slip, 0.0, fz, mu)
        return slip, np.abs(fx) / fz

    def braking_characteristics(self, mu=1.0, fz=None) -> dict[str, float]:
        """``mu_peak``, ``slip_peak`` and ``mu_slide`` (locked wheel) of the braking side."""
        slip, friction = self.longitudinal_curve(mu, fz, points=20001)
        k = int(np.argmax(friction))
        return {
            "mu_peak": float(friction[k]),
            "slip_peak": float(slip[k]),
            "mu_slide": float(friction[-1]),
        }
