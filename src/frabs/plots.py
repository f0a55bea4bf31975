"""Figures (matplotlib, headless). Each function returns the figure and can save it."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from frabs.road import colour, road_classes

#: Colours of the controllers that are not a road class.
MODE_COLOURS = {
    "adaptive": "k",
    "paper": "tab:brown",
    "paper-table2": "tab:pink",
    "paper-onset-oracle": "tab:olive",
    "oracle": "tab:purple",
    "off": "tab:gray",
}
#: Colours of the networks of Table 5 (one each, none a road's).
NET_COLOURS = {
    "msnn": "#2ca02c",
    "msnn-authors": "#17becf",
    "msnn-fl": "#9467bd",
    "msnn18": "#ff7f0e",
    "gpnn": "#1f3a93",
}


def use_agg() -> None:
    """Draw off screen (PNG and SVG files only; no display needed)."""
    import matplotlib

    matplotlib.use("Agg")


def _pyplot():
    use_agg()
    import matplotlib.pyplot as plt

    return plt


def close(fig) -> None:
    """Let pyplot forget ``fig`` (it keeps every figure it made until it is closed)."""
    _pyplot().close(fig)


def save(fig, path: str | Path, formats: tuple[str, ...] = ("png",)) -> list[Path]:
    """Save ``fig`` as ``path`` with each extension in ``formats``, then close it (pyplot
    keeps every figure it made until it is closed); returns the files."""
    import matplotlib

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for fmt in formats:
        target = path.with_suffix("." + fmt)
        # no creation date in SVG metadata and fixed element ids (matplotlib draws them
        # at random unless svg.hashsalt is set), so the same figure gives the same file
        metadata = {"Date": None} if fmt == "svg" else None
        with matplotlib.rc_context({"svg.hashsalt": "frabs"}):
            fig.savefig(target, dpi=120, bbox_inches="tight", metadata=metadata)
        out.append(target)
    close(fig)
    return out


def training_drives(logs: Mapping[str, pd.DataFrame], split_s: float = 300.0):
    """Fig. 4a: speed and pedal (throttle > 0, brake < 0) of the training drive per road."""
    plt = _pyplot()
    fig, (ax_v, ax_p) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    for road, tel in logs.items():
        line = colour(road)
        ax_v.plot(tel.time, tel.vx, lw=0.9, color=line, label=road)
        ax_p.plot(tel.time, tel.gas_pedal - tel.brake_pedal, lw=0.6, color=line, label=road)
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


def manifolds(vehicle=None, tire_set=None):
    """Fig. 6b: the equilibrium manifold Psi(lambda) of the front corner on the four roads
    (``vehicle``, ``tire_set``: the car's; default today's car)."""
    from frabs.abs.manifold import axle_manifolds

    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for road in road_classes():
        for ax, m in zip(axes, axle_manifolds(road.mu, vehicle, tire_set), strict=True):
            ax.plot(m.slip, m.torque, color=road.colour, label=f"{road.name} (mu {road.mu:g})")
            ax.plot(m.slip_at_peak, m.peak_torque, "o", color=road.colour, ms=4)
    for ax, axle in zip(axes, ("front", "rear"), strict=True):
        ax.set_xlabel("braking slip lambda [-]")
        ax.set_title(f"{axle} corner, load of a full stop")
        ax.grid(alpha=0.3)
        ax.set_xlim(0, 1)
    axes[0].set_ylabel("equilibrium brake torque Psi [N m]")
    axes[0].legend()
    fig.tight_layout()
    return fig


def limit_cycle(
    tel: pd.DataFrame,
    manifold,
    beta,
    wheel: str = "fl",
    title: str = "",
    release_speed: float | None = None,
):
    """Fig. 6a: a wheel's (slip, brake torque) path on the equilibrium manifold, with the
    four switching lines of beta (Sigma_1..Sigma_4).

    With ``release_speed`` [m/s], the path below that measured speed (the ABS has let go,
    the driver's full torque stops the wheel) is drawn apart, in grey.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.plot(manifold.slip, manifold.torque, "k", lw=1.5, label="equilibrium manifold Psi")
    braking = tel[f"final_brake_tw_{wheel}"] < 0
    slow = braking & (tel["speed"] < release_speed) if release_speed else braking & False
    for part, style in (
        (braking & ~slow, dict(color="tab:red", lw=0.7, alpha=0.8, label=f"wheel {wheel}")),
        (
            slow,
            dict(
                color="0.55",
                lw=0.7,
                ls="--",
                label=f"below {release_speed:g} m/s: ABS released" if release_speed else "",
            ),
        ),
    ):
        if part.any():
            # a gap (NaN) where the path leaves this part, so no line joins two stretches
            slip = (-tel[f"slip_{wheel}"]).where(part)
            torque = (-tel[f"final_brake_tw_{wheel}"]).where(part)
            ax.plot(slip, torque, **style)
    slip = -tel.loc[braking, f"slip_{wheel}"]
    for value, name in ((beta.t_max, "T_bmax (Sigma_3)"), (beta.t_min, "T_bmin (Sigma_2)")):
        ax.axhline(value, ls="--", lw=0.8, color="tab:blue")
        ax.text(
            0.98,
            value,
            name,
            va="bottom",
            ha="right",
            fontsize=8,
            color="tab:blue",
            transform=ax.get_yaxis_transform(),
        )
    # lambda_min to the left of its line, lambda_max to the right: the two lie close together
    for value, name, side in (
        (beta.slip_max, "lambda_max (Sigma_1)", "left"),
        (beta.slip_min, "lambda_min (Sigma_4)", "right"),
    ):
        ax.axvline(value, ls=":", lw=0.8, color="tab:green")
        ax.text(
            value + (0.004 if side == "left" else -0.004),
            0.05 * manifold.peak_torque,
            name,
            rotation=90,
            fontsize=8,
            color="tab:green",
            ha=side,
            va="bottom",
        )
    ax.set_xlim(0, min(1.0, max(0.4, float(slip.max()) * 1.2 if len(slip) else 0.4)))
    ax.set_xlabel("braking slip lambda [-]")
    ax.set_ylabel("brake torque [N m]")
    ax.set_title(title or "ABS limit cycle around the peak of the manifold")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def abs_comparison(
    logs: Mapping[str, pd.DataFrame], windows: list[tuple[float, float]], radius: float
):
    """Fig. 9: vehicle speed and front/rear wheel speeds (as omega r) of each ABS around
    the braking events of a drive."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, len(windows), figsize=(5.5 * len(windows), 6.5), squeeze=False)
    for col, (t0, t1) in enumerate(windows):
        for mode, tel in logs.items():
            part = tel[(tel.time >= t0) & (tel.time <= t1)]
            line = MODE_COLOURS.get(mode) or colour(mode)
            width = 1.6 if mode == "adaptive" else 0.9
            axes[0, col].plot(part.time, part.vx, color=line, lw=width, label=mode)
            axes[1, col].plot(part.time, part.omega_fl * radius, color=line, lw=width)
            axes[1, col].plot(part.time, part.omega_rl * radius, color=line, lw=0.6, ls="--")
        axes[0, col].set_title(f"braking event {col + 1}")
        axes[1, col].set_xlabel("time [s]")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("vehicle speed v_x [m/s]")
    axes[1, 0].set_ylabel("wheel speed omega r [m/s] (front -, rear --)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, ncol=len(labels), fontsize=8, loc="upper center", frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.96))  # the legend above the panels, off the data
    return fig


def predictions(panels: Mapping[str, tuple[pd.DataFrame, Mapping[str, object]]]):
    """Fig. 11: measured acceleration and each network's prediction on a held-out drive, per
    road (``panels[road] = (telemetry frame, {arch: predictions})``); one colour per network,
    the legend above the panels."""
    plt = _pyplot()
    fig, axes = plt.subplots(len(panels), 1, figsize=(11, 2.6 * len(panels)), squeeze=False)
    spare = iter(("tab:brown", "tab:pink", "tab:olive", "tab:cyan"))
    for ax, (road, (tel, preds)) in zip(axes[:, 0], panels.items(), strict=True):
        frame = tel.frame if hasattr(tel, "frame") else tel
        ax.plot(frame.time, frame.acc, color="0.6", lw=0.6, label="measured a_x")
        for arch, values in preds.items():
            if arch not in NET_COLOURS:
                NET_COLOURS[arch] = next(spare, "k")
            ax.plot(frame.time, values, lw=1.0, color=NET_COLOURS[arch], label=arch)
        ax.set_ylabel(f"{road}\na_x [m/s^2]")
        ax.grid(alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    axes[0, 0].set_title("Held-out drives: measured and predicted acceleration", pad=22)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    # the legend between the title and the first panel, off the data
    top = axes[0, 0].get_position().y1
    fig.legend(
        handles,
        labels,
        ncol=len(labels),
        fontsize=8,
        loc="lower center",
        bbox_to_anchor=(0.5, top),
        frameon=False,
    )
    return fig


def seed_strips(pairs: Mapping[tuple[int, int], Mapping[str, dict]], modes):
    """Table 4 over seed pairs: per mode, each pair's distance in each braking and in all
    (a dot per pair, a bar at the mean; a red ring: a wheel locked in that braking)."""
    import numpy as np

    plt = _pyplot()
    modes = list(modes)
    fig, axes = plt.subplots(1, 3, figsize=(13, 0.42 * len(modes) + 1.6), sharey=True)
    rng = np.random.default_rng(0)  # the jitter only spreads the dots apart
    for col, (ax, what) in enumerate(zip(axes, ("braking 1", "braking 2", "total"), strict=True)):
        for row, mode in enumerate(modes):
            runs = [p[mode] for p in pairs.values() if mode in p]
            if col < 2:
                values = [r["events"][col]["distance_m"] for r in runs if len(r["events"]) > col]
                locks = [r["events"][col]["lock"] for r in runs if len(r["events"]) > col]
            else:
                values = [r["total_m"] for r in runs]
                locks = [r["wheel_lock"] for r in runs]
            y = row + rng.uniform(-0.18, 0.18, len(values))
            line = MODE_COLOURS.get(mode) or colour(mode)
            ax.scatter(values, y, s=12, color=line, alpha=0.8)
            hit = np.array(locks, dtype=bool)
            if hit.any():
                ax.scatter(
                    np.array(values)[hit],
                    y[hit],
                    s=40,
                    facecolors="none",
                    edgecolors="tab:red",
                    linewidths=0.9,
                )
            if values:
                ax.plot([np.mean(values)] * 2, [row - 0.3, row + 0.3], color="k", lw=1.4)
        ax.set_title(what)
        ax.set_xlabel("distance [m]")
        ax.grid(alpha=0.3, axis="x")
    axes[0].set_yticks(range(len(modes)))
    axes[0].set_yticklabels(modes)
    axes[0].invert_yaxis()
    fig.suptitle(f"The test drive over {len(pairs)} seed pairs (nets x sensor noise)", y=1.0)
    fig.tight_layout()
    return fig


def observability(panels: Mapping[str, dict]):
    """How far apart the road nets' predictions lie by peak usage
    (:mod:`frabs.paper.observability`): per panel, the median separation of the true
    road's net from its nearest rival (10th-90th percentile shaded) against the noise floor,
    and the mean evidence gap."""
    import numpy as np

    plt = _pyplot()
    fig, axes = plt.subplots(
        2, len(panels), figsize=(4.6 * len(panels), 6.2), squeeze=False, sharex=True
    )
    for col, (title, data) in enumerate(panels.items()):
        bins = [b for b in data["bins"] if b["samples"]]
        x = np.array([min(0.5 * (b["low"] + b["high"]), 1.1) for b in bins])
        top, bottom = axes[0, col], axes[1, col]
        med = np.array([b["separation_median"] for b in bins])
        low = np.array([b["separation_p10"] for b in bins])
        high = np.array([b["separation_p90"] for b in bins])
        top.fill_between(x, low, high, color="tab:blue", alpha=0.2, lw=0)
        top.plot(x, med, "o-", color="tab:blue", ms=3, label="median separation")
        top.axhline(data["noise_floor"], ls="--", color="k", lw=0.9, label="noise floor")
        if data["readable_from"] is not None:
            top.axvline(data["readable_from"], ls=":", color="tab:red", lw=1.0)
        top.set_title(title, fontsize=10)
        top.grid(alpha=0.3)
        bottom.plot(x, [b["gap_mean"] for b in bins], "o-", color="tab:green", ms=3)
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.grid(alpha=0.3)
        bottom.set_xlabel("peak usage (share of mu_peak g the deceleration uses)")
    axes[0, 0].set_ylabel("|a_hat true - a_hat nearest other| [m/s^2]")
    axes[1, 0].set_ylabel("evidence gap, true net - best other")
    axes[0, 0].legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return fig
