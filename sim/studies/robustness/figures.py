"""Figures of the extensions: tuning convergence, robustness box plots, boundary-layer sweep."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from sim.controllers import color
from sim.controllers import title as controller_title
from sim.studies.common.figures import save_figure

__all__ = ["write_robustness_figure"]


def write_robustness_figure(out: Path, data: dict, values=None) -> str:
    """Box plots per case and controller of MSE (joints summed), ECI, max error, TV(u)/s.

    ``values(controller, case, key)`` gives the completed samples' quantity ``key``
    (:func:`sim.studies.robustness.run.quantity`); by default they come from
    ``data["runs"]``. The boxes are drawn from their statistics (one quantity at a time).
    """
    from matplotlib import cbook

    from sim.studies.robustness.run import quantity

    out = Path(out)
    runs = data["runs"]
    controllers = list(runs)
    cases = list(next(iter(runs.values())))
    if values is None:
        def values(ctl, case, key):
            ok = [s for s in runs[ctl][case] if not s["diverged"]]
            return quantity(lambda name: np.array([s[name] for s in ok], dtype=float), key) \
                if ok else np.empty(0)
    panels = [("MSE, joints summed (rad^2)", "mse_sum"), ("ECI, total (N^2 m^2 s)", "eci_total"),
              ("max |e| after T/2 (rad)", "max_error"), ("TV(u) per second (N m/s)", "tv_rate")]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    width = 0.8 / len(controllers)
    for ax, (label, key) in zip(axes.ravel(), panels):
        for i, ctl in enumerate(controllers):
            stats = [cbook.boxplot_stats(values(ctl, c, key), whis=(5, 95))[0] for c in cases]
            pos = np.arange(len(cases)) + (i - (len(controllers) - 1) / 2) * width
            box = ax.bxp(stats, positions=pos, widths=width * 0.9, patch_artist=True,
                         showfliers=False)
            for patch in box["boxes"]:
                patch.set_facecolor(color(ctl))
                patch.set_alpha(0.6)
            ax.plot([], [], color=color(ctl), lw=6, alpha=0.6, label=controller_title(ctl))
        ax.set_xticks(np.arange(len(cases)), [f"Case {c}" for c in cases])
        ax.set_yscale("log")
        ax.set(ylabel=label)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=8)
    n = data["config"]["samples"]
    fig.suptitle(f"Robustness over {n} perturbed samples (whiskers 5-95 %)")
    fig.tight_layout()
    return save_figure(fig, out / "fig_robustness_boxplots.png")


