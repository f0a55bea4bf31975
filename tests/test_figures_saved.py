"""Figures are the same bytes each time they are saved, and wherever they are rendered."""

from __future__ import annotations

import numpy as np

from frabs import plots
from frabs.paper import pool


def _figure():
    plt = plots._pyplot()
    fig, ax = plt.subplots(figsize=(4, 3))
    x = np.linspace(0.0, 1.0, 50)
    ax.plot(x, np.sin(6 * x), label="a")
    ax.fill_between(x, 0, x, alpha=0.2)  # a clipped, hatched-style patch: ids in the SVG
    ax.legend()
    ax.set_title("a figure")
    return fig


def test_an_svg_is_the_same_bytes_each_time(tmp_path):
    plots.save(_figure(), tmp_path / "one", ("svg",))
    plots.save(_figure(), tmp_path / "two", ("svg",))
    one, two = (tmp_path / "one.svg").read_bytes(), (tmp_path / "two.svg").read_bytes()
    assert b"clip-path" in one
    assert one == two


def test_figures_saved_on_the_workers_are_those_saved_here(tmp_path):
    plots.save(_figure(), tmp_path / "here", ("png", "svg"))
    with pool.shared(2):
        pool.save_figure(_figure(), tmp_path / "there", ("png", "svg"))
        pool.save_figure(_figure(), tmp_path / "later", ("svg",))
    # leaving the block waited for them
    for fmt in ("png", "svg"):
        assert (tmp_path / f"there.{fmt}").read_bytes() == (tmp_path / f"here.{fmt}").read_bytes()
    assert (tmp_path / "later.svg").read_bytes() == (tmp_path / "here.svg").read_bytes()
    assert not plots._pyplot().get_fignums()  # closed here once pickled


def test_without_a_pool_a_figure_is_saved_at_once(tmp_path):
    pool.save_figure(_figure(), tmp_path / "now", ("png",))
    assert (tmp_path / "now.png").is_file()
