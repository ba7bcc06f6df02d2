"""A figure's layout: the "best" legend place found on slices of time series is matplotlib's."""
import functools

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.path import Path  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

from sim.studies.common.figures import (  # noqa: E402
    _crosses,
    _inside,
    _x_sorted,
    best_legend_position,
)


def _boxes(rng, x, y, count):
    """Boxes anywhere around the line, and some whose edges sit exactly on its vertices."""
    span_x, span_y = x.max() - x.min(), y.max() - y.min()
    for k in range(count):
        x0 = rng.uniform(x.min() - 0.2 * span_x, x.max())
        y0 = rng.uniform(y.min() - 0.2 * span_y, y.max())
        if k % 4 == 0:  # edges on vertices
            i, j = sorted(rng.integers(0, x.size, 2))
            x0, x1 = x[i], x[j]
        else:
            x1 = x0 + rng.uniform(0, 0.3) * span_x
        yield Bbox.from_extents(x0, y0, x1, y0 + rng.uniform(0, 0.5) * span_y)


@pytest.mark.parametrize("kind", ["walk", "steps", "flat"])
def test_counts_on_a_slice_equal_those_on_the_whole_line(kind):
    rng = np.random.default_rng(7)
    x = np.linspace(0.0, 600.0, 5001)
    if kind == "steps":  # repeated x, as a line's vertical jumps give
        x = np.repeat(x[::2], 2)
    y = {"walk": np.cumsum(rng.normal(size=x.size)), "steps": np.sign(rng.normal(size=x.size)),
         "flat": np.zeros(x.size)}[kind]
    path = Path(np.column_stack([x, y]))
    xs = _x_sorted(path)
    assert xs is not None
    for box in _boxes(rng, x, y, 400):
        assert _inside(box, path, xs) == box.count_contains(path.vertices)
        assert _crosses(box, path, xs) == path.intersects_bbox(box, filled=False)


def test_lines_not_over_time_are_counted_whole():
    assert _x_sorted(Path([[0, 0], [2, 1], [1, 2]])) is None
    assert _x_sorted(Path([[0, 0], [np.nan, 1], [1, 2]])) is None
    assert _x_sorted(Path([[0, 0], [1, 1], [2, 2]], [Path.MOVETO, Path.LINETO, Path.LINETO])) is None


@pytest.mark.parametrize("seed", range(8))
def test_the_best_place_is_matplotlibs(seed):
    """Lines over time, scattered points, a gap (NaN) and bars: the place matplotlib's own
    search gives, including where every candidate has some badness."""
    rng = np.random.default_rng(seed)
    fig, ax = plt.subplots(figsize=(5.5, 3.2))
    t = np.linspace(0.0, 10.0, 20_000)
    for k in range(3):
        ax.plot(t, np.cumsum(rng.normal(size=t.size)) * rng.uniform(0.1, 2), label=f"walk {k}")
    gap = rng.normal(size=t.size)
    gap[rng.integers(0, t.size, 5)] = np.nan
    ax.plot(t, gap, lw=0.6, label="with gaps")
    ax.plot(rng.uniform(0, 10, 40), rng.normal(size=40) * 5, "x", label="scattered")
    if seed % 2:
        ax.bar(rng.uniform(0, 10, 4), rng.uniform(1, 5, 4), width=0.5, label="bars")
    legend = ax.legend(fontsize=8)
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        theirs = legend.get_window_extent(renderer).bounds
        legend._find_best_position = functools.partial(best_legend_position, legend)
        assert legend.get_window_extent(renderer).bounds == theirs
    finally:
        plt.close(fig)
