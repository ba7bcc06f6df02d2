"""``python -m sim.compare``: the paper's study on the generated model, with verdicts.

Runs ISMC, OISMC and LQRT on Cases I-III, prints Table 2, Appendix III and IV
(ours beside the paper's), the claims table and, for several readings, their
distance to the paper; writes ``results.json``, trajectories and figures.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from sim.cli.args import (Parser, add_hardware, hardware_profile, one_line_warnings,
                          positive_float, positive_int, settings_and_model)
from sim.controllers import registry
from sim.scenarios import CASE_NAMES
from sim.study.report import format_study
from sim.study.variants import VARIANTS, resolve_variant

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    controllers = list(registry())
    parser = Parser(
        prog="python -m sim.compare",
        description="Reproduce the paper's ISMC / OISMC / LQRT comparison on the generated model.")
    parser.add_argument("--case", nargs="+", default=list(CASE_NAMES), choices=CASE_NAMES,
                        metavar="CASE", help=f"cases to run, from {list(CASE_NAMES)} (default all)")
    parser.add_argument("--controller", nargs="+", default=controllers, choices=controllers,
                        metavar="NAME", help=f"controllers, from {controllers} (default all)")
    parser.add_argument("--variant", nargs="+", default=["paper"], metavar="NAME",
                        help=f"readings of the paper, from {sorted(VARIANTS)}, joined with '+' "
                             "to combine, or 'all' (default: paper)")
    parser.add_argument("--model", default="arm2", help="generated model folder (default arm2)")
    parser.add_argument("--duration", type=positive_float("--duration"), default=10.0,
                        help="simulated time in s (default 10)")
    parser.add_argument("--dt", type=positive_float("--dt"), default=1e-4,
                        help="control step and RK4 step in s (default 1e-4)")
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="output directory (default results/)")
    parser.add_argument("--no-plots", action="store_true", help="skip the figures")
    parser.add_argument("--vm", action="store_true",
                        help="use the CasADi virtual machine instead of compiled C")
    parser.add_argument("--save-every", type=positive_int("--save-every"), default=1,
                        metavar="N", help="keep every N-th sample in the trajectory files "
                                          "(default 1; the measures always use every step)")
    add_hardware(parser)
    return parser


def _variants(parser, names: list[str]) -> list:
    if names == ["all"]:
        names = list(VARIANTS)
    try:
        return [resolve_variant(n) for n in dict.fromkeys(names)]
    except ValueError as err:
        parser.error(f"argument --variant: {err}")


def _uniq(values: list[str]) -> list[str]:
    return list(dict.fromkeys(values))


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    variants = _variants(parser, args.variant)
    if args.dt > args.duration:
        parser.error(f"argument --dt: {args.dt} s must not exceed --duration {args.duration} s")
    settings, model = settings_and_model(parser, args)
    cases, controllers = _uniq(args.case), _uniq(args.controller)
    for v in variants:
        if v.linearisation == "appendix-ii" and model.n != 2:
            parser.error(f"argument --variant: {v.name} uses Appendix II, which exists only for "
                         f"the 2-link arm, not {model.name}")
    profile = hardware_profile(parser, args.hardware, model.n, settings.dt)
    with one_line_warnings():
        return _run(args, model, settings, variants, cases, controllers, profile)


def _run(args, model, settings, variants, cases, controllers, profile) -> int:
    from sim.outputs import write_json
    from sim.study.results import run_record, study_results, trajectory_name
    from sim.study.runner import run_study
    from sim.study.trajectory_file import TrajectoryFile

    start = time.perf_counter()
    records, backends = [], set()
    for variant in variants:
        files = {}

        def sinks(scenario, controller):
            name = trajectory_name(scenario.name, controller, variant.name)
            files[(scenario.name, controller)] = (name, TrajectoryFile(
                args.out / name, scenario, model.n, with_command=not profile.is_ideal))
            return files[(scenario.name, controller)][1]

        for result in run_study(model, cases, controllers, variant, settings,
                                mode="vm" if args.vm else "auto", hardware=profile,
                                save_every=args.save_every, sinks=sinks):
            name, file = files.pop((result.case, result.controller))
            if result.completed:
                file.close()
            else:
                file.discard()
                name = None
            records.append(run_record(result, name))
            backends.add(result.backend)
    elapsed = time.perf_counter() - start

    data = study_results(model, settings, variants, cases, controllers, records, sorted(backends),
                         hardware=profile, save_every=args.save_every)
    write_json(args.out / "results.json", data)
    print(format_study(data, [v.name for v in variants], elapsed))
    if not args.no_plots:
        from sim.study.plots import write_figures  # matplotlib only when figures are wanted

        for v in variants:
            print(f"\nfigures ({v.name}): " + ", ".join(write_figures(args.out, data, v.name)))
    print(f"\nresults: {args.out / 'results.json'}")
    return 0
