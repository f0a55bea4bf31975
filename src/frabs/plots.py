"""Figures (matplotlib, headless). Each function returns the figure and can save it."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

ROAD_COLOURS = {"dry": "#1f77b4", "wet": "#ff7f0e", "snow": "#2ca02c", "ice": "#d62728"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: str | Path, formats: tuple[str, ...] = ("png",)) -> list[Path]:
    """Save ``fig`` as ``path`` with each extension in ``formats``; returns the files."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for fmt in formats:
        target = path.with_suffix("." + fmt)
        # no creation date in SVG metadata, so the same figure gives the same file
        metadata = {"Date": None} if fmt == "svg" else None
        fig.savefig(target, dpi=120, bbox_inches="tight", metadata=metadata)
        out.append(target)
    return out


def training_drives(logs: Mapping[str, pd.DataFrame], split_s: float = 300.0):
    """Fig. 4a: speed and pedal (throttle > 0, brake < 0) of the training drive per road."""
    plt = _pyplot()
    fig, (ax_v, ax_p) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    for road, tel in logs.items():
        colour = ROAD_COLOURS.get(road)
        ax_v.plot(tel.time, tel.vx, lw=0.9, color=colour, label=road)
        ax_p.plot(tel.time, tel.gas_pedal - tel.brake_pedal, lw=0.6, color=colour, label=road)
    for ax in (ax_v, ax_p):
        ax.axvline(split_s, ls="--", color="k", lw=0.8)
        ax.grid(alpha=0.3)
    ax_v.set_ylabel("speed v_x [m/s]")
    ax_p.set_ylabel("pedal p [-]")
    ax_p.set_xlabel("time [s]")
    ax_v.legend(ncol=4, loc="upper left")
    ax_v.set_title("Training drives: PID speed tracking, then direct pedal (after the dashed line)")
    fig.tight_layout()
    return fig


def manifolds(vehicle=None):
    """Fig. 6b: the equilibrium manifold Psi(lambda) of the front corner on the four roads."""
    from frabs.abs.manifold import axle_manifolds
    from frabs.road import SURFACES

    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for road, mu in SURFACES.items():
        for ax, m in zip(axes, axle_manifolds(mu, vehicle), strict=True):
            ax.plot(m.slip, m.torque, color=ROAD_COLOURS[road], label=f"{road} (mu {mu:g})")
            ax.plot(m.slip_at_peak, m.peak_torque, "o", color=ROAD_COLOURS[road], ms=4)
    for ax, axle in zip(axes, ("front", "rear"), strict=True):
        ax.set_xlabel("braking slip lambda [-]")
        ax.set_title(f"{axle} corner, load of a full stop")
        ax.grid(alpha=0.3)
        ax.set_xlim(0, 1)
    axes[0].set_ylabel("equilibrium brake torque Psi [N m]")
    axes[0].legend()
    fig.tight_layout()
    return fig
