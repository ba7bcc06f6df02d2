"""``python -m sim.tune``: tune OISMC's weights for least energy at ISMC's accuracy.

The problem and the robustness check are :mod:`sim.extensions.tuning`, the optimiser
:mod:`sim.extensions.optimiser`; this module parses, validates and reports.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from armctl.base.argtypes import SEED_MAX, positive_float, positive_int, seed, whole_number
from armctl.base.command import Parser, one_line_warnings
from sim.cli.options import add_hardware, hardware_profile, settings_and_model, variants_or_exit
from armctl.base.output_folder import OutputFolder
from sim.cli.progress import progress_bar
from sim.core.scenarios import CASE_NAMES
from sim.study.variants import VARIANTS

__all__ = ["main"]

#: Largest population per dimension: a generation runs popsize x dimensions plants.
MAX_POPSIZE = 1000
#: Largest robustness check: its plants and their results are held in memory together;
#: python -m sim.robustness streams larger studies.
MAX_SAMPLES = 1_000_000


def main(argv=None, prog: str = "python -m sim.tune") -> int:
    parser = Parser(prog=prog, description="Tune OISMC's Q_o, R_o, delta_o for least energy at "
                                           "ISMC's MSE.")
    parser.add_argument("--variant", default="paper", help=f"reading of the paper, from {sorted(VARIANTS)}")
    parser.add_argument("--model", default="arm2",
                        help="generated model: a name under generated/ or a folder path (default arm2)")
    parser.add_argument("--seed", type=seed(), default=0,
                        help=f"optimiser and sampling seed, 0 .. {SEED_MAX} (default 0)")
    parser.add_argument("--maxiter", type=positive_int("--maxiter"), default=40,
                        help="generations (default 40)")
    parser.add_argument("--popsize", type=whole_number("--popsize", 1, MAX_POPSIZE), default=8,
                        help=f"population per dimension, 1 .. {MAX_POPSIZE} (default 8)")
    parser.add_argument("--duration", type=positive_float("--duration"), default=10.0,
                        help="simulated time in s (default 10)")
    parser.add_argument("--dt", type=positive_float("--dt"), default=1e-4,
                        help="control step in s (default 1e-4)")
    parser.add_argument("--samples", type=whole_number("--samples", 0, MAX_SAMPLES), default=100,
                        help="perturbed plants for the robustness check (default 100, 0 to skip, "
                             f"at most {MAX_SAMPLES}: each one's results are held in memory)")
    parser.add_argument("--out", type=Path, default=Path("results/tune"), help="output directory")
    parser.add_argument("--no-plots", action="store_true")
    add_hardware(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    settings, model = settings_and_model(parser, args)
    (variant,) = variants_or_exit(parser, [args.variant], model)
    hardware = hardware_profile(parser, args.hardware, model.n, settings.dt)
    folder = OutputFolder(parser, "--out", args.out, "sim.tune")
    with one_line_warnings(), folder as out:
        return _run(args, out, model, variant, settings, hardware)


def _progress(maxiter: int, quiet: bool):
    """A bar over generations that shows the best feasible energy so far."""
    bar = progress_bar(maxiter, "generation", quiet=quiet)

    def update(generation: int, total: int, best: float) -> None:
        bar.update(generation - bar.n)
        bar.set_postfix_str("none feasible yet" if math.isinf(best) else f"best ECI {best:.6g}")
    return bar, update


def _run(args, out, model, variant, settings, hardware) -> int:
    from sim.extensions.optimiser import optimise
    from sim.extensions.tuning import OISMCTuningProblem, robustness_check
    from sim.core.outputs import write_json

    start = time.perf_counter()
    problem = OISMCTuningProblem(model, variant, settings, hardware=hardware)
    bar, update = _progress(args.maxiter, args.quiet)
    try:
        result = optimise(problem.evaluate, problem.bounds, seed=args.seed, maxiter=args.maxiter,
                          popsize=args.popsize, progress=update, x0=problem.paper_x,
                          evaluate_many=problem.evaluate_many)
    finally:
        bar.close()
    n = model.n
    data = {"config": {"variant": variant.name, "seed": args.seed, "maxiter": args.maxiter,
                       "popsize": args.popsize, "dt": settings.dt, "duration": settings.duration,
                       "objective": "sum over cases I-III of total ECI (N^2 m^2 s)",
                       "constraint": "MSE of OISMC <= MSE of ISMC for every case and link",
                       "search": f"log10 of diag Q_o ({2 * n}), diag R_o ({n}), delta_o ({n})"},
            "evaluations": result.evaluations, "history": result.history, "feasible": result.x is not None}
    if result.x is None:
        print("no feasible weights found: OISMC never reached ISMC's MSE in every case")
    else:
        weights = problem.weights(result.x)
        data["weights"] = {k: v.tolist() for k, v in weights.items()}
        data["gains"] = problem.gains(result.x).tolist()
        data["nominal"] = problem.report(result.x)
        nominal = data["nominal"]
        saving_paper = 100 * (1 - nominal["oismc_tuned"]["eci_total"] / nominal["oismc_paper"]["eci_total"])
        saving_ismc = 100 * (1 - nominal["oismc_tuned"]["eci_total"] / nominal["ismc"]["eci_total"])
        data["saving_percent"] = {"vs_paper_oismc": saving_paper, "vs_ismc": saving_ismc,
                                  "paper_reported_oismc_vs_ismc": 3.6}
        if args.samples:
            data["robustness"] = robustness_check(problem, result.x, args.samples, args.seed)
        print(f"weights: Q_o = {np.round(weights['Q_o'], 4).tolist()}, "
              f"R_o = {np.round(weights['R_o'], 5).tolist()}, "
              f"delta_o = {np.round(weights['delta_o'], 4).tolist()}")
        links = ", ".join(f"link {i + 1}" for i in range(n))
        for label in ("ismc", "oismc_paper", "oismc_tuned"):
            r = nominal[label]
            print(f"{label:12s} total ECI {r['eci_total']:10.2f}   MSE per case ({links}): "
                  + "  ".join(f"{c}: " + ", ".join(f"{v:.3g}" for v in m)
                              for c, m in zip(CASE_NAMES, r["mse"])))
        print(f"energy saved: {saving_paper:.1f} % against the paper's OISMC, {saving_ismc:.1f} % "
              f"against ISMC (the paper reports 3.6 % for its OISMC against ISMC)")
        if args.samples:
            rob = data["robustness"]
            for label in ("oismc_paper", "oismc_tuned"):
                print(f"{args.samples} perturbed plants, {label}: MSE within ISMC's on "
                      f"{100 * rob[label]['fraction_mse_within_ismc']:.0f} % of them, median energy saving "
                      f"against ISMC {rob[label]['median_eci_saving_vs_ismc_percent']:.1f} %")
    data["seconds"] = time.perf_counter() - start
    write_json(out / "tune.json", data)
    if not args.no_plots:
        from sim.extensions.plots import write_tune_figure

        print(f"figure: {args.out / write_tune_figure(out, data)}")
    print(f"results: {args.out / 'tune.json'} ({result.evaluations} evaluations, {data['seconds']:.0f} s)")
    return 0

