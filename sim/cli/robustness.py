"""``python -m sim.robustness``: Monte Carlo robustness and chattering of the controllers.

The study itself is :mod:`sim.studies.robustness.run` (and the boundary-layer sweep
:mod:`sim.studies.common.boundary_layer`); this module parses, validates and reports.
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time
from pathlib import Path

from armctl.base.argtypes import MAX_THREADS, SEED_MAX, seed
from armctl.base.command import Parser, one_line_warnings
from armctl.base.output_folder import OutputFolder, human_bytes
from armctl.base.words import plural
from sim.cli.options import (
    add_force,
    add_options,
    cases_or_exit,
    controllers_of,
    hardware_profile,
    load_model_or_exit,
    readings_or_exit,
    refuse_unstable,
    scheduler_address,
    typed_reading_flag,
)
from sim.cli.preflight import (
    CONNECT_TIMEOUT,
    connect_or_exit,
    refuse_idle_profile,
    scheduler_gone,
)
from sim.cli.progress import progress_bar
from sim.studies.common.perturbations import PerturbationSettings
from sim.studies.robustness.result import projected_bytes

__all__ = ["main"]

DESCRIPTION = ("Monte Carlo robustness and chattering of the controllers: perturbed plants, "
               "torque disturbances and measurement noise, with a boundary-layer sweep.")


def _parser(prog: str) -> argparse.ArgumentParser:
    d = PerturbationSettings()
    parser = Parser(prog=prog, description=DESCRIPTION)
    parser.add_argument("--samples", type=int, default=1000, help="samples per controller and case (default 1000)")
    parser.add_argument("--seed", type=seed(), default=0,
                        help=f"seed of every draw, 0 .. {SEED_MAX} (default 0)")
    add_options(parser, "out", out=Path("results/robustness"))
    parser.add_argument("--scheduler", type=scheduler_address(), default=None, metavar="ADDR",
                        help="Dask scheduler, e.g. tcp://HOST:PORT (default: local threads); "
                             "its workers need the same armctl and a C compiler (else the "
                             "slower VM) and reach the model at the same path")
    parser.add_argument("--connect-timeout", type=float, default=CONNECT_TIMEOUT, metavar="S",
                        help="with --scheduler: seconds to reach it, and to wait for its first "
                             f"worker before a notice (default {CONNECT_TIMEOUT:g})")
    add_options(parser, "case", "scenario", "controller", "reading", "model", "duration", "dt")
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
    parser.add_argument("--threads", type=int, default=2,
                        help=f"local threads, 1 .. {MAX_THREADS} (default 2)")
    parser.add_argument("--lanes", default="fast", choices=["fast", "exact", "off"],
                        help="SIMD lanes with vector math (default), lanes equal to the scalar "
                             "engine bit for bit, or one run at a time")
    add_options(parser, "hardware", "feedforward")
    add_force(parser)
    parser.add_argument("--no-plots", action="store_true",
                        help="skip the box plots and the boundary-layer figure")
    add_options(parser, "quiet")
    return parser


def main(argv=None, prog: str = "python -m sim.robustness") -> int:
    started = time.monotonic()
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
              "--connect-timeout": (args.connect_timeout, 0 < args.connect_timeout <= 3600,
                                    "seconds in (0, 3600]"),
              "--threads": (args.threads, 1 <= args.threads <= MAX_THREADS,
                            f"from 1 to {MAX_THREADS}")}
    for name, (value, ok, allowed) in checks.items():
        if not ok or (isinstance(value, float) and not math.isfinite(value)):
            parser.error(f"argument {name}: {value!r} must be {allowed}")
    if args.phi is not None and any(not (math.isfinite(v) and v > 0) for v in args.phi):
        parser.error(f"argument --phi: every boundary layer must be finite and > 0, got {args.phi}")
    model = load_model_or_exit(parser, args.model)
    settings, scenarios, cases = cases_or_exit(parser, args, argv, model)
    (reading,) = readings_or_exit(parser, [args.reading], model, typed_reading_flag(argv))
    hardware = hardware_profile(parser, args.hardware, model.n, settings.dt)
    refuse_idle_profile(parser, "--hardware", hardware, settings)
    from sim.studies.robustness.spec import DEFAULT_PHIS, RobustnessSpec

    perturbation = PerturbationSettings(
        percent=args.percent, payload=args.payload, step_torque=args.step_torque,
        sine_torque=args.sine_torque, noise_torque=args.noise_torque,
        noise_cutoff_hz=args.noise_cutoff, sigma_q=args.sigma_q, sigma_dq=args.sigma_dq)
    spec = RobustnessSpec(model=_portable(args.model), lanes=args.lanes, hardware=hardware,
                          reading=reading.name, dt=settings.dt, duration=settings.duration,
                          samples=args.samples, seed=args.seed, perturbation=perturbation,
                          cases=tuple(cases), controllers=controllers_of(args, model),
                          phis=DEFAULT_PHIS if args.phi is None else tuple(args.phi),
                          feedforward=args.feedforward,
                          scenario_file=None if args.scenario is None else str(args.scenario))
    refuse_unstable(parser, model, spec.controllers, reading, settings, hardware, args.force,
                    spec.feedforward)
    runs = len(spec.cases) * len(spec.controllers)
    _check_memory(parser, spec.samples, model.n)
    client = connect_or_exit(parser, args.scheduler, args.connect_timeout)
    projected = projected_bytes(spec.samples, model.n, len(model.p), runs,
                                plots=not args.no_plots, sweep=bool(spec.phis))
    folder = OutputFolder(parser, "--out", args.out, "sim.robustness", projected,
                          hint="fewer --samples")
    print(f"armctl: writing about {human_bytes(projected)} into {args.out}")
    with one_line_warnings(), folder as out, contextlib.ExitStack() as stack:
        if client is not None:
            stack.enter_context(client)
        try:
            return _run(args, spec, out, client, started)
        except Exception as err:
            if client is None or not scheduler_gone(err):
                raise
            raise SchedulerGone(args.scheduler, err, args.out) from None


class SchedulerGone(SystemExit):
    """The Dask scheduler went away mid-run: one line, exit status 1 (``--out`` as it was)."""

    def __init__(self, address: str, err: BaseException, out: Path):
        import logging

        logging.disable(logging.CRITICAL)  # the Dask client's farewells: the command ends here
        first = (str(err).strip().splitlines() or ["no answer"])[0][:100]
        print(f"armctl: the Dask scheduler at {address} went away during the run "
              f"({type(err).__name__}: {first}); {out} is as it was", file=sys.stderr)
        super().__init__(1)


def _check_memory(parser, samples: int, n: int) -> None:
    """The summaries read one quantity of every completed sample at a time: about
    ``8 (n + 3)`` bytes per sample; refuse a study for which that is over half the RAM."""
    try:
        ram = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return
    need = 8 * (n + 3) * samples
    if need > ram / 2:
        parser.error(f"argument --samples: {samples} samples need about {human_bytes(need)} "
                     f"of memory to summarise, over half of this machine's "
                     f"{human_bytes(ram)}; at most {int(ram / 2 / (8 * (n + 3)))}")


def _portable(model: str) -> str:
    """A model name as given, a model folder as an absolute path: the spec travels to
    threads and Dask workers, whose working folder may differ."""
    from sim.core.model import GENERATED_DIR

    here = not (GENERATED_DIR / model / "manifest.json").is_file() and \
        (Path(model) / "manifest.json").is_file()  # a model folder found in the current folder
    return str(Path(model).resolve()) if "/" in model or model.startswith(".") or here else model


def _run(args, spec, out, client, started: float) -> int:
    from sim.studies.common.boundary_layer import format_sweep
    from sim.studies.robustness.report import format_table, write_figures
    from sim.studies.robustness.run import run

    total = spec.samples * len(spec.cases) * len(spec.controllers)
    bar = progress_bar(total, "runs", quiet=args.quiet)
    try:
        result = run(spec, out, scheduler=client, where=args.scheduler or "local threads",
                     threads=args.threads, progress=bar.update)
    finally:
        bar.close()
    try:
        print(format_table(result.table))
        if result.phi_sweep is not None:
            print("\n" + format_sweep(result.phi_sweep))
        result.write(out)
        if not args.no_plots:
            print("figures: " + ", ".join(write_figures(out, result)))
    finally:
        result.close()
    print(f"\n{plural(total, 'run')}, {time.monotonic() - started:.1f} s in all (the samples "
          f"{result.seconds:.1f} s; the rest compiling, the sweep, the tables and figures); "
          f"results: {args.out / 'robustness.json'}")
    return 0
