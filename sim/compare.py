"""``python -m sim.compare``: the paper's study on the generated model, with verdicts.

Runs ISMC, OISMC and LQRT on Cases I-III, prints Table 2, Appendix III and IV
(ours beside the paper's), the claims table and, for several readings, their
distance to the paper; writes ``results.json``, trajectories and figures.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

from sim.claims import evaluate_claims
from sim.controllers import registry
from sim.engine import SimulationSettings
from sim.model import ModelNotGeneratedError, StaleModelError, load_model
from sim.paper import distance_to_paper, paper_tables
from sim.report import (format_appendix_iii, format_appendix_iv, format_claims, format_closest,
                        format_errors, format_gravity_floor, format_table2)
from sim.results import run_record, write_json, write_trajectory
from sim.scenarios import CASE_NAMES
from sim.scenarios import paper_cases
from sim.study import gravity_reference_eci, run_study
from sim.variants import VARIANTS, resolve_variant

__all__ = ["main"]


def _positive_float(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be finite and > 0, got {text!r}")
        return value
    return parse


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
    parser.add_argument("--duration", type=_positive_float("--duration"), default=10.0,
                        help="simulated time in s (default 10)")
    parser.add_argument("--dt", type=_positive_float("--dt"), default=1e-4,
                        help="control step and RK4 step in s (default 1e-4)")
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="output directory (default results/)")
    parser.add_argument("--no-plots", action="store_true", help="skip the figures")
    parser.add_argument("--vm", action="store_true",
                        help="use the CasADi virtual machine instead of compiled C")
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

    start = time.perf_counter()
    records, results = [], []
    for variant in variants:
        for result in run_study(model, cases, controllers, variant, settings,
                                backend="vm" if args.vm else "auto"):
            name = write_trajectory(args.out, result) if result.trajectory is not None else None
            records.append(run_record(result, name))
            results.append(result)
    elapsed = time.perf_counter() - start

    claims = [c for v in variants for c in evaluate_claims(records, v.name)]
    closest = {ctl: {v.name: distance_to_paper(records, ctl, v.name) for v in variants}
               for ctl in controllers} if model.n == 2 else {}
    data = {
        "config": {"model": model.name, "parameters": dict(zip(model.parameter_names, model.p.tolist())),
                   "cases": cases, "controllers": controllers,
                   "variants": {v.name: v.description for v in variants},
                   "dt": settings.dt, "duration": settings.duration, "steps": settings.steps,
                   "divergence_bound": settings.divergence_bound,
                   "integrator": "RK4 at the control step, zero-order hold on u",
                   "backend": sorted({r.backend for r in results}),
                   "versions": {"casadi": ca.__version__, "numpy": np.__version__},
                   "units": {"time": "s", "angle": "rad", "mse": "rad^2", "eci": "N^2 m^2 s",
                             "overshoot": "%", "undershoot": "%"}},
        "runs": records,
        "paper": paper_tables() if model.n == 2 else None,
        "claims": claims,
        "closest_reading": closest,
        "gravity_reference_eci": {
            v.name: {c: gravity_reference_eci(model, paper_cases(model.n, sine_start=v.sine_start)[c],
                                              settings) for c in cases} for v in variants[:1]},
    }
    write_json(args.out / "results.json", data)

    primary = variants[0].name
    sections = [f"armctl: {len(records)} runs on {model.name}, dt = {settings.dt:g} s, "
                f"{settings.duration:g} s, {sorted({r.backend for r in results})}, "
                f"simulated in {elapsed:.2f} s",
                format_table2(data, primary), format_appendix_iii(data, primary),
                format_appendix_iv(data, primary), format_gravity_floor(data, primary)]
    for v in variants:
        sections.append(format_claims([c for c in claims if c["variant"] == v.name]))
    if len(variants) > 1 and closest:
        sections.append(format_closest(closest))
    errors = format_errors(data)
    if errors:
        sections.append(errors)
    if not args.no_plots:
        from sim.plots import write_figures  # matplotlib only when figures are wanted

        for v in variants:
            figures = write_figures(args.out, data, v.name)
            sections.append(f"figures ({v.name}): " + ", ".join(figures))
    sections.append(f"results: {args.out / 'results.json'}")
    print("\n\n".join(sections))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
