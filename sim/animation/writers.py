"""Writing the arm's animation to a file: GIF (Pillow), MP4 (imageio-ffmpeg) or an HTML player.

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
import string
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from armctl.base.words import listing
from sim.animation.scene import (
    PANEL_PX,
    TITLE_PX,
    ArmScene,
    frame_count,
    frame_times,
    seconds,
)
from sim.controllers import title as controller_title
from sim.core.checks import check_positive
from sim.core.outputs import atomic_path
from sim.core.saved_runs import StoredRun

__all__ = ["FORMATS", "AnimationPlan", "plan_animation", "write_animation", "find_ffmpeg",
           "HELD_BYTES", "MAX_FRAMES", "FPS_RANGE"]

FORMATS = (".gif", ".mp4", ".html")
#: GIF and HTML files are assembled in memory: at most this many bytes of frames (one byte
#: per pixel for a GIF's palette images); MP4 frames stream to ffmpeg.
HELD_BYTES = 1_000_000_000
#: Most frames of an MP4 (about 14 h at 20 frames/s): the poses of every frame are computed
#: before drawing.
MAX_FRAMES = 1_000_000
#: Playback rates written (frames/s): a GIF frame lasts at most 655.35 s, and no screen
#: shows more than a few hundred frames a second.
FPS_RANGE = (0.01, 1000.0)
_PLAYER = Path(__file__).with_name("player.html")


def find_ffmpeg() -> str | None:
    """The ffmpeg that ``imageio-ffmpeg`` finds (its own binary, ``pip install 'armctl[mp4]'``,
    else ``$IMAGEIO_FFMPEG_EXE`` or one on the PATH), or None."""
    try:
        import imageio_ffmpeg
        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return None


@dataclass(frozen=True)
class AnimationPlan:
    """What will be written: the file, the frame times (s), the playback rate (frames/s),
    the speed (simulated s per s) and the frame size (width, height) in pixels."""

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
        raise ValueError(f"--out {path}: the file must end in {listing(FORMATS)}")
    if suffix == ".mp4" and find_ffmpeg() is None:
        raise ValueError(f"--out {path}: an MP4 needs ffmpeg: pip install 'armctl[mp4]' "
                         "(imageio-ffmpeg ships one)")
    if not runs:
        raise ValueError("no runs to animate")
    if not FPS_RANGE[0] <= fps <= FPS_RANGE[1]:
        raise ValueError(f"--fps: {fps!r} frames/s must be from {FPS_RANGE[0]:g} to "
                         f"{FPS_RANGE[1]:g}")
    played = _gif_fps(fps) if suffix == ".gif" else fps
    horizon = max(float(r.t[-1]) for r in runs)
    size = (PANEL_PX * len(runs), PANEL_PX + TITLE_PX)
    count = frame_count(horizon, played, speed)
    if suffix == ".mp4" and count > MAX_FRAMES:
        raise ValueError(f"--fps/--speed: {count:.4g} frames exceed the {MAX_FRAMES} an MP4 is "
                         "drawn from (their poses are computed at once); raise --speed or lower "
                         "--fps")
    if suffix != ".mp4" and count * size[0] * size[1] > HELD_BYTES:
        limit = HELD_BYTES // (size[0] * size[1])
        raise ValueError(f"--fps/--speed: {count:.0f} frames of {size[0]}x{size[1]} px exceed the "
                         f"{limit} a {suffix[1:].upper()} file holds in memory; raise --speed, lower "
                         "--fps or write an .mp4")
    for run in runs:
        if run.diverged_at is not None:
            warnings.warn(f"{controller_title(run.controller)} case {run.case} diverged at "
                          f"{seconds(run.diverged_at)} s: drawn up to there, then held",
                          stacklevel=2)
    return AnimationPlan(path, frame_times(horizon, played, speed), played, speed, size)


def _paletted(image: Image.Image, first: Image.Image | None) -> Image.Image:
    """The RGB ``image`` as a palette image: 255 colours by median cut for the first frame,
    that frame's palette for every later one (stable colours, small files)."""
    if first is None:
        return image.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    return image.quantize(palette=first, dither=Image.Dither.NONE)


class _Gif:
    """An animated GIF through Pillow, in one palette (Pillow then stores each frame as
    its difference to the last)."""

    def __init__(self, path: Path, plan: AnimationPlan, title: str, caption: str):
        self.path, self.delay, self.frames = path, round(1000 / plan.fps), []

    def add(self, image: Image.Image) -> None:
        self.frames.append(_paletted(image, self.frames[0] if self.frames else None))

    def close(self) -> None:
        first, *rest = self.frames
        first.save(self.path, format="GIF", save_all=True, append_images=rest, loop=0,
                   duration=self.delay)


class _Mp4:
    """H.264 in MP4 through imageio-ffmpeg's pipe to ffmpeg; frames stream, nothing is held."""

    def __init__(self, path: Path, plan: AnimationPlan, title: str, caption: str):
        import imageio_ffmpeg

        self.pipe = imageio_ffmpeg.write_frames(str(path), plan.size, fps=plan.fps, codec="libx264",
                                                macro_block_size=16, output_params=["-f", "mp4"])
        self.pipe.send(None)

    def add(self, image: Image.Image) -> None:
        self.pipe.send(np.asarray(image))

    def close(self) -> None:
        self.pipe.close()


class _Html:
    """One self-contained HTML file: the frames as PNG data URIs and a small player
    (play/pause, a slider; real time by the wall clock); no request to any server."""

    def __init__(self, path: Path, plan: AnimationPlan, title: str, caption: str):
        self.path, self.plan, self.title, self.caption, self.frames = path, plan, title, caption, []
        self.first = None

    def add(self, image: Image.Image) -> None:
        image = _paletted(image, self.first)
        self.first = self.first or image
        buffer = io.BytesIO()
        image.save(buffer, format="PNG")
        self.frames.append("data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode())

    def close(self) -> None:
        width, height = self.plan.size
        page = string.Template(_PLAYER.read_text()).substitute(
            title=html.escape(self.title), caption=html.escape(self.caption), width=width,
            height=height, last=len(self.frames) - 1, fps=repr(float(self.plan.fps)),
            frames=json.dumps(self.frames))
        self.path.write_text(page, encoding="utf-8")


_WRITERS = {".gif": _Gif, ".mp4": _Mp4, ".html": _Html}


def _title(runs: list[StoredRun]) -> str:
    cases = ", ".join(dict.fromkeys(r.case for r in runs))
    return f"{runs[0].model}: case {cases}, " + ", ".join(r.controller for r in runs)


def write_animation(runs: list[StoredRun], plan: AnimationPlan, progress=None) -> AnimationPlan:
    """Draw ``plan.frames`` frames of ``runs`` side by side into ``plan.path`` (atomically);
    ``progress(1)`` after each frame. Returns the plan."""
    caption = (f"{plan.frames} frames at {plan.fps:g} frames/s, {plan.speed:g} x real time; the "
               "grey ghost is the reference pose, the thin line the tip's path.")
    scene = ArmScene(runs, plan.times, plan.speed)
    try:
        with atomic_path(plan.path) as tmp:
            writer = _WRITERS[plan.path.suffix.lower()](tmp, plan, _title(runs), caption)
            for k in range(plan.frames):
                writer.add(scene.image(k))
                if progress is not None:
                    progress(1)
            writer.close()
    finally:
        scene.close()
    return plan
