"""Argument types and notices shared by every command-line tool."""
from __future__ import annotations

import argparse
import contextlib
import math
import sys
import warnings
from pathlib import Path

__all__ = ["Parser", "positive_float", "positive_int", "one_line_warnings", "add_hardware",
           "hardware_profile", "load_model_or_exit", "add_output_arguments",
           "settings_and_model"]


class Parser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line (``prog: error: ...``, exit 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def positive_int(flag: str):
    """An argparse type: a whole number >= 1; errors name ``flag`` as the user typed it."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be a whole number >= 1, got {text!r}") from None
        if value < 1:
            raise argparse.ArgumentTypeError(f"{flag} must be a whole number >= 1, got {text!r}")
        return value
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
    from sim.engine.settings import SimulationSettings

    try:
        settings = SimulationSettings(dt=args.dt, duration=args.duration)
    except ValueError as err:
        parser.error(f"argument --duration/--dt: {err}")
    return settings, load_model_or_exit(parser, args.model)


def positive_float(flag: str):
    """An argparse type: a finite number > 0; errors name ``flag`` as the user typed it."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be a number, got {text!r}") from None
        if not math.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"{flag} must be finite and > 0, got {text!r}")
        return value
    return parse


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
