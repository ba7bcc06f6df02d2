"""``python -m sim.tune``: tune OISMC's weights for least energy at ISMC's accuracy.

The problem and the robustness check are :mod:`sim.studies.tuning.run`, the optimiser
:mod:`sim.studies.tuning.optimiser`; this module parses, validates and reports.
"""
from __future__ import annotations

import math
from pathlib import Path

from armctl.base.argtypes import SEED_MAX, number, positive_int, seed, whole_number
from armctl.base.command import Parser, one_line_warnings
from armctl.base.output_folder import OutputFolder
from armctl.base.words import listing
from sim.cli.options import (
    add_options,
    cases_or_exit,
    hardware_profile,
    readings_or_exit,
    settings_and_model,
    typed_reading_flag,
)
from sim.cli.preflight import refuse_idle_profile
from sim.cli.progress import progress_bar

__all__ = ["main"]

from sim.studies.tuning.spec import MAX_POPSIZE, MAX_SAMPLES, TuningSpec


def main(argv=None, prog: str = "python -m sim.tune") -> int:
    parser = Parser(prog=prog, description="Tune OISMC's Q_o, R_o, delta_o for least energy at "
                                           "ISMC's MSE, or with --controller any law's design "
                                           "for least energy at its default design's MSE.")
    add_options(parser, "reading", "model")
    from sim.controllers import names

    parser.add_argument("--controller", choices=names(), default=None, metavar="NAME",
                        help=f"tune this law's design parameters (from {listing(names(), 'or')}) "
                             "at its default "
                             "design's MSE (default: OISMC's weights at ISMC's MSE, the "
                             "paper's question)")
    parser.add_argument("--mse-tolerance", type=number("--mse-tolerance", 0.0, 10.0), default=0.05,
                        metavar="F",
                        help="with --controller: how much above its default design's MSE the "
                             "tuned design may track, as a fraction (default 0.05)")
    parser.add_argument("--seed", type=seed(), default=0,
                        help=f"optimiser and sampling seed, 0 .. {SEED_MAX} (default 0)")
    parser.add_argument("--maxiter", type=positive_int("--maxiter"), default=40,
                        help="generations (default 40)")
    parser.add_argument("--popsize", type=whole_number("--popsize", 1, MAX_POPSIZE), default=8,
                        help=f"population per dimension, 1 .. {MAX_POPSIZE} (default 8)")
    add_options(parser, "scenario", "duration", "dt")
    parser.add_argument("--samples", type=whole_number("--samples", 0, MAX_SAMPLES), default=100,
                        help="perturbed plants for the robustness check (default 100, 0 to skip, "
                             f"at most {MAX_SAMPLES}: each one's results are held in memory)")
    add_options(parser, "out", out=Path("results/tune"))
    parser.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_options(parser, "hardware", "quiet")
    args = parser.parse_args(argv)
    settings, model = settings_and_model(parser, args)
    settings, _, _ = cases_or_exit(parser, args, argv, model)
    (reading,) = readings_or_exit(parser, [args.reading], model, typed_reading_flag(argv))
    hardware = hardware_profile(parser, args.hardware, model.n, settings.dt)
    refuse_idle_profile(parser, "--hardware", hardware, settings)
    spec = TuningSpec(model=args.model, reading=reading.name, seed=args.seed,
                      maxiter=args.maxiter, popsize=args.popsize, dt=settings.dt,
                      duration=settings.duration, samples=args.samples, hardware=hardware,
                      controller=args.controller, mse_tolerance=args.mse_tolerance,
                      scenario_file=None if args.scenario is None else str(args.scenario))
    folder = OutputFolder(parser, "--out", args.out, "sim.tune")
    with one_line_warnings(), folder as out:
        return _run(args, out, model, spec)


def _progress(maxiter: int, quiet: bool):
    """A bar over generations that shows the best feasible energy so far."""
    bar = progress_bar(maxiter, "generation", quiet=quiet)

    def update(generation: int, total: int, best: float) -> None:
        bar.update(generation - bar.n)
        bar.set_postfix_str("none feasible yet" if math.isinf(best) else f"best ECI {best:.6g}")
    return bar, update


def _run(args, out, model, spec) -> int:
    from sim.studies.tuning.report import format_tuning, write_figures
    from sim.studies.tuning.run import run

    bar, update = _progress(spec.maxiter, args.quiet)
    try:
        result = run(spec, model=model, progress=update)
    finally:
        bar.close()
    print(format_tuning(result))
    result.write(out)
    if not args.no_plots:
        print(f"figure: {args.out / write_figures(out, result)[0]}")
    print(f"results: {args.out / 'tune.json'} ({result.evaluations} evaluations, "
          f"{result.seconds:.0f} s)")
    return 0
