"""``python -m sim.animate RUN.npz [RUN.npz ...] --out FILE.gif|.mp4|.html``: the arm moving.

The runs (trajectory files of ``python -m sim.compare``) are drawn side by side, each with
its reference pose as a ghost, in real time unless ``--speed`` says otherwise; see
:mod:`sim.animation`.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from armctl.base.argtypes import positive_float
from armctl.base.command import Parser, one_line_warnings
from armctl.base.output_folder import check_output_file
from sim.cli.progress import progress_bar

__all__ = ["main"]

DEFAULT_FPS = 20.0


def _parser(prog: str) -> argparse.ArgumentParser:
    parser = Parser(
        prog=prog, description="Draw the arm moving, from the model's forward kinematics, for "
                               "one or more trajectory files side by side.")
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN.npz",
                        help="trajectory files written by compare (DIR/trajectories/*.npz)")
    parser.add_argument("--out", type=Path, required=True, metavar="FILE",
                        help="FILE.gif (Pillow), FILE.mp4 (ffmpeg) or FILE.html (plays offline)")
    parser.add_argument("--fps", type=positive_float("--fps"), default=DEFAULT_FPS,
                        help=f"frames per second of playback (default {DEFAULT_FPS:g}; a GIF "
                             "rounds its frame delay to whole hundredths of a second)")
    parser.add_argument("--speed", type=positive_float("--speed"), default=1.0,
                        help="simulated seconds per second of playback (default 1: real time)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def main(argv=None, prog: str = "python -m sim.animate") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    from sim.core.saved_runs import read_trajectory

    try:
        runs = [read_trajectory(path) for path in args.runs]
    except ValueError as err:
        parser.error(f"argument RUN.npz: {err}")
    try:
        from sim.animation.writers import plan_animation

        with one_line_warnings():  # a run that diverged is said on stderr
            plan = plan_animation(runs, args.out, args.fps, args.speed)  # checked before drawing
    except ValueError as err:
        parser.error(f"argument {err}")
    check_output_file(parser, "--out", args.out)
    if plan.fps != args.fps:
        print(f"note: a GIF's frame delays are whole hundredths of a second: {args.fps:g} frames/s "
              f"plays as {plan.fps:.4g} frames/s, timed to stay at {args.speed:g} x real time")
    from sim.animation.writers import write_animation

    bar = progress_bar(plan.frames, "frame", quiet=args.quiet, description="animation")
    try:
        write_animation(runs, plan, progress=bar.update)
    finally:
        bar.close()
    print(f"animation: {args.out} ({plan.frames} frames at {plan.fps:.4g} frames/s, "
          f"{plan.times[-1]:.2f} s simulated at {args.speed:g} x real time)")
    return 0
