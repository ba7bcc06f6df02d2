"""``python -m sim.robustness``: Monte Carlo robustness and chattering of the controllers.

The study itself is :mod:`sim.extensions.robustness` (and the boundary-layer sweep
:mod:`sim.extensions.boundary_layer`); this module parses, validates and reports.
"""
from __future__ import annotations

import argparse
import math
import time
from dataclasses import asdict
from pathlib import Path

from sim.cli.args import (Parser, add_hardware, hardware_profile, load_model_or_exit,
                          one_line_warnings)
from sim.cli.output_folder import OutputFolder
from sim.cli.progress import progress_bar
from sim.controllers import names
from sim.extensions.perturbations import PerturbationSettings
from sim.scenarios import CASE_NAMES
from sim.study.variants import VARIANTS

__all__ = ["main"]

DESCRIPTION = ("Monte Carlo robustness and chattering of the controllers: perturbed plants, "
               "torque disturbances and measurement noise, with a boundary-layer sweep.")


def _parser(prog: str) -> argparse.ArgumentParser:
    controllers = names()
    d = PerturbationSettings()
    parser = Parser(prog=prog, description=DESCRIPTION)
    parser.add_argument("--samples", type=int, default=1000, help="samples per controller and case (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every draw (default 0)")
    parser.add_argument("--out", type=Path, default=Path("results/robustness"), help="output directory")
    parser.add_argument("--scheduler", default=None, metavar="ADDR",
                        help="Dask scheduler, e.g. tcp://HOST:PORT (default: local threads)")
    parser.add_argument("--case", nargs="+", default=list(CASE_NAMES), choices=CASE_NAMES, metavar="CASE")
    parser.add_argument("--controller", nargs="+", default=controllers, choices=controllers, metavar="NAME")
    parser.add_argument("--variant", default="paper", help=f"reading of the paper, from {sorted(VARIANTS)}")
    parser.add_argument("--model", default="arm2",
                        help="generated model: a name under generated/ or a folder path (default arm2)")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time in s (default 10)")
    parser.add_argument("--dt", type=float, default=1e-4, help="control step in s (default 1e-4)")
    parser.add_argument("--percent", type=float, default=d.percent, help="mass and length spread P in %% (default 20)")
    parser.add_argument("--payload", type=float, default=d.payload, help="maximum tip payload in kg (default 1)")
    parser.add_argument("--sigma-q", type=float, default=d.sigma_q, help="angle noise sigma in rad (default 1e-3)")
    parser.add_argument("--sigma-dq", type=float, default=d.sigma_dq, help="rate noise sigma in rad/s (default 1e-2)")
    parser.add_argument("--step-torque", type=float, default=d.step_torque, help="step disturbance bound, N m (default 2)")
    parser.add_argument("--sine-torque", type=float, default=d.sine_torque, help="sine disturbance bound, N m (default 1)")
    parser.add_argument("--noise-torque", type=float, default=d.noise_torque, help="band-limited torque noise RMS, N m (default 0.5)")
    parser.add_argument("--noise-cutoff", type=float, default=d.noise_cutoff_hz, help="its cutoff in Hz (default 5)")
    parser.add_argument("--phi", type=float, nargs="*", default=None,
                        help="boundary layers for the sweep (default 1e-3 ... 1); none to skip")
    parser.add_argument("--threads", type=int, default=2, help="local threads (default 2)")
    parser.add_argument("--lanes", default="fast", choices=["fast", "exact", "off"],
                        help="SIMD lanes with vector math (default), lanes equal to the scalar "
                             "engine bit for bit, or one run at a time")
    add_hardware(parser)
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def main(argv=None, prog: str = "python -m sim.robustness") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    checks = {"--samples": (args.samples, args.samples >= 1, ">= 1"),
              "--percent": (args.percent, 0 <= args.percent < 100, "in [0, 100)"),
              "--payload": (args.payload, args.payload >= 0, ">= 0"),
              "--sigma-q": (args.sigma_q, args.sigma_q >= 0, ">= 0"),
              "--sigma-dq": (args.sigma_dq, args.sigma_dq >= 0, ">= 0"),
              "--step-torque": (args.step_torque, args.step_torque >= 0, ">= 0"),
              "--sine-torque": (args.sine_torque, args.sine_torque >= 0, ">= 0"),
              "--noise-torque": (args.noise_torque, args.noise_torque >= 0, ">= 0"),
              "--noise-cutoff": (args.noise_cutoff, args.noise_cutoff > 0, "> 0"),
              "--threads": (args.threads, args.threads >= 1, ">= 1")}
    for name, (value, ok, allowed) in checks.items():
        if not ok or (isinstance(value, float) and not math.isfinite(value)):
            parser.error(f"argument {name}: {value!r} must be {allowed}")
    if args.phi is not None and any(not (math.isfinite(v) and v > 0) for v in args.phi):
        parser.error(f"argument --phi: every boundary layer must be finite and > 0, got {args.phi}")
    try:
        perturbation = PerturbationSettings(
            percent=args.percent, payload=args.payload, step_torque=args.step_torque,
            sine_torque=args.sine_torque, noise_torque=args.noise_torque,
            noise_cutoff_hz=args.noise_cutoff, sigma_q=args.sigma_q, sigma_dq=args.sigma_dq)
        from sim.extensions.robustness import RobustnessSpec

        model = load_model_or_exit(parser, args.model)
        hardware = hardware_profile(parser, args.hardware, model.n, args.dt)
        spec = RobustnessSpec(model=args.model, lanes=args.lanes, hardware=hardware,
                              variant=args.variant, dt=args.dt, duration=args.duration,
                              samples=args.samples, seed=args.seed, perturbation=perturbation)
    except ValueError as err:
        parser.error(str(err))

    folder = OutputFolder(parser, "--out", args.out, "sim.robustness")
    with one_line_warnings(), folder as out:
        return _run(args, spec, out)


def _run(args, spec, out) -> int:
    from sim.extensions.boundary_layer import format_sweep, has_boundary_layer, phi_sweep
    from sim.extensions.robustness import format_table, run_robustness, samples_of, summarise_runs
    from sim.model import load_model
    from sim.outputs import write_json
    from sim.study.variants import resolve_variant

    start = time.perf_counter()
    total = spec.samples * len(args.case) * len(args.controller)
    bar = progress_bar(total, "runs", quiet=args.quiet)
    try:
        runs = run_robustness(spec, args.case, args.controller, scheduler=args.scheduler,
                              threads=args.threads, progress=bar.update)
    finally:
        bar.close()
    elapsed = time.perf_counter() - start
    table = summarise_runs(runs)
    data = {"config": {**asdict(spec), "cases": args.case, "controllers": args.controller,
                       "scheduler": args.scheduler or "local threads",
                       "max_error_from_s": spec.duration / 2,
                       "units": {"mse": "rad^2", "eci": "N^2 m^2 s", "max_error": "rad",
                                 "tv_rate": "N m/s", "sign_change_rate": "1/s", "reversal_rate": "1/s"}},
            "samples": [s.as_dict() for s in samples_of(spec)], "runs": runs, "table": table,
            "seconds": elapsed}
    print(format_table(table))
    phis = [1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0] if args.phi is None else args.phi
    sweep_controllers = [c for c in args.controller if has_boundary_layer(c)]
    if phis and sweep_controllers:
        data["phi_sweep"] = phi_sweep(load_model(spec.model), resolve_variant(spec.variant),
                                      spec.settings, args.case, sweep_controllers, phis,
                                      spec.hardware)
        print("\n" + format_sweep(data["phi_sweep"]))
    write_json(out / "robustness.json", data)
    if not args.no_plots:
        from sim.extensions.plots import write_phi_figure, write_robustness_figure

        names = [write_robustness_figure(out, data)]
        if "phi_sweep" in data:
            names.append(write_phi_figure(out, data["phi_sweep"]))
        print("figures: " + ", ".join(names))
    print(f"\n{total} runs in {elapsed:.1f} s; results: {args.out / 'robustness.json'}")
    return 0

