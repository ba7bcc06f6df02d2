"""``python -m sim.compare``: the paper's study on the generated model, with verdicts.

Runs the laws (the paper's three on its arms, every registered law on any other, each
checked for stability first) on Cases I-III, prints Table 2, Appendix III and IV (ours
beside the paper's), the claims table and, for several readings, their distance to the
paper; writes ``results.json``, trajectories, figures and ``report.html``.
"""
from __future__ import annotations

import argparse
import contextlib
from pathlib import Path

from armctl.base.argtypes import positive_int
from armctl.base.command import Parser, one_line_warnings
from armctl.base.output_folder import OutputFolder, human_bytes
from sim.cli.options import (
    add_force,
    add_options,
    add_output_arguments,
    cases_or_exit,
    controllers_of,
    hardware_profile,
    readings_or_exit,
    refuse_unstable,
    settings_and_model,
    typed_reading_flag,
)
from sim.cli.preflight import refuse_idle_profile
from sim.cli.progress import frame_bar, progress_bar

__all__ = ["main"]


def _parser(prog: str) -> argparse.ArgumentParser:
    parser = Parser(
        prog=prog,
        description="Reproduce the paper's ISMC / OISMC / LQRT comparison on the generated model.")
    add_options(parser, "case", "scenario", "controller", "readings", "model", "duration", "dt")
    add_output_arguments(parser, Path("results"), "figures")
    parser.add_argument("--save-every", type=positive_int("--save-every"), default=1,
                        metavar="N", help="keep every N-th sample in the trajectory files "
                                          "(default 1; the measures always use every step)")
    add_options(parser, "hardware", "feedforward", "quiet")
    add_force(parser)
    return parser


def main(argv=None, prog: str = "python -m sim.compare") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    settings, model = settings_and_model(parser, args)
    settings, scenarios, cases = cases_or_exit(parser, args, argv, model)
    readings = readings_or_exit(parser, args.reading, model, typed_reading_flag(argv))
    if "points" not in model.functions:  # the trajectory files carry the kinematics
        parser.error(f"argument --model: {model.name} has no generated 'points' (its "
                     "kinematics); derive it again with this armctl")
    profile = hardware_profile(parser, args.hardware, model.n, settings.dt)
    refuse_idle_profile(parser, "--hardware", profile, settings)
    from sim.studies.paper.result import projected_bytes
    from sim.studies.paper.spec import PaperSpec

    spec = PaperSpec(model=args.model, cases=tuple(cases), controllers=controllers_of(args, model),
                     readings=tuple(v.name for v in readings), dt=settings.dt,
                     duration=settings.duration, hardware=profile, save_every=args.save_every,
                     mode="vm" if args.vm else "auto", feedforward=args.feedforward,
                     scenario_file=None if args.scenario is None else str(args.scenario))
    for reading in readings:
        refuse_unstable(parser, model, spec.controllers, reading, settings, profile, args.force,
                        spec.feedforward)
    projected = projected_bytes(spec, model.n, plots=not args.no_plots)
    folder = OutputFolder(parser, "--out", args.out, "sim.compare", projected,
                          hint="keep fewer samples with --save-every, or simulate less")
    print(f"armctl: writing about {human_bytes(projected)} into {args.out}")
    with one_line_warnings(), folder as out:
        status = _run(args, out, model, spec, folder.stop_point)
    print(f"results: {args.out / 'results.json'}")
    return status


def _run(args, out, model, spec, stop_point) -> int:
    from sim.studies.paper.drawn import RECORD
    from sim.studies.paper.report import format_study
    from sim.studies.paper.report_page import drawing_pool, write_report
    from sim.studies.paper.run import run

    # the drawing processes start now and import matplotlib while the laws are simulated,
    # unless there is nothing to draw or --out holds drawings that may be current (then
    # write_report starts them if some are not)
    early = not (args.no_plots or (args.out / RECORD).is_file())
    with drawing_pool() if early else contextlib.nullcontext() as pool:
        bar = progress_bar(spec.runs, "run", quiet=args.quiet)
        try:
            result = run(spec, out, model=model, progress=bar.update, stop_point=stop_point)
        finally:
            bar.close()
        result.write(out)
        data = result.as_json()  # the page shows what the file holds
        print(format_study(result.data, list(spec.readings), result.seconds))
        previous = args.out if args.out.is_dir() else None  # checked to be armctl's: its current
        lines = write_report(out, data, plots=not args.no_plots, frame_bar=frame_bar(args.quiet),
                             previous=previous, pool=pool)  # drawings are copied in, checked
    print("\n" + "\n".join(line.replace(str(out), str(args.out)) for line in lines))
    return 0
