"""Figures more than one study draws: saving a figure, its layout, the boundary-layer sweep."""
from __future__ import annotations

import functools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.path import Path as PathData  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

from sim.controllers import color  # noqa: E402
from sim.controllers import title as controller_title  # noqa: E402
from sim.core.outputs import atomic_write  # noqa: E402

__all__ = ["save_figure", "settle_layout", "write_phi_figure", "best_legend_position", "DPI"]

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
    """``fig.tight_layout()``, and every legend of ``fig`` fixed where it will be drawn;
    the figure then has no layout engine (savefig does not lay it out again).

    Every legend of ``fig`` must be placed ``loc="best"`` inside its axes (so it is inside
    the axes' box and takes no part in the layout). Matplotlib's search for the best place
    counts, for each of its candidate places, the data points of every line under it (10^5
    a line over a 10 s run), and it repeats that on every layout pass and draw. Here it runs
    once, at :data:`DPI` after the layout, as :func:`best_legend_position` (the same choice,
    counted on the part of each line that can touch each place), and the legend is then
    fixed at the candidate it chose (the one whose box it found): the figure is drawn as
    before, once.
    """
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    for legend in legends:
        legend.set_in_layout(False)
    fig.tight_layout()
    # tight_layout leaves a placeholder layout engine behind, for which savefig lays the
    # figure out in one more draw (nothing rendered, every text measured): none is left
    fig.set_layout_engine(None)
    dpi = fig.dpi
    fig.set_dpi(DPI)
    try:
        renderer = fig.canvas.get_renderer()
        for legend in legends:
            # matplotlib's search, on the part of each line that can touch each candidate
            legend._find_best_position = functools.partial(best_legend_position, legend)
            try:
                chosen = legend.get_window_extent(renderer).bounds
            finally:
                del legend._find_best_position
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


def _x_sorted(path) -> np.ndarray | None:
    """The display x of ``path``'s vertices when they never decrease (a line over time:
    then only a slice of them can touch a box), else None. A path with codes or a
    non-finite vertex gets None."""
    vertices = path.vertices
    if path.codes is not None or not np.isfinite(vertices).all():
        return None
    x = vertices[:, 0]
    return x if x.size < 2 or bool(np.all(x[1:] >= x[:-1])) else None


def _inside(box, path, x) -> int:
    """``box.count_contains(path.vertices)``: vertices strictly inside ``box``. With ``x``
    sorted those have ``box.x0 < x < box.x1``, a slice found by bisection."""
    if x is None:
        return box.count_contains(path.vertices)
    lo, hi = np.searchsorted(x, box.x0, "right"), np.searchsorted(x, box.x1, "left")
    return box.count_contains(path.vertices[lo:max(lo, hi)])


def _crosses(box, path, x) -> bool:
    """``path.intersects_bbox(box, filled=False)``: a segment of the polyline meets ``box``.
    With ``x`` sorted only the segments whose x range meets ``[box.x0, box.x1]`` can: the
    vertices from the last one left of the box to the first one right of it (the others'
    segments lie wholly left or right of it, which the test rejects)."""
    if x is None:
        return path.intersects_bbox(box, filled=False)
    lo = max(int(np.searchsorted(x, box.x0, "left")) - 1, 0)
    hi = int(np.searchsorted(x, box.x1, "right")) + 1
    return PathData(path.vertices[lo:hi]).intersects_bbox(box, filled=False)


def best_legend_position(legend, width: float, height: float, renderer) -> tuple[float, float]:
    """Where matplotlib's ``loc="best"`` puts ``legend`` (``Legend._find_best_position``
    of matplotlib 3.11): the first of its candidate places, in its order, with the least
    badness = vertices under the box + offsets under it + boxes it overlaps + lines it
    crosses, stopping at a badness of 0. Counted the same way, but for a line whose x never
    decreases (a time series) only on the slice of its vertices that can touch the box, so
    a line of 10^5 samples costs a bisection per place instead of a pass over it."""
    bboxes, lines, offsets = legend._auto_legend_data(renderer)
    lines = [(path, _x_sorted(path)) for path in lines]
    bbox = Bbox.from_bounds(0, 0, width, height)
    candidates = []
    for idx in range(1, len(legend.codes)):
        left, bottom = legend._get_anchored_bbox(idx, bbox, legend.get_bbox_to_anchor(), renderer)
        box = Bbox.from_bounds(left, bottom, width, height)
        badness = (sum(_inside(box, path, x) for path, x in lines)
                   + box.count_contains(offsets)
                   + box.count_overlaps(bboxes)
                   + sum(_crosses(box, path, x) for path, x in lines))
        candidates.append((badness, idx, (left, bottom)))
        if badness == 0:
            break
    _, _, (left, bottom) = min(candidates)
    return left, bottom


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
