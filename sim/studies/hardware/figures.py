"""Figures of the hardware study, drawn from its results dict (never simulating).

- ``fig_hw_<factor>.png``: MSE, ECI and chattering (total variation and reversals of the
  applied torque) of every law at each point of a sweep;
- ``fig_hw_profiles.png``: the same for the ideal loop and each whole profile;
- ``fig_hw_claims.png``: the verdict of every claim under every condition;
- ``fig_hw_phi_<condition>.png``: the boundary-layer sweep in the ideal loop and under the
  lab profile.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap

from sim.controllers import color
from sim.studies.common.figures import save_figure, write_phi_figure
from sim.studies.hardware.report import (
    MEASURES,
    law_title,
    laws,
    sweeps_in_order,
    verdicts,
)

__all__ = ["write_hardware_figures"]

_VERDICT_CODE = {"reproduced": 2, "not reproduced": 1}  # anything else: not evaluable (0)


def _measures_figure(results: dict, points: list[dict], title: str, xlabel: str):
    """A panel per measure (MSE, ECI, TV and reversal rates) with one line per law over the
    points; a diverged point is left out of its line and marked x at the bottom of the panel."""
    fig, axes = plt.subplots(1, len(MEASURES), figsize=(4.6 * len(MEASURES), 4))
    x = np.arange(len(points))
    for ax, (key, label) in zip(axes, MEASURES):
        for reading, ctl in laws(results):
            rows = [p["summary"][reading][ctl] for p in points]
            y = [np.nan if r["diverged"] else r[key] for r in rows]
            style = "-" if reading == "paper" else "--"
            ax.plot(x, y, style, marker="o", ms=4, color=color(ctl), label=law_title(ctl, reading))
            lost = [i for i, r in enumerate(rows) if r["diverged"]]
            if lost:
                ax.plot(lost, [0.02] * len(lost), "x", color=color(ctl), ms=8,
                        transform=ax.get_xaxis_transform())
        ax.set_yscale("log")
        ax.set_xticks(x, [p["label"] for p in points], rotation=30, fontsize=8)
        ax.set(xlabel=xlabel, ylabel=label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title + " (x at the bottom: diverged)", fontsize=10)
    fig.tight_layout()
    return fig


def _claims_figure(results: dict):
    """A verdict map per reading: a row per claim, a column per condition."""
    columns = [("", p) for p in results["conditions"]]
    columns += [(factor, p) for factor, sweep in sweeps_in_order(results) for p in sweep["points"]]
    readings = results["config"]["readings"]
    claims = [c["id"] for c in results["conditions"][0]["claims"]["paper"]]
    fig, axes = plt.subplots(len(readings), 1, figsize=(max(8, 0.32 * len(columns) + 3.3),
                                                       0.35 * len(claims) * len(readings) + 2),
                             squeeze=False)
    cmap = ListedColormap(["0.8", "tab:red", "tab:green"])
    paper = {c["id"]: c["paper_verdict"] for c in results["conditions"][0]["claims"]["paper"]}
    labels = ["paper's tables"] + [f"{f} {p['label']}".strip() for f, p in columns]
    for ax, reading in zip(axes[:, 0], readings):
        grid = np.array([[_VERDICT_CODE.get(paper[c], 0)]
                         + [_VERDICT_CODE.get(verdicts(p, reading).get(c), 0) for _, p in columns]
                         for c in claims])
        ax.imshow(grid, cmap=cmap, vmin=0, vmax=2, aspect="auto")
        ax.axvline(0.5, color="k", lw=2)
        ax.set_yticks(range(len(claims)), claims, fontsize=8)
        ax.set_xticks(range(len(labels)), labels, rotation=90, fontsize=7)
        ax.set_title(f"claims, reading {reading} (green: reproduced, red: not reproduced, "
                     "grey: not evaluable)", fontsize=9)
    fig.tight_layout()
    return fig


def write_hardware_figures(out: Path, results: dict) -> list[str]:
    """Write the figure set into ``out``; returns the file names."""
    out = Path(out)
    names = []
    for factor, sweep in sweeps_in_order(results):
        fig = _measures_figure(results, sweep["points"], f"{sweep['title']}: {sweep['companion']}",
                               f"{sweep['title']} ({sweep['unit']})")
        names.append(save_figure(fig, out / f"fig_hw_{factor}.png"))
    fig = _measures_figure(results, results["conditions"], "whole profiles beside the ideal loop",
                           "condition")
    names.append(save_figure(fig, out / "fig_hw_profiles.png"))
    names.append(save_figure(_claims_figure(results), out / "fig_hw_claims.png"))
    for where, sweep in sorted(results.get("phi_sweep", {}).items()):
        names.append(write_phi_figure(out, sweep, file=f"fig_hw_phi_{where}.png"))
    return names
