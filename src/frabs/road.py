"""Named road surfaces, and friction and slope along the road.

A road surface is a friction scale ``mu`` that multiplies the tire's peak
friction through the Magic Formula scaling factors (lambda_mux, lambda_muy).
The four named surfaces are the paper's (Sec. IV-B.1; the authors' plots label
them 1.0, 0.75, 0.5 and 0.25).
"""

from __future__ import annotations

from dataclasses import dataclass

from frabs.errors import FrabsError

#: Friction scale of the paper's four road conditions, driest first.
SURFACES: dict[str, float] = {"dry": 1.0, "wet": 0.75, "snow": 0.5, "ice": 0.25}

#: Allowed friction scale range; outside it the tire model is not meaningful.
MU_MIN, MU_MAX = 0.05, 1.2


@dataclass(frozen=True)
class Surface:
    """A road condition: a name and its friction scale [-]."""

    name: str
    mu: float


def check_mu(mu: float, what: str = "friction") -> float:
    """Return ``mu`` as float if it lies in [MU_MIN, MU_MAX], else raise."""
    try:
        value = float(mu)
    except (TypeError, ValueError):
        raise FrabsError(f"{what} must be a number, got {mu!r}") from None
    if not (MU_MIN <= value <= MU_MAX):
        raise FrabsError(f"{what} {value:g} outside [{MU_MIN:g}, {MU_MAX:g}]")
    return value


def parse_surface(text: str | float) -> Surface:
    """A named surface (``dry``, ``wet``, ``snow``, ``ice``) or a friction value like ``0.6``."""
    if isinstance(text, str):
        key = text.strip().lower()
        if key in SURFACES:
            return Surface(key, SURFACES[key])
        try:
            value = float(key)
        except ValueError:
            names = ", ".join(SURFACES)
            raise FrabsError(f"unknown road '{text}': use {names} or a friction value") from None
    else:
        value = float(text)
    value = check_mu(value, "road friction")
    return Surface(f"mu{value:g}", value)


def nearest_surface(mu: float) -> str:
    """Name of the named surface whose friction is nearest to ``mu``."""
    return min(SURFACES, key=lambda name: abs(SURFACES[name] - mu))
