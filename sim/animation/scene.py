"""The arm at each frame: interpolated angles, forward kinematics, one panel per run.

Frame ``k`` of an animation played at ``fps`` frames per second and ``speed`` times real
time shows the simulated time

    t_k = speed * k / fps  (s),   k = 0 .. K-1,   t_(K-1) <= T (the longest run's horizon).

Each run's joint angles are interpolated linearly between its samples, ``q(t_k)``, and
held at the last sample once it has ended; so is its reference ``q_ref(t_k)``, drawn as a
ghost. The chain drawn is ``points(q(t_k), p)`` (3, n+1) in m, the model's generated forward
kinematics stored with the run. Planar chains (every point at z = 0) are drawn in their
x-y plane; spatial chains in a fixed orthographic 3-D view with z up.
"""
from __future__ import annotations

from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from sim.controllers import color  # noqa: E402
from sim.controllers import title as controller_title  # noqa: E402
from sim.core.checks import check_positive  # noqa: E402
from sim.core.saved_runs import StoredRun  # noqa: E402

__all__ = ["frame_times", "chain_at", "ArmScene", "PANEL_PX", "TITLE_PX", "DPI", "seconds",
           "end_note"]

PANEL_PX = 320  # square panel, pixels: a multiple of 16, as video encoders prefer
TITLE_PX = 32  # band above the panels for the time readout (352 = 22 x 16 in all)
DPI = 80
_PLANAR_TOL = 1e-12  # m: a chain whose every z is below this is drawn in the x-y plane
#: Pixels added on every side of a legend's box for what its frame's edge and antialiasing
#: draw beyond it (checked when the scene is first drawn)
_FOOTPRINT_PAD_PX = 4
#: Most patches of pixels kept per legend (what it drew over which pixels), about 12 kB each
_LEGEND_CACHE = 16


def seconds(t: float) -> str:
    """A time to the digits it needs: three significant ones below 1 s (``0.0008``,
    ``0.0439``), hundredths above (``1.27``, ``47.60``).

    >>> seconds(0.0008), seconds(0.04387), seconds(1.2651), seconds(0.0)
    ('0.0008', '0.0439', '1.27', '0')
    """
    return f"{t:.3g}" if abs(t) < 1 else f"{t:.2f}"


def end_note(run: StoredRun) -> str:
    """What a panel says once ``run`` has ended before the others: when it diverged, or
    ended (a shorter run, or a file that does not say)."""
    if run.diverged_at is not None:
        return f"diverged at {seconds(run.diverged_at)} s"
    return f"run ended at {seconds(float(run.t[-1]))} s"


def frame_count(horizon: float, fps: float, speed: float) -> float:
    """K, the number of frames ``t_k = speed k / fps`` up to ``horizon`` (s), as a float (it
    may exceed any array: callers check it before :func:`frame_times`)."""
    check_positive("frame_times", horizon=horizon, fps=fps, speed=speed)
    return float(np.floor(horizon * fps / speed + 1e-9)) + 1


def frame_times(horizon: float, fps: float, speed: float) -> np.ndarray:
    """``t_k = speed k / fps`` for every frame up to ``horizon`` (s), shape (K,)."""
    return np.arange(int(frame_count(horizon, fps, speed))) * (speed / fps)


def chain_at(run: StoredRun, times: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """The drawn chain at ``times`` (K,) for joint angles ``angles`` (N+1, n) sampled at
    ``run.t``: shape (K, 3, n+1), m."""
    times = np.asarray(times, dtype=float)
    q = np.column_stack([np.interp(times, run.t, angles[:, j]) for j in range(angles.shape[1])])
    flat = np.asarray(run.points.map(times.size)(q.T, run.p))  # (3, (n+1) K), frame-major
    return flat.reshape(3, times.size, -1).transpose(1, 0, 2)


@dataclass(frozen=True)
class _Panel:
    arm: object
    ghost: object
    trail: object
    ended: object
    legend: object


class ArmScene:
    """A figure with one panel per run; :meth:`frame` poses every arm at frame ``k``.

    Parameters
    ----------
    runs : list of StoredRun
        Drawn side by side, left to right, with shared axis limits.
    times : ndarray (K,)
        Simulated time of each frame (s), see :func:`frame_times`.
    speed : float
        Simulated seconds per second of playback (shown in the readout).
    """

    def __init__(self, runs: list[StoredRun], times: np.ndarray, speed: float = 1.0):
        self.times, self.speed, self.runs = np.asarray(times, dtype=float), speed, runs
        self.arms = [chain_at(r, self.times, r.q) for r in runs]
        self.ghosts = [chain_at(r, self.times, r.q_ref) for r in runs]
        every = np.concatenate([np.concatenate([a, g], axis=2) for a, g in zip(self.arms, self.ghosts)], axis=2)
        self.planar = bool(np.all(np.abs(every[:, 2, :]) < _PLANAR_TOL))
        self.fig = plt.figure(figsize=(PANEL_PX * len(runs) / DPI, (PANEL_PX + TITLE_PX) / DPI),
                              dpi=DPI)
        self.readout = self.fig.text(0.01, 1 - 0.5 * TITLE_PX / (PANEL_PX + TITLE_PX), "",
                                     va="center", family="monospace", fontsize=11)
        limits = self._limits(every)
        self.panels = [self._panel(i, run, limits) for i, run in enumerate(runs)]
        self._still = None
        self._legends = [p.legend for p in self.panels]
        self._legend_boxes: list = []

    def _limits(self, every: np.ndarray) -> np.ndarray:
        """(3, 2): a cube centred on everything drawn, 10 % wider than its largest span."""
        lo, hi = every.min(axis=(0, 2)), every.max(axis=(0, 2))
        half = 0.55 * max(float((hi - lo).max()), 1e-3)
        centre = (lo + hi) / 2
        return np.column_stack([centre - half, centre + half])

    def _panel(self, i: int, run: StoredRun, limits: np.ndarray) -> _Panel:
        width, height = 1 / len(self.runs), PANEL_PX / (PANEL_PX + TITLE_PX)
        # a 3-D box needs room on the right for its z label, a planar one on the left for y
        left, span = (0.17, 0.78) if self.planar else (0.04, 0.80)
        rect = [(i + left) * width, 0.13 * height, span * width, 0.74 * height]
        if self.planar:
            ax = self.fig.add_axes(rect)
            ax.set(xlim=limits[0], ylim=limits[1], xlabel="x (m)", ylabel="y (m)")
            ax.set_aspect("equal", adjustable="box")
            ax.grid(alpha=0.3)
            ax.plot([0], [0], "ks", ms=7, zorder=5)
            line = lambda **kw: ax.plot([], [], **kw)[0]  # noqa: E731
        else:
            ax = self.fig.add_axes(rect, projection="3d", proj_type="ortho")
            ax.set(xlim=limits[0], ylim=limits[1], zlim=limits[2], xlabel="x (m)",
                   ylabel="y (m)", zlabel="z (m)")
            ax.set_box_aspect((1, 1, 1))
            ax.view_init(elev=25, azim=-55)
            ax.plot([0], [0], [0], "ks", ms=7)
            line = lambda **kw: ax.plot([], [], [], **kw)[0]  # noqa: E731
        # at the top of the panel, inside the plot and over no ticks, planar or 3-D
        note = ax.text2D if not self.planar else ax.text
        note = note(0.98, 0.97, "", transform=ax.transAxes, ha="right", va="top", fontsize=8,
                    color="#a01010", fontweight="bold", zorder=10,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8})
        title = f"{controller_title(run.controller)}, case {run.case}"
        ax.set_title(title if run.reading == "paper" else f"{title}\n[{run.reading}]", fontsize=10)
        hue = color(run.controller)
        ghost = line(color="0.5", lw=6, alpha=0.3, solid_capstyle="round", label="reference")
        trail = line(color=hue, lw=0.8, alpha=0.5)
        arm = line(color=hue, lw=3, marker="o", ms=5, mfc="white",
                   label=controller_title(run.controller))
        legend = ax.legend(loc="upper left", fontsize=7, framealpha=0.6)
        return _Panel(arm, ghost, trail, note, legend)

    @property
    def frames(self) -> int:
        return self.times.size

    def _set(self, artist, xyz: np.ndarray) -> None:
        if self.planar:
            artist.set_data(xyz[0], xyz[1])
        else:
            artist.set_data_3d(xyz[0], xyz[1], xyz[2])

    def _moving(self) -> list:
        return [self.readout] + [a for p in self.panels
                                 for a in (p.ghost, p.trail, p.arm, p.ended, p.legend)]

    def _pose(self, k: int) -> None:
        """Set every moving artist to frame ``k``."""
        t = self.times[k]
        rate = "real time" if self.speed == 1 else f"{self.speed:g} x real time"
        self.readout.set_text(f"t = {t:6.2f} s   ({rate})")
        for panel, run, arm, ghost in zip(self.panels, self.runs, self.arms, self.ghosts):
            self._set(panel.arm, arm[k])
            self._set(panel.ghost, ghost[k])
            self._set(panel.trail, arm[: k + 1, :, -1].T)
            done = t > run.t[-1] + 1e-9
            panel.ended.set_text(end_note(run) if done else "")

    def _footprints(self, still: np.ndarray, drawn: np.ndarray) -> list | None:
        """Each legend's pixels as (rows, columns) slices of the frame: its box widened by
        :data:`_FOOTPRINT_PAD_PX` on every side; None unless every pixel drawing the legends
        changed (``still`` to ``drawn``) lies inside them."""
        height, width = still.shape[:2]
        renderer = self.fig.canvas.get_renderer()
        inside = np.zeros((height, width), dtype=bool)
        out = []
        for legend in self._legends:
            box = legend.get_window_extent(renderer)
            pad = _FOOTPRINT_PAD_PX
            rows = slice(max(0, height - int(np.ceil(box.y1)) - pad),
                         min(height, height - int(np.floor(box.y0)) + pad))
            cols = slice(max(0, int(np.floor(box.x0)) - pad), min(width, int(np.ceil(box.x1)) + pad))
            inside[rows, cols] = True
            out.append((rows, cols))
        changed = np.any(still != drawn, axis=2)
        return out if not np.any(changed & ~inside) else None

    def frame(self, k: int, blit_legends: bool = True) -> np.ndarray:
        """Frame ``k`` as RGB pixels (height, width, 3): :meth:`image` as an array."""
        return np.asarray(self.image(k, blit_legends))

    def image(self, k: int, blit_legends: bool = True):
        """Frame ``k`` as an RGB ``PIL.Image``: every arm, ghost and tip trail posed at
        ``t_k``, the readout updated. Only what moves is redrawn over the still parts.

        The legends are drawn over the moving lines, and drawing one changes only the pixels
        of its box (and a margin: checked when the scene is first drawn), each as a function
        of what was under it. So when the pixels under a legend are the same as in an earlier
        frame (no moving artist touched them, or the same trail did), the legend is not drawn
        again: the pixels it gave then are copied. The frame is the same, bit for bit, as
        drawing everything (``blit_legends=False``, for tests).
        """
        canvas = self.fig.canvas
        if self._still is None:  # the axes, grids, labels and base, drawn once
            for artist in self._moving():
                artist.set_animated(True)
            canvas.draw()
            self._still = canvas.copy_from_bbox(self.fig.bbox)
            still = np.asarray(canvas.buffer_rgba()).copy()
            for legend in self._legends:
                self.fig.draw_artist(legend)
            drawn = np.asarray(canvas.buffer_rgba()).copy()
            self._legend_boxes = self._footprints(still, drawn)
            self._drawn = [{} if self._legend_boxes is None else
                           {still[r, c].tobytes(): drawn[r, c].copy()}
                           for r, c in self._legend_boxes or [None] * len(self._legends)]
        self._pose(k)
        canvas.restore_region(self._still)
        copied = []  # (rows, cols, the pixels under the legend, the pixels it gives)
        for artist in self._moving():
            if blit_legends and self._legend_boxes is not None and artist in self._legends:
                i = self._legends.index(artist)
                rows, cols = self._legend_boxes[i]
                under = np.asarray(canvas.buffer_rgba())[rows, cols].copy()
                known = self._drawn[i].get(under.tobytes())
                if known is not None:
                    copied.append((rows, cols, under, known))
                    continue
                self.fig.draw_artist(artist)
                if len(self._drawn[i]) >= _LEGEND_CACHE:
                    self._drawn[i].pop(next(iter(self._drawn[i])))
                self._drawn[i][under.tobytes()] = np.asarray(canvas.buffer_rgba())[rows, cols].copy()
                continue
            self.fig.draw_artist(artist)
        pixels = np.asarray(canvas.buffer_rgba())
        if any(not np.array_equal(pixels[r, c], under) for r, c, under, _ in copied):
            return self.image(k, blit_legends=False)  # drawn over after its turn: draw it all
        for rows, cols, _, known in copied:  # into the canvas: the next frame restores it
            pixels[rows, cols] = known
        height, width = pixels.shape[:2]
        return Image.frombuffer("RGBA", (width, height), pixels, "raw", "RGBA", 0, 1).convert("RGB")

    def close(self) -> None:
        plt.close(self.fig)
