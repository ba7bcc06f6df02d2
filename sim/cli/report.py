"""``python -m sim.report DIR``: rebuild ``DIR/report.html`` from ``DIR/results.json``.

Also (re)draws the figures and the Case I animation from the trajectory files in ``DIR``
(reading them, never simulating) unless ``--no-plots``. ``python -m sim.compare`` ends
with the same :func:`write_report`.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from sim.cli.animate import DEFAULT_FPS, render
from armctl.base.command import Parser
from armctl.base.output_folder import check_writable

__all__ = ["main", "write_report", "ANIMATED_CASE"]

ANIMATED_CASE = "I"


def _animation_name(variant: str) -> str:
    return "arm_case1.gif" if variant == "paper" else f"arm_case1_{variant}.gif"


def _animate_case(out: Path, results: dict, variant: str, quiet: bool) -> str | None:
    """Every completed run of Case I under ``variant``, side by side, into a GIF; its name."""
    from sim.animation.writers import plan_animation
    from sim.study.results import read_trajectory, trajectory_path

    files = [r["trajectory"] for r in results["runs"]
             if r["case"] == ANIMATED_CASE and r["variant"] == variant and r.get("trajectory")]
    if not files:
        return None
    runs = [read_trajectory(trajectory_path(out, f)) for f in files]
    name = _animation_name(variant)
    render(runs, plan_animation(runs, out / name, DEFAULT_FPS), quiet)
    return name


def write_report(out: Path, results: dict, plots: bool = True, quiet: bool = False) -> list[str]:
    """Draw the figures of every reading and the Case I animation of the first (when
    ``plots``), then write ``out/report.html``; returns lines that tell what was written."""
    from sim.study.report_page import variant_order, write_report_page

    out = Path(out)
    variants = variant_order(results)
    lines, figures, animation = [], [], None
    if plots:
        from sim.study.plots import write_figures  # matplotlib only when figures are wanted

        for v in variants:
            names = write_figures(out, results, v)
            figures.extend(names)
            lines.append(f"figures ({v}): " + ", ".join(names))
        animation = _animate_case(out, results, variants[0], quiet)
        if animation:
            lines.append(f"animation: {animation}")
    lines.append(f"report: {write_report_page(out, results, figures, animation)}")
    return lines


def main(argv=None, prog: str = "python -m sim.report") -> int:
    parser = Parser(
        prog=prog, description="Rebuild DIR/report.html (one self-contained page: tables, claims, "
                               "readings, figures, the Case I animation) from DIR/results.json.")
    parser.add_argument("dir", type=Path, metavar="DIR", help="a results folder of compare")
    parser.add_argument("--no-plots", action="store_true",
                        help="do not draw figures or the animation (tables and claims only)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    source = args.dir / "results.json"
    try:
        results = json.loads(source.read_text())
    except (OSError, ValueError) as err:
        parser.error(f"argument DIR: cannot read {source} ({err})")
    if not (isinstance(results, dict) and "runs" in results
            and "variants" in results.get("config", {})):
        parser.error(f"argument DIR: {source} is not the results.json of compare "
                     "(no runs or config.variants)")
    check_writable(parser, "DIR", args.dir)
    try:
        lines = write_report(args.dir, results, plots=not args.no_plots, quiet=args.quiet)
    except KeyError as err:  # a results.json of another version, or edited
        print(f"error: {source} has no {err} where the report needs one", file=sys.stderr)
        return 2
    except (OSError, ValueError, TypeError) as err:  # or a trajectory file it names
        print(f"error: {err}", file=sys.stderr)
        return 2
    print("\n".join(lines))
    return 0
