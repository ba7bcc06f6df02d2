"""The tuning study's figure: best feasible energy per generation."""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from sim.controllers import color, title
from sim.studies.common.figures import save_figure

__all__ = ["write_tune_figure"]


def write_tune_figure(out: Path, tune: dict) -> str:
    """Convergence of ``python -m sim.tune``: best feasible energy per generation."""
    out = Path(out)
    history = tune["history"]
    gens = [h["generation"] for h in history]
    best = [h["best_feasible_objective"] if h["best_feasible_objective"] is not None else np.nan
            for h in history]
    fig, ax = plt.subplots(figsize=(7, 4))
    law = tune["config"].get("controller")
    nominal = tune.get("nominal")
    if law is not None:  # a law's design at its default design's MSE
        ax.plot(gens, best, "o-", color=color(law), label=f"best feasible {title(law)}")
        if nominal:
            ax.axhline(nominal[f"{law}_default"]["eci_total"], color="gray", ls=":",
                       label=f"{title(law)}, default design")
        heading = f"Tuning {title(law)}: energy at its default design's MSE"
    else:  # the paper's question: OISMC's weights at ISMC's MSE
        ax.plot(gens, best, "o-", color=color("oismc"), label="best feasible OISMC")
        if nominal:
            ax.axhline(nominal["ismc"]["eci_total"], color=color("ismc"), ls="--", label="ISMC")
            ax.axhline(nominal["oismc_paper"]["eci_total"], color="gray", ls=":",
                       label="OISMC, paper's weights (MSE above ISMC's)")
        heading = f"Tuning OISMC ({tune['config']['variant']}): energy at ISMC's MSE"
    ax.set_yscale("log")
    ax.set(xlabel="generation", ylabel="sum of total ECI over cases (N^2 m^2 s)", title=heading)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, out / "fig_tune_convergence.png")
