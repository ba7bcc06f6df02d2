"""``python -m sim.compare``: the paper's study on the generated model, with verdicts.

Runs ISMC, OISMC and LQRT on Cases I-III, prints Table 2, Appendix III and IV
(ours beside the paper's), the claims table and, for several readings, their
distance to the paper; writes ``results.json``, trajectories and figures.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from armctl.base.command import Parser, one_line_warnings
from sim.cli.options import (add_hardware, add_output_arguments, hardware_profile,
                             settings_and_model, variants_or_exit)
from armctl.base.argtypes import positive_float, positive_int
from armctl.base.output_folder import OutputFolder, human_bytes
from sim.cli.progress import progress_bar
from sim.controllers import names
from sim.core.scenarios import CASE_NAMES
from sim.study.report import format_study
from sim.study.variants import VARIANTS

__all__ = ["main"]


def _parser(prog: str) -> argparse.ArgumentParser:
    controllers = names()
    parser = Parser(
        prog=prog,
        description="Reproduce the paper's ISMC / OISMC / LQRT comparison on the generated model.")
    parser.add_argument("--case", nargs="+", default=list(CASE_NAMES), choices=CASE_NAMES,
                        metavar="CASE", help=f"cases to run, from {list(CASE_NAMES)} (default all)")
    parser.add_argument("--controller", nargs="+", default=controllers, choices=controllers,
                        metavar="NAME", help=f"controllers, from {controllers} (default all)")
    parser.add_argument("--variant", nargs="+", default=["paper"], metavar="NAME",
                        help=f"readings of the paper, from {sorted(VARIANTS)}, joined with '+' "
                             "to combine, or 'all' (default: paper)")
    parser.add_argument("--model", default="arm2",
                        help="generated model: a name under generated/ or a folder path (default arm2)")
    parser.add_argument("--duration", type=positive_float("--duration"), default=10.0,
                        help="simulated time in s (default 10)")
    parser.add_argument("--dt", type=positive_float("--dt"), default=1e-4,
                        help="control step and RK4 step in s (default 1e-4)")
    add_output_arguments(parser, Path("results"), "figures")
    parser.add_argument("--save-every", type=positive_int("--save-every"), default=1,
                        metavar="N", help="keep every N-th sample in the trajectory files "
                                          "(default 1; the measures always use every step)")
    add_hardware(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def _uniq(values: list[str]) -> list[str]:
    return list(dict.fromkeys(values))


def main(argv=None, prog: str = "python -m sim.compare") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    settings, model = settings_and_model(parser, args)
    variants = variants_or_exit(parser, args.variant, model)
    if "points" not in model.functions:  # the trajectory files carry the kinematics
        parser.error(f"argument --model: {model.name} has no generated 'points' (its "
                     "kinematics); derive it again with this armctl")
    cases, controllers = _uniq(args.case), _uniq(args.controller)
    profile = hardware_profile(parser, args.hardware, model.n, settings.dt)
    projected = _projected_bytes(settings, args.save_every, model.n, not profile.is_ideal,
                                 len(variants) * len(cases) * len(controllers), len(variants))
    folder = OutputFolder(parser, "--out", args.out, "sim.compare", projected,
                          hint="keep fewer samples with --save-every, or simulate less")
    print(f"armctl: writing about {human_bytes(projected)} into {args.out}")
    with one_line_warnings(), folder as out:
        status = _run(args, out, model, settings, variants, cases, controllers, profile,
                      folder.stop_point)
    print(f"results: {args.out / 'results.json'}")
    return status


#: Figures, animation and report page per reading, beside the trajectories (an allowance).
_FIGURE_BYTES = 16_000_000


def _projected_bytes(settings, save_every: int, n: int, with_command: bool, runs: int,
                     readings: int) -> int:
    """What the study will write: every run's trajectory file, and the figures."""
    from sim.engine.backends import saved_counts
    from sim.study.results import trajectory_bytes

    samples, torques = saved_counts(0, settings.steps, save_every)
    return runs * trajectory_bytes(samples + 1, torques, n, with_command) + \
        readings * _FIGURE_BYTES


def _run(args, out, model, settings, variants, cases, controllers, profile, stop_point) -> int:
    from sim.cli.report import write_report
    from sim.core.outputs import write_json
    from sim.study.results import run_record, study_results, trajectory_about, trajectory_name
    from sim.study.runner import run_study
    from sim.study.results import TrajectoryFile

    start = time.perf_counter()
    records, backends = [], set()
    bar = progress_bar(len(variants) * len(cases) * len(controllers), "run", quiet=args.quiet)
    try:
        for variant in variants:
            files = {}

            def sinks(scenario, controller):
                name = trajectory_name(scenario.name, controller, variant.name)
                about = trajectory_about(scenario.name, controller, variant.name, model)
                file = TrajectoryFile(out / name, scenario, model.n,
                                      with_command=not profile.is_ideal, about=about)
                files[(scenario.name, controller)] = (name, file)

                def sink(*rows):  # chunk by chunk, in the run's thread: a signal ends it here
                    stop_point()
                    file(*rows)
                return sink

            for result in run_study(model, cases, controllers, variant, settings,
                                    mode="vm" if args.vm else "auto", hardware=profile,
                                    save_every=args.save_every, sinks=sinks, progress=bar.update):
                name, file = files.pop((result.case, result.controller))
                file.close()  # a run that diverged keeps its samples up to the divergence
                records.append(run_record(result, name))
                backends.add(result.backend)
    finally:
        bar.close()
    elapsed = time.perf_counter() - start

    data = study_results(model, settings, variants, cases, controllers, records, sorted(backends),
                         hardware=profile, save_every=args.save_every)
    write_json(out / "results.json", data)
    print(format_study(data, [v.name for v in variants], elapsed))
    written = json.loads((out / "results.json").read_text())  # the page shows the file
    lines = write_report(out, written, plots=not args.no_plots, quiet=args.quiet)
    print("\n" + "\n".join(line.replace(str(out), str(args.out)) for line in lines))
    return 0
