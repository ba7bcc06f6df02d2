"""``python -m sim.report DIR``: rebuild ``DIR/report.html`` from ``DIR/results.json``.

Also draws the figures and the Case I animation from the trajectory files in ``DIR``
(reading them, never simulating) unless ``--no-plots``; those ``DIR`` holds already and
that are current (drawn from the same inputs by the same code, their bytes unchanged:
:mod:`sim.studies.paper.drawn`) are kept. ``python -m sim.compare`` ends
with the same :func:`sim.studies.paper.report_page.write_report`.
"""
from __future__ import annotations

import sys
from pathlib import Path

from armctl.base.bounded import BoundedReadError, read_json
from armctl.base.command import Parser
from armctl.base.output_folder import check_writable
from armctl.base.ownership import foreign_entry, marker_tool, write_marker
from sim.cli.progress import frame_bar

__all__ = ["main"]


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
        results = read_json(source)
    except OSError as err:
        parser.error(f"argument DIR: cannot read {source} ({err.strerror or err})")
    except BoundedReadError as err:  # too large, too deep, not JSON
        parser.error(f"argument DIR: cannot read {err}")
    if not (isinstance(results, dict) and isinstance(results.get("runs"), list)
            and results["runs"] and isinstance(results.get("config"), dict)
            and "variants" in results["config"]):
        parser.error(f"argument DIR: {source} is not the results.json of compare "
                     "(no runs, or no config.variants)")
    check_writable(parser, "DIR", args.dir)
    # a folder armctl can prove it wrote stays provably armctl's once the report is rebuilt
    # (its marker then vouches for the new report and drawings too), so that a later
    # ``compare --out DIR`` still replaces it; any other folder's marker is left as it is
    ours = foreign_entry(args.dir) is None and marker_tool(args.dir) is not None
    try:
        from sim.studies.paper.report_page import write_report

        lines = write_report(args.dir, results, plots=not args.no_plots,
                             frame_bar=frame_bar(args.quiet), previous=args.dir)
        if ours:
            write_marker(args.dir, marker_tool(args.dir))
    except KeyError as err:  # a results.json of another version, or edited
        print(f"error: {source} has no {err} where the report needs one", file=sys.stderr)
        return 2
    except (IndexError, AttributeError, TypeError) as err:  # a retyped or emptied field
        print(f"error: {source} is not the results.json of compare ({err})", file=sys.stderr)
        return 2
    except (OSError, ValueError) as err:  # or a trajectory file it names
        print(f"error: {err}", file=sys.stderr)
        return 2
    print("\n".join(lines))
    return 0
