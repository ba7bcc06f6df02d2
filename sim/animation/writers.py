"""Writing the arm's animation to a file: GIF (Pillow), MP4 (ffmpeg) or an HTML player.

``plan_animation`` checks everything that can be wrong before a frame is drawn (the
format, an ffmpeg for MP4, the memory a GIF or HTML file holds); ``write_animation``
draws and writes atomically. Playback is real time by default: frame ``k`` shows
``t_k = speed k / fps`` (:func:`sim.animation.scene.frame_times`) and is shown for
``1 / fps`` s. A GIF's frame delays are whole hundredths of a second (and browsers play
delays under two hundredths as ten), so a GIF runs at ``100 / d`` fps with
``d = max(2, round(100 / fps))``, and its frames are timed at that rate.
"""
from __future__ import annotations

import base64
import html
import io
import json
import shutil
import string
from dataclasses import dataclass
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib import animation
from PIL import Image

from sim.animation.scene import DPI, PANEL_PX, TITLE_PX, ArmScene, frame_times
from sim.checks import check_positive
from sim.outputs import atomic_path
from sim.study.results import StoredRun

__all__ = ["FORMATS", "AnimationPlan", "plan_animation", "write_animation", "find_ffmpeg",
           "HELD_BYTES"]

FORMATS = (".gif", ".mp4", ".html")
#: GIF and HTML files are assembled in memory: at most this many bytes of frames (one byte
#: per pixel for a GIF's palette images); MP4 frames stream to ffmpeg.
HELD_BYTES = 1_000_000_000
_PLAYER = Path(__file__).with_name("player.html")


def find_ffmpeg() -> str | None:
    """The ffmpeg of the ``imageio-ffmpeg`` wheel (``pip install 'armctl[mp4]'``), else one
    on the PATH, else None."""
    try:
        import imageio_ffmpeg
    except ImportError:
        return shutil.which("ffmpeg")
    return imageio_ffmpeg.get_ffmpeg_exe()


@dataclass(frozen=True)
class AnimationPlan:
    """What will be written: the file, the frame times (s), the playback rate (frames/s),
    the speed (simulated s per s) and the frame size in pixels."""

    path: Path
    times: np.ndarray
    fps: float
    speed: float
    size: tuple[int, int]

    @property
    def frames(self) -> int:
        return self.times.size


def _gif_fps(fps: float) -> float:
    return 100.0 / max(2, round(100.0 / fps))


def plan_animation(runs: list[StoredRun], path: Path, fps: float = 20.0, speed: float = 1.0) -> AnimationPlan:
    """Check the request and plan the frames; ValueError names what is wrong and how to fix it."""
    check_positive("animation", fps=fps, speed=speed)
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"--out {path}: the file must end in one of {list(FORMATS)}")
    if suffix == ".mp4" and find_ffmpeg() is None:
        raise ValueError(f"--out {path}: an MP4 needs ffmpeg: pip install 'armctl[mp4]' "
                         "(imageio-ffmpeg ships one) or put ffmpeg on the PATH")
    if not runs:
        raise ValueError("no runs to animate")
    played = _gif_fps(fps) if suffix == ".gif" else fps
    times = frame_times(max(float(r.t[-1]) for r in runs), played, speed)
    size = (PANEL_PX * len(runs), PANEL_PX + TITLE_PX)
    held = times.size * size[0] * size[1]
    if suffix != ".mp4" and held > HELD_BYTES:
        limit = HELD_BYTES // (size[0] * size[1])
        raise ValueError(f"--fps/--speed: {times.size} frames of {size[0]}x{size[1]} px exceed the "
                         f"{limit} a {suffix[1:].upper()} file holds in memory; raise --speed, lower "
                         "--fps or write an .mp4")
    return AnimationPlan(path, times, played, speed, size)


def _rgb(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


class _GifWriter(animation.AbstractMovieWriter):
    """An animated GIF through Pillow, every frame mapped to the first frame's palette
    (stable colours; Pillow then stores each frame as its difference to the last)."""

    def setup(self, fig, outfile, dpi=None):
        super().setup(fig, outfile, dpi)
        self._frames = []

    def grab_frame(self, **savefig_kwargs):
        image = Image.fromarray(_rgb(self.fig))
        if not self._frames:
            self._frames.append(image.quantize(colors=255, method=Image.Quantize.MEDIANCUT))
        else:
            self._frames.append(image.quantize(palette=self._frames[0], dither=Image.Dither.NONE))

    def finish(self):
        first, *rest = self._frames
        first.save(self.outfile, format="GIF", save_all=True, append_images=rest, loop=0,
                   duration=round(1000 / self.fps))


class _HtmlWriter(animation.AbstractMovieWriter):
    """One self-contained HTML file: the frames as PNG data URIs and a small player
    (play/pause, a slider; real time by the wall clock); no request to any server."""

    def __init__(self, fps, title: str, caption: str):
        super().__init__(fps=fps)
        self.title, self.caption = title, caption

    def setup(self, fig, outfile, dpi=None):
        super().setup(fig, outfile, dpi)
        self._frames = []

    def grab_frame(self, **savefig_kwargs):
        buffer = io.BytesIO()
        self.fig.savefig(buffer, format="png", dpi=self.dpi)
        self._frames.append("data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode())

    def finish(self):
        width, height = self.frame_size
        page = string.Template(_PLAYER.read_text()).substitute(
            title=html.escape(self.title), caption=html.escape(self.caption), width=width,
            height=height, last=len(self._frames) - 1, fps=repr(float(self.fps)),
            frames=json.dumps(self._frames))
        Path(self.outfile).write_text(page, encoding="utf-8")


def _title(runs: list[StoredRun]) -> str:
    cases = ", ".join(dict.fromkeys(r.case for r in runs))
    return f"{runs[0].model}: case {cases}, " + ", ".join(r.controller for r in runs)


def write_animation(runs: list[StoredRun], plan: AnimationPlan, progress=None) -> AnimationPlan:
    """Draw ``plan.frames`` frames of ``runs`` side by side into ``plan.path`` (atomically);
    ``progress(1)`` after each frame. Returns the plan."""
    scene = ArmScene(runs, plan.times, plan.speed)
    suffix = plan.path.suffix.lower()
    caption = (f"{plan.frames} frames at {plan.fps:g} frames/s, {plan.speed:g} x real time; the "
               "grey ghost is the reference pose, the thin line the tip's path.")
    writers = {".gif": lambda: _GifWriter(fps=plan.fps),
               ".mp4": lambda: animation.FFMpegWriter(fps=plan.fps, codec="h264"),
               ".html": lambda: _HtmlWriter(plan.fps, _title(runs), caption)}
    writer = writers[suffix]()
    try:
        with mpl.rc_context({"animation.ffmpeg_path": find_ffmpeg() or "ffmpeg"}), \
                atomic_path(plan.path) as tmp, writer.saving(scene.fig, str(tmp), DPI):
            for k in range(plan.frames):
                scene.draw(k)
                writer.grab_frame()
                if progress is not None:
                    progress(1)
    finally:
        scene.close()
    return plan
