"""``python -m sim.hardware``: does the paper's ranking survive real actuators, sensors and sampling?

The study itself is :mod:`sim.studies.hardware.run` (tables
:mod:`sim.studies.hardware.report`, figures :mod:`sim.studies.hardware.figures`); this
module parses and validates every option before anything runs, then reports.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from armctl.base.argtypes import MAX_THREADS
from armctl.base.command import Parser, one_line_warnings
from armctl.base.output_folder import OutputFolder
from armctl.base.words import plural
from sim.cli.options import (
    add_force,
    add_options,
    cases_or_exit,
    controllers_of,
    hardware_profile,
    refuse_unstable,
    settings_and_model,
)
from sim.cli.preflight import refuse_idle_profile
from sim.cli.progress import progress_bar
from sim.controllers import names
from sim.core.checks import whole_multiple
from sim.engine.hardware import MAX_DELAY

__all__ = ["main"]

DESCRIPTION = ("MSE, ECI and chattering of every controller as each hardware effect varies "
               "alone (torque limit, control period, delay, encoder, friction), then under "
               "whole hardware profiles, with the paper's claims re-evaluated under each.")


def _parser(prog: str) -> argparse.ArgumentParser:
    from sim.studies.hardware.spec import DEFAULT_PROFILES, HardwareStudySpec, Sweeps

    controllers = names()
    sweeps, spec = Sweeps(), HardwareStudySpec(controllers=tuple(controllers))
    parser = Parser(prog=prog, description=DESCRIPTION)
    add_options(parser, "model", "case", "scenario", "controller", "duration", "dt")
    parser.add_argument("--profiles", nargs="*", default=[str(p) for p in DEFAULT_PROFILES],
                        metavar="FILE", help="hardware profiles (TOML files, or the names of "
                                             "shipped ones) compared with the ideal loop; the "
                                             "first also gives the sweeps' companions (default "
                                             "lab_2dof strict)")
    parser.add_argument("--torque-factors", nargs="*", type=float, default=list(sweeps.torque_factors),
                        metavar="F", help="torque limits as multiples of the gravity-holding "
                                          "torque, > 0 (default 3 2 1.5 1.25 1.1; none to skip)")
    parser.add_argument("--periods", nargs="*", type=float, default=None,
                        metavar="S", help="control periods in s, whole multiples of --dt "
                                          "(default those of 1e-4 ... 1e-2 that are)")
    parser.add_argument("--delays", nargs="*", type=int, default=list(sweeps.delays), metavar="D",
                        help=f"delays in control periods, 0 .. {MAX_DELAY} (default 0 1 2 3)")
    parser.add_argument("--encoder-bits", nargs="*", type=int, default=list(sweeps.encoder_bits),
                        metavar="B", help="encoder resolutions in bits per revolution, 1..52 "
                                          "(default 10 12 14 16 18 20)")
    parser.add_argument("--friction-factors", nargs="*", type=float,
                        default=list(sweeps.friction_factors), metavar="F",
                        help="friction as multiples of the first profile's, >= 0 "
                             "(default 0 0.5 1 1.5 2)")
    parser.add_argument("--boundary-layer", type=float, default=spec.boundary_layer, metavar="PHI",
                        help="phi of the boundary-layer laws sat(s/phi), >= 0 (default 0.01; "
                             "0 leaves them out)")
    parser.add_argument("--phi", nargs="*", type=float, default=list(spec.phis),
                        help="widths of the boundary-layer sweep, > 0 (default 1e-3 ... 1; "
                             "none to skip)")
    parser.add_argument("--lanes", default=spec.lanes, choices=["exact", "fast", "off"],
                        help="SIMD lanes equal to the scalar engine bit for bit (default), lanes "
                             "with vector math, or one run at a time")
    parser.add_argument("--threads", type=int, default=spec.threads, help="threads (default 2)")
    add_options(parser, "out", "quiet", out=Path("results/hardware"))
    parser.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_force(parser)
    return parser


def _default_periods(dt: float, duration: float) -> list[float]:
    """The default sweep's periods that a run at ``dt`` for ``duration`` can hold (else
    ``[dt]``, the law computed at every step)."""
    from sim.studies.hardware.spec import Sweeps

    usable = [p for p in Sweeps().periods if whole_multiple(p, dt) is not None and p <= duration]
    return usable or [dt]


def _check_values(parser, args) -> None:
    """Every list option's values, one line naming the flag and what it allows."""
    if args.periods is None:
        args.periods = _default_periods(args.dt, args.duration)

    def finite(values):
        return all(math.isfinite(v) for v in values)

    checks = [("--torque-factors", args.torque_factors, lambda v: v > 0, "finite numbers > 0"),
              ("--periods", args.periods, lambda v: v > 0, "finite numbers of seconds > 0"),
              ("--delays", args.delays, lambda v: 0 <= v <= MAX_DELAY,
               f"whole numbers from 0 to {MAX_DELAY}"),
              ("--encoder-bits", args.encoder_bits, lambda v: 1 <= v <= 52,
               "whole numbers from 1 to 52"),
              ("--friction-factors", args.friction_factors, lambda v: v >= 0,
               "finite numbers >= 0"),
              ("--phi", args.phi, lambda v: v > 0, "finite numbers > 0")]
    for flag, values, ok, allowed in checks:
        if not finite(values) or not all(ok(v) for v in values):
            parser.error(f"argument {flag}: {values} must be {allowed}")
    if not (math.isfinite(args.boundary_layer) and args.boundary_layer >= 0):
        parser.error(f"argument --boundary-layer: {args.boundary_layer!r} must be a finite number >= 0")
    if not 1 <= args.threads <= MAX_THREADS:
        parser.error(f"argument --threads: {args.threads} must be from 1 to {MAX_THREADS}")
    for p in args.periods:
        if whole_multiple(p, args.dt) is None:  # the tolerance the engine's check uses
            parser.error(f"argument --periods: {p!r} s must be a whole multiple of --dt {args.dt!r} s")
        if p > args.duration:
            parser.error(f"argument --periods: {p!r} s must not exceed --duration {args.duration!r} s")


def _check_default_profiles(parser, argv, n: int, dt: float) -> None:
    """A default profile (``--profiles`` not typed) that the step does not suit exits 2 naming
    the flag that was typed, ``--dt``, and the profile, not ``--profiles``."""
    import sys

    from sim.engine.hardware import HardwareProfileError, load_profile
    from sim.studies.hardware.spec import DEFAULT_PROFILES

    typed = sys.argv[1:] if argv is None else argv
    if any(a == "--profiles" or a.startswith("--profiles=") for a in typed):
        return
    for path in DEFAULT_PROFILES:
        profile = load_profile(path)
        try:
            profile.check(n, dt)
        except HardwareProfileError as err:
            period = (f"samples its controller every {profile.period:g} s, and " if
                      profile.period is not None else "")
            parser.error(f"argument --dt: the default profile {path.stem} {period}does not suit "
                         f"--dt {dt:g} s ({str(err).split(': ', 1)[-1]}); give a --dt that "
                         "suits it, or choose the profiles with --profiles (none: the ideal "
                         "loop only)")


def main(argv=None, prog: str = "python -m sim.hardware") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    settings, model = settings_and_model(parser, args)
    settings, _, cases = cases_or_exit(parser, args, argv, model)
    args.dt, args.duration = settings.dt, settings.duration  # a scenario file's, if it sets them
    _check_values(parser, args)
    from sim.studies.hardware.spec import HardwareStudySpec, Sweeps

    _check_default_profiles(parser, argv, model.n, settings.dt)
    profiles = [hardware_profile(parser, p, model.n, settings.dt, flag="--profiles")
                for p in dict.fromkeys(args.profiles)]
    for profile in profiles:
        refuse_idle_profile(parser, "--profiles", profile, settings)
    spec = HardwareStudySpec(
        cases=tuple(cases), controllers=controllers_of(args, model),
        profiles=tuple(profiles), boundary_layer=args.boundary_layer, phis=tuple(args.phi),
        lanes=args.lanes, threads=args.threads, model=args.model, dt=settings.dt,
        duration=settings.duration,
        sweeps=Sweeps(torque_factors=tuple(args.torque_factors), periods=tuple(args.periods),
                      delays=tuple(args.delays), encoder_bits=tuple(args.encoder_bits),
                      friction_factors=tuple(args.friction_factors)),
        scenario_file=None if args.scenario is None else str(args.scenario))
    from sim.studies.common.readings import resolve_reading

    # the ideal loop only: the sweeps vary the sampling on purpose, and report what it does
    refuse_unstable(parser, model, spec.controllers, resolve_reading("paper"), settings, None,
                    args.force)
    folder = OutputFolder(parser, "--out", args.out, "sim.hardware")
    with one_line_warnings(), folder as out:
        return _run(args, out, model, spec)


def _run(args, out: Path, model, spec) -> int:
    from sim.studies.hardware.figures import write_hardware_figures
    from sim.studies.hardware.report import format_hardware
    from sim.studies.hardware.run import run

    bar = progress_bar(None, "runs", quiet=args.quiet)
    try:
        result = run(spec, model=model, progress=bar.update)
    finally:
        bar.close()
    result.write(out)
    data = result.as_json()  # report what was written
    print(format_hardware(data))
    if not args.no_plots:
        print("\nfigures: " + ", ".join(write_hardware_figures(out, data)))
    print(f"\n{plural(data['config']['runs'], 'run')} in {result.seconds:.1f} s; results: "
          f"{args.out / 'hardware.json'}")
    return 0
