"""``python -m sim.readings``: every combination of the paper's readings, scored.

The search itself is :mod:`sim.studies.readings.run`; this module parses, validates, prints
the closest readings per controller, the claims under every reading and the gravity
floor, and writes ``results.json`` and ``readings_distance.png``.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from armctl.base.argtypes import positive_float
from armctl.base.command import Parser, one_line_warnings
from armctl.base.output_folder import OutputFolder, human_bytes
from armctl.base.words import listing
from sim.cli.options import add_options, add_output_arguments, check_settings
from sim.cli.progress import progress_bar
from sim.controllers import paper_names
from sim.core.model import ModelNotGeneratedError, StaleModelError
from sim.studies.common.readings import READINGS
from sim.studies.readings.spec import (
    DEFAULT_HORIZONS,
    GRAVITY,
    SEARCH_READINGS,
    SearchSettings,
)

__all__ = ["main"]


def _parser(prog: str) -> argparse.ArgumentParser:
    readings = sorted(set(READINGS) - {"paper"})
    parser = Parser(
        prog=prog,
        description="Score every combination of horizon, gravity convention and the paper's "
                    "ambiguous readings by its distance to the paper's tables.")
    add_options(parser, "model", model_help="generated model as printed (default arm2); the "
                "hanging and upright conventions use <model>_hanging and <model>_upright")
    parser.add_argument("--horizons", nargs="+", type=positive_float("--horizons"),
                        default=list(DEFAULT_HORIZONS), metavar="T",
                        help="horizons in s (default 10 15 ... 80); the longest is simulated")
    add_options(parser, "dt", "controller")
    parser.add_argument("--gravity", nargs="+", default=list(GRAVITY), choices=list(GRAVITY),
                        metavar="NAME",
                        help=f"gravity conventions, from {listing(GRAVITY, 'and')} (default all)")
    parser.add_argument("--reading", "--variant", dest="reading", nargs="+", default=list(SEARCH_READINGS), choices=readings,
                        metavar="NAME", help=f"readings to combine, from {listing(readings, 'and')} "
                                             f"(default {' '.join(SEARCH_READINGS)})")
    parser.add_argument("--top", type=int, default=10, help="closest readings shown per controller")
    add_output_arguments(parser, Path("results/readings"), "figure")
    add_options(parser, "quiet")
    return parser


def main(argv=None, prog: str = "python -m sim.readings") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    if args.top < 1:
        parser.error(f"argument --top: must be >= 1, got {args.top}")
    try:
        settings = SearchSettings(horizons=tuple(sorted(set(args.horizons))), dt=args.dt,
                                  controllers=tuple(dict.fromkeys(args.controller or paper_names())),
                                  gravity=tuple(dict.fromkeys(args.gravity)),
                                  readings=tuple(dict.fromkeys(args.reading)), top=args.top,
                                  model=args.model, mode="vm" if args.vm else "auto")
    except ValueError as err:
        parser.error(f"argument --horizons/--dt: {err}")
    check_settings(parser, settings.dt, settings.longest, "--horizons")
    from sim.studies.readings.run import load_convention

    for name in settings.gravity:  # every model is there and fresh before the long work
        try:
            model = load_convention(args.model, GRAVITY[name])
        except (ModelNotGeneratedError, StaleModelError, ValueError) as err:
            print(f"{parser.prog}: error: argument --model/--gravity {name}: {err}",
                  file=sys.stderr)  # returned, not raised: the callers of main see 2
            return 2
        if model.n != 2:
            parser.error(f"argument --model: the search scores distances to the paper's tables, "
                         f"which are for its 2-link arm; {model.name} has {model.n} links")
    _check_memory(parser, settings, model.n)
    folder = OutputFolder(parser, "--out", args.out, "sim.readings")
    with one_line_warnings(), folder as out:
        return _run(args, out, settings)


#: Most memory the search may hold (its runs measure every horizon from one trajectory).
MEMORY_BUDGET = 4_000_000_000


def _check_memory(parser, settings: SearchSettings, n: int) -> None:
    """Refuse, before any work, a longest horizon whose runs would not fit in
    :data:`MEMORY_BUDGET` (:func:`~sim.studies.readings.run.held_bytes`)."""
    from sim.studies.readings.run import held_bytes

    held = held_bytes(settings, n)
    if held > MEMORY_BUDGET:
        longest = math.floor(settings.longest * MEMORY_BUDGET / held)
        fits = f"horizons up to {longest:d} s at this --dt, or " if longest >= 1 else ""
        parser.error(f"argument --horizons: the longest, {settings.longest:g} s at --dt "
                     f"{settings.dt:g}, would hold about {human_bytes(held)} in memory (each "
                     f"run keeps its trajectory to measure every horizon); at most "
                     f"{human_bytes(MEMORY_BUDGET)}: {fits}a larger --dt")


def _run(args, out, settings: SearchSettings) -> int:
    from sim.studies.readings.report import format_search, write_figures
    from sim.studies.readings.run import run

    bars = []

    def progress(total: int):
        bars.append(progress_bar(total, "runs", quiet=args.quiet))
        return bars[-1].update

    try:
        result = run(settings, progress=progress)
    finally:
        for bar in bars:
            bar.close()
    result.write(out)
    data = result.data
    print(format_search(data))
    if not args.no_plots:
        print(f"\nfigure: {args.out / write_figures(out, data)[0]}")
    elapsed = result.seconds
    print(f"\nsearched in {elapsed:.1f} s; results: {args.out / 'results.json'}")
    return 0
