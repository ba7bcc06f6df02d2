"""Figures more than one study draws: saving a figure, its layout, the boundary-layer sweep."""
from __future__ import annotations

import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sim.controllers import color  # noqa: E402
from sim.controllers import title as controller_title  # noqa: E402
from sim.core.outputs import atomic_write  # noqa: E402

__all__ = ["save_figure", "settle_layout", "write_phi_figure", "DPI"]

#: Resolution of every saved figure (dots per inch)
DPI = 110
#: Matplotlib's legend location codes other than "best" (0), in the order its search tries
_CORNERS = range(1, 11)


def save_figure(fig, path: Path) -> str:
    """Write ``fig`` as PNG to ``path`` atomically and close it; returns the file name."""
    try:
        atomic_write(path, lambda h: fig.savefig(h, format="png", dpi=DPI))
    finally:
        plt.close(fig)
    return path.name


def settle_layout(fig) -> None:
    """``fig.tight_layout()``, and every legend of ``fig`` fixed where it will be drawn.

    Every legend of ``fig`` must be placed ``loc="best"`` inside its axes (so it is inside
    the axes' box and takes no part in the layout). Matplotlib's search for the best place
    counts, for each of its candidate places, the data points of every line under it (10^5
    a line over a 10 s run), and it repeats that on every layout pass and draw. Here it runs
    once, at :data:`DPI` after the layout, and the legend is then fixed at the candidate it
    chose (the one whose box it found): the figure is drawn as before, once.
    """
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    for legend in legends:
        legend.set_in_layout(False)
    fig.tight_layout()
    dpi = fig.dpi
    fig.set_dpi(DPI)
    try:
        renderer = fig.canvas.get_renderer()
        for legend in legends:
            with warnings.catch_warnings():  # that the search is slow: it runs once here
                warnings.filterwarnings("ignore", "Creating legend with loc=", UserWarning)
                chosen = legend.get_window_extent(renderer).bounds
            for corner in _CORNERS:
                legend.set_loc(corner)
                if legend.get_window_extent(renderer).bounds == chosen:
                    break
            else:  # no candidate gives that box: leave the search to the draw
                legend.set_loc("best")
    finally:
        fig.set_dpi(dpi)
        for legend in legends:
            legend.set_in_layout(True)


def write_phi_figure(out: Path, sweep: dict, file: str = "fig_boundary_layer_sweep.png") -> str:
    """MSE, ECI and chattering against the boundary-layer width phi, into ``out / file``."""
    out = Path(out)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    keys = [("mse_sum", "MSE, cases and joints summed (rad^2)"), ("eci_sum", "ECI, cases summed (N^2 m^2 s)"),
            ("tv_rate", "TV(u) per second (N m/s)")]
    for ax, (key, label) in zip(axes, keys):
        for name, rows in sweep.items():
            pts = [(r["phi"], r[key]) for r in rows if r["phi"] > 0 and not r["diverged"]]
            if pts:
                ax.plot(*zip(*pts), "o-", color=color(name), label=f"{controller_title(name)}, sat(s/phi)")
            sign = next((r for r in rows if r["phi"] == 0 and not r["diverged"]), None)
            if sign:
                ax.axhline(sign[key], color=color(name), ls="--", lw=1, label=f"{controller_title(name)}, sign(s)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set(xlabel="boundary layer phi", ylabel=label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, out / file)
