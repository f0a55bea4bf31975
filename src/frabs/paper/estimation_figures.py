"""Fig. 8a of the paper for a frabs estimate: friction, predictions, WTA vs MSPRT selection."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from frabs.estimation.batch import EstimateResult
from frabs.wording import plural


def selection_figure(
    wta: EstimateResult,
    msprt: EstimateResult,
    *,
    mu_true: np.ndarray | None = None,
    mu_abs: np.ndarray | None = None,
    title: str = "",
    path: str | Path | None = None,
):
    """Three panels like Fig. 8a: true friction, ``mu_hat`` and the ABS's friction;
    measured ``a_x`` and the ``Q`` predictions; the selected index of WTA (red) and MSPRT
    (black).

    Parameters
    ----------
    wta, msprt : EstimateResult
        Two estimates of the same log (the predictions are the same).
    mu_true : ndarray, optional
        Ground-truth friction per sample [-] (default: the logs' ``mu`` if any).
    mu_abs : ndarray, optional
        The friction of the beta the ABS brakes with per sample [-] (telemetry ``mu_beta``).
    title : str
        Figure title.
    path : str or Path, optional
        Save as PNG there.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from frabs.paper.pool import save_figure
    from frabs.plots import _pyplot
    from frabs.road import colour

    plt = _pyplot()
    t = msprt.time
    mu_true = msprt.extra.get("mu") if mu_true is None else mu_true
    fig, (ax_mu, ax_a, ax_i) = plt.subplots(
        3, 1, figsize=(12.5, 7.5), sharex=True, gridspec_kw={"height_ratios": [1, 1.6, 1]}
    )
    if mu_true is not None:
        ax_mu.plot(t, mu_true, color="k", lw=2.2, label="true friction")
    ax_mu.plot(t, msprt.mu_hat, color="0.45", lw=1.0, label=r"MSPRT $\hat\mu = \sum L_i \mu_i$")
    if mu_abs is not None:
        ax_mu.plot(t, mu_abs, color="tab:blue", lw=1.4, label="ABS: beta in force")
    for m in msprt.models:
        ax_mu.axhline(m.mu, ls="--", lw=1.0, color=colour(m.road), label=m.label)
    ax_mu.set_ylabel("friction [-]")
    ax_mu.set_ylim(0.0, 1.15)
    outside = {"fontsize": 8, "loc": "center left", "bbox_to_anchor": (1.01, 0.5)}
    ax_mu.legend(**outside)  # beside the panels: a legend never covers the data
    ax_a.plot(t, msprt.acc, color="k", lw=1.0, label="measured $a_x$")
    for i, m in enumerate(msprt.models):
        ax_a.plot(
            t,
            msprt.predictions[:, i],
            lw=1.2,
            color=colour(m.road),
            label=f"{i}: {m.label} net",
        )
    ax_a.set_ylabel("$a_x$ [m/s$^2$]")
    ax_a.legend(**outside)
    ax_i.plot(
        t, wta.selected, ":", color="red", lw=0.8, label=f"WTA ({plural(wta.switches, 'switch')})"
    )
    ax_i.plot(
        t, msprt.selected, color="k", lw=2.0, label=f"MSPRT ({plural(msprt.switches, 'switch')})"
    )
    ax_i.set_yticks(range(len(msprt.models)), [m.label for m in msprt.models])
    ax_i.invert_yaxis()
    ax_i.set_ylabel("selected model")
    ax_i.set_xlabel("time [s]")
    ax_i.legend(**outside)
    for ax in (ax_mu, ax_a, ax_i):
        ax.grid(alpha=0.3)
    if title:
        ax_mu.set_title(title)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def estimate_and_draw(model_dirs, tel, title: str, figure: Path) -> dict[str, EstimateResult]:
    """WTA and MSPRT over one log (by method), and their Fig. 8a-like figure at ``figure``
    (PNG and SVG)."""
    from frabs.estimation import estimate_log
    from frabs.paper.pool import save_figure

    estimates = {m: estimate_log(model_dirs, tel, method=m) for m in ("wta", "msprt")}
    mu_abs = tel.column("mu_beta") if "mu_beta" in tel.frame else None
    fig = selection_figure(
        estimates["wta"], estimates["msprt"], mu_true=tel.column("mu"), mu_abs=mu_abs, title=title
    )
    save_figure(fig, figure, ("png", "svg"))
    return estimates
