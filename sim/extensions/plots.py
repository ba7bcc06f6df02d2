"""Figures of the extensions: tuning convergence, robustness box plots, boundary-layer sweep."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from sim.study.plots import color, save_figure
from sim.study.report import controller_title

__all__ = ["write_tune_figure", "write_robustness_figure", "write_phi_figure"]


def write_tune_figure(out: Path, tune: dict) -> str:
    """Convergence of ``python -m sim.tune``: best feasible energy per generation."""
    out = Path(out)
    history = tune["history"]
    gens = [h["generation"] for h in history]
    best = [h["best_feasible_objective"] if h["best_feasible_objective"] is not None else np.nan
            for h in history]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(gens, best, "o-", color=color("oismc"), label="best feasible OISMC")
    nominal = tune.get("nominal")
    if nominal:
        ax.axhline(nominal["ismc"]["eci_total"], color=color("ismc"), ls="--", label="ISMC")
        ax.axhline(nominal["oismc_paper"]["eci_total"], color="gray", ls=":",
                   label="OISMC, paper's weights (MSE above ISMC's)")
    ax.set_yscale("log")
    ax.set(xlabel="generation", ylabel="sum of total ECI over cases (N^2 m^2 s)",
           title=f"Tuning OISMC ({tune['config']['variant']}): energy at ISMC's MSE")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, out / "fig_tune_convergence.png")


def write_robustness_figure(out: Path, data: dict, values=None) -> str:
    """Box plots per case and controller of MSE (links summed), ECI, max error, TV(u)/s.

    ``values(controller, case, key)`` gives the completed samples' quantity ``key``
    (:func:`sim.extensions.robustness.quantity`); by default they come from
    ``data["runs"]``. The boxes are drawn from their statistics (one quantity at a time).
    """
    from matplotlib import cbook

    from sim.extensions.robustness import quantity

    out = Path(out)
    runs = data["runs"]
    controllers = list(runs)
    cases = list(next(iter(runs.values())))
    if values is None:
        def values(ctl, case, key):
            ok = [s for s in runs[ctl][case] if not s["diverged"]]
            return quantity(lambda name: np.array([s[name] for s in ok], dtype=float), key) \
                if ok else np.empty(0)
    panels = [("MSE, links summed (rad^2)", "mse_sum"), ("ECI, total (N^2 m^2 s)", "eci_total"),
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


def write_phi_figure(out: Path, sweep: dict, file: str = "fig_boundary_layer_sweep.png") -> str:
    """MSE, ECI and chattering against the boundary-layer width phi, into ``out / file``."""
    out = Path(out)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    keys = [("mse_sum", "MSE, cases and links summed (rad^2)"), ("eci_sum", "ECI, cases summed (N^2 m^2 s)"),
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
