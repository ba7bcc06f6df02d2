"""The readings study's figure: distance to the paper against the horizon, per reading."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sim.controllers import title as controller_title  # noqa: E402
from sim.studies.common.figures import save_figure  # noqa: E402

__all__ = ["write_search_figure"]


def write_search_figure(out: Path, data: dict) -> str:
    """``readings_distance.png``: distance to the paper (median |log10|) against the horizon,
    one panel per controller (rows) and gravity convention (columns), one line per reading."""
    controllers = list(data["config"]["controllers"])
    gravity = list(data["config"]["gravity"])
    fig, axes = plt.subplots(len(controllers), len(gravity), figsize=(4.2 * len(gravity), 3.3 * len(controllers)),
                             squeeze=False, sharex=True, sharey="row")
    for row, ctl in enumerate(controllers):
        for col, g in enumerate(gravity):
            ax = axes[row, col]
            lines: dict[str, list] = {}
            for r in data["readings"]:
                if r["controller"] == ctl and r["gravity"] == g:
                    lines.setdefault(r["variant"], []).append((r["horizon"], r["distance"]["median_log10"]["all"]))
            for k, (reading, points) in enumerate(sorted(lines.items())):
                t, d = zip(*sorted(points))
                ax.plot(t, [np.nan if v is None else v for v in d], marker=".", lw=1.0,
                        ls="-" if k < 10 else "--", label=reading)
            ax.set(title=f"{controller_title(ctl)}, {g}", xlabel="horizon T (s)" if row == len(controllers) - 1 else None,
                   ylabel="median |log10(ours/paper)|" if col == 0 else None)
            ax.grid(alpha=0.3)
            if col == len(gravity) - 1:
                ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    return save_figure(fig, Path(out) / "readings_distance.png")
