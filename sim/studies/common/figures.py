"""Figures more than one study draws: saving a figure, the boundary-layer sweep."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sim.controllers import color  # noqa: E402
from sim.controllers import title as controller_title  # noqa: E402
from sim.core.outputs import atomic_write  # noqa: E402

__all__ = ["save_figure", "write_phi_figure"]


def save_figure(fig, path: Path) -> str:
    """Write ``fig`` as PNG to ``path`` atomically and close it; returns the file name."""
    try:
        atomic_write(path, lambda h: fig.savefig(h, format="png", dpi=110))
    finally:
        plt.close(fig)
    return path.name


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
