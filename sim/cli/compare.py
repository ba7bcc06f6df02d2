"""``python -m sim.compare``: the paper's study on the generated model, with verdicts.

Runs ISMC, OISMC and LQRT on Cases I-III, prints Table 2, Appendix III and IV
(ours beside the paper's), the claims table and, for several readings, their
distance to the paper; writes ``results.json``, trajectories and figures.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from sim.cli.args import add_output_arguments, one_line_warnings, positive_float
from sim.controllers import registry
from sim.engine.settings import SimulationSettings
from sim.model import ModelNotGeneratedError, StaleModelError, load_model
from sim.scenarios import CASE_NAMES
from sim.study.report import format_study
from sim.study.variants import VARIANTS, resolve_variant

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    controllers = list(registry())
    parser = argparse.ArgumentParser(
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
    add_output_arguments(parser, Path("results"), "figures")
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
    try:
        settings = SimulationSettings(dt=args.dt, duration=args.duration)
    except ValueError as err:
        parser.error(f"argument --duration/--dt: {err}")
    try:
        model = load_model(args.model)
    except (ModelNotGeneratedError, StaleModelError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    cases, controllers = _uniq(args.case), _uniq(args.controller)
    for v in variants:
        if v.linearisation == "appendix-ii" and model.n != 2:
            parser.error(f"argument --variant: {v.name} uses Appendix II, which exists only for "
                         f"the 2-link arm, not {model.name}")
    with one_line_warnings():
        return _run(args, model, settings, variants, cases, controllers)


def _run(args, model, settings, variants, cases, controllers) -> int:
    from sim.study.results import run_record, study_results, write_trajectory
    from sim.study.runner import run_study
    from sim.outputs import write_json

    start = time.perf_counter()
    records, backends = [], set()
    for variant in variants:
        for result in run_study(model, cases, controllers, variant, settings,
                                mode="vm" if args.vm else "auto"):
            name = write_trajectory(args.out, result) if result.completed else None
            records.append(run_record(result, name))
            backends.add(result.backend)
    elapsed = time.perf_counter() - start

    data = study_results(model, settings, variants, cases, controllers, records, sorted(backends))
    write_json(args.out / "results.json", data)
    print(format_study(data, [v.name for v in variants], elapsed))
    if not args.no_plots:
        from sim.study.plots import write_figures  # matplotlib only when figures are wanted

        for v in variants:
            print(f"\nfigures ({v.name}): " + ", ".join(write_figures(args.out, data, v.name)))
    print(f"\nresults: {args.out / 'results.json'}")
    return 0
