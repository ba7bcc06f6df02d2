"""Argument types and notices shared by every command-line tool."""
from __future__ import annotations

import argparse
import contextlib
import math
import sys
import warnings
from pathlib import Path

__all__ = ["run_command", "Parser", "positive_float", "positive_int", "whole_number", "number",
           "seed", "SEED_MAX", "MAX_THREADS", "MAX_COUNT", "scheduler_address", "one_line_warnings",
           "add_hardware", "hardware_profile", "load_model_or_exit", "add_output_arguments",
           "settings_and_model", "check_settings", "variants_or_exit"]

#: Largest seed (NumPy's and SciPy's legacy seeding take 32 bits).
SEED_MAX = 2 ** 32 - 1
#: Most threads a command starts (more than any machine's cores only adds overhead).
MAX_THREADS = 1024


def run_command(main, argv=None) -> None:
    """Run a command's ``main`` as a process and exit with its status. A reader of standard
    output that goes away (``... | head``) ends the command quietly with 128 + SIGPIPE, as
    it ends a Unix tool, instead of a traceback; the work in hand is left unfinished (an
    output folder is then not swapped in: :class:`~sim.cli.output_folder.OutputFolder`)."""
    try:
        code = main(argv)
        sys.stdout.flush()  # a pipe closed since the last line fails here, not at exit
    except BrokenPipeError:
        import os
        import signal

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 128 + signal.SIGPIPE
    raise SystemExit(code)


class Parser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line (``prog: error: ...``, exit 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def whole_number(flag: str, low: int, high: int | None = None):
    """An argparse type: a whole number in ``low .. high`` (no upper bound for None); errors
    name ``flag`` as the user typed it and the allowed range."""
    allowed = f">= {low}" if high is None else f"from {low} to {high}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be a whole number {allowed}, got "
                                             f"{text!r}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{flag} must be a whole number {allowed}, got "
                                             f"{text!r}")
        return value
    return parse


#: Largest count a flag takes: the engine's step limit (beyond it nothing can use the count).
MAX_COUNT = 2 ** 53


def positive_int(flag: str):
    """An argparse type: a whole number from 1 to :data:`MAX_COUNT`; errors name ``flag`` as
    the user typed it."""
    return whole_number(flag, 1, MAX_COUNT)


def seed(flag: str = "--seed"):
    """An argparse type: a seed, a whole number from 0 to 2**32 - 1."""
    return whole_number(flag, 0, SEED_MAX)


def number(flag: str, low: float = -math.inf, high: float = math.inf, *,
           low_open: bool = False, high_open: bool = False):
    """An argparse type: a finite number in the interval from ``low`` to ``high`` (each end
    closed unless ``low_open``/``high_open``); errors name ``flag`` and the interval."""
    ends = []
    if low > -math.inf:
        ends.append(f"{'>' if low_open else '>='} {low:g}")
    if high < math.inf:
        ends.append(f"{'<' if high_open else '<='} {high:g}")
    allowed = "finite" + (" and " + " and ".join(ends) if ends else "")

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be a number, got {text!r}") from None
        inside = (value > low if low_open else value >= low) and \
            (value < high if high_open else value <= high)
        if not (math.isfinite(value) and inside):
            raise argparse.ArgumentTypeError(f"{flag} must be {allowed}, got {text!r}")
        return value
    return parse


def scheduler_address(flag: str = "--scheduler"):
    """An argparse type: a Dask scheduler address as ``distributed`` parses it
    (``tcp://HOST:PORT``, ``HOST:PORT``, ``tls://``, ``ws://`` ...; port 1..65535), checked
    without connecting."""
    def parse(text: str) -> str:
        try:
            from distributed.comm.addressing import get_address_host_port, parse_address
            from distributed.comm.registry import get_backend
        except ImportError:
            raise argparse.ArgumentTypeError(f"{flag} needs Dask: pip install "
                                             "'armctl[dask]'") from None
        example = "give tcp://HOST:PORT with a port from 1 to 65535"
        try:
            scheme, _ = parse_address(text)
            get_backend(scheme)
            host, port = get_address_host_port(text)
        except (ValueError, TypeError) as err:
            raise argparse.ArgumentTypeError(f"{text!r}: {err}; {example}") from None
        if not host or not 1 <= port <= 65535:
            raise argparse.ArgumentTypeError(f"{text!r}: {example}")
        return text
    return parse


def add_hardware(parser: argparse.ArgumentParser) -> None:
    """``--hardware FILE``: a TOML hardware profile (:mod:`sim.engine.hardware`)."""
    parser.add_argument("--hardware", type=Path, default=None, metavar="FILE",
                        help="hardware profile (TOML: [actuator] torque_limit, [plant] viscous, "
                             "coulomb, [controller] period, delay, [sensor] encoder_counts, "
                             "rate_filter_hz; default: the ideal loop)")


def hardware_profile(parser: argparse.ArgumentParser, path, n: int, dt: float,
                     flag: str = "--hardware"):
    """The validated profile at ``path`` for ``n`` joints and step ``dt`` (the ideal profile
    for None); a bad profile exits 2 with one line naming ``flag``, the file and the key."""
    from sim.engine.hardware import HardwareProfile, HardwareProfileError, load_profile

    if path is None:
        return HardwareProfile()
    try:
        profile = load_profile(path)
        profile.check(n, dt)
    except HardwareProfileError as err:
        parser.error(f"argument {flag}: {err}")
    return profile


def settings_and_model(parser: argparse.ArgumentParser, args):
    """``(SimulationSettings, Model)`` from ``--dt``, ``--duration`` and ``--model``; a bad value
    or a missing or stale model exits 2 with one line naming the flag."""
    return check_settings(parser, args.dt, args.duration), load_model_or_exit(parser, args.model)


def check_settings(parser: argparse.ArgumentParser, dt: float, duration: float,
                   duration_flag: str = "--duration"):
    """``SimulationSettings(dt, duration)``; a bad pair exits 2 naming ``--dt`` and
    ``duration_flag`` (the engine's limits: a whole number of steps, at most 2**53)."""
    from sim.engine.settings import SimulationSettings

    if dt > duration:
        parser.error(f"argument --dt: {dt!r} s must not exceed {duration_flag} {duration!r} s")
    try:
        return SimulationSettings(dt=dt, duration=duration)
    except ValueError as err:
        parser.error(f"argument {duration_flag}/--dt: {err}")


def positive_float(flag: str):
    """An argparse type: a finite number > 0; errors name ``flag`` as the user typed it."""
    return number(flag, 0.0, low_open=True)


def _one_line(message, category, filename, lineno, file=None, line=None):
    print(f"armctl: {message}", file=sys.stderr if file is None else file)


@contextlib.contextmanager
def one_line_warnings():
    """Within the block, show the library's warnings as one ``armctl: ...`` line each."""
    with warnings.catch_warnings():
        warnings.showwarning = _one_line
        yield


def load_model_or_exit(parser: argparse.ArgumentParser, name: str):
    """The generated model ``name`` (a name or a folder path); a model that cannot be loaded
    exits 2 with one line naming ``--model`` (checked before any long work starts)."""
    from sim.model import ModelNotGeneratedError, StaleModelError, load_model

    try:
        return load_model(name)
    except (ModelNotGeneratedError, StaleModelError, ValueError) as err:
        parser.error(f"argument --model: {err}")


def add_output_arguments(parser: argparse.ArgumentParser, out: Path, figures: str) -> None:
    """``--out DIR`` (default ``out``), ``--no-plots`` (skips ``figures``) and ``--vm``."""
    parser.add_argument("--out", type=Path, default=out, help=f"output directory (default {out}/)")
    parser.add_argument("--no-plots", action="store_true", help=f"skip the {figures}")
    parser.add_argument("--vm", action="store_true",
                        help="use the CasADi virtual machine instead of compiled C")


def variants_or_exit(parser: argparse.ArgumentParser, names: list[str], model,
                     flag: str = "--variant") -> list:
    """The readings ``names`` (each a name or names joined by '+'; ``["all"]`` for every
    one) resolved for ``model``; an unknown one, or Appendix II's linearisation on a model
    other than the paper's arm, exits 2 naming ``flag``."""
    from sim.study.variants import VARIANTS, resolve_variant

    if names == ["all"]:
        names = list(VARIANTS)
    try:
        variants = [resolve_variant(n) for n in dict.fromkeys(names)]
    except ValueError as err:
        parser.error(f"argument {flag}: {err}")
    for v in variants:
        if v.linearisation == "appendix-ii" and "hand_AB" not in model.functions:
            parser.error(f"argument {flag}: {v.name} uses Appendix II, which exists only for "
                         f"the 2-link arm of the paper (arm2), not {model.name}")
    return variants
