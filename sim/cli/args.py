"""Argument types and notices shared by every command-line tool."""
from __future__ import annotations

import argparse
import contextlib
import math
import sys
import warnings
from pathlib import Path

__all__ = ["positive_float", "one_line_warnings", "add_output_arguments"]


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


def add_output_arguments(parser: argparse.ArgumentParser, out: Path, figures: str) -> None:
    """``--out DIR`` (default ``out``), ``--no-plots`` (skips ``figures``) and ``--vm``."""
    parser.add_argument("--out", type=Path, default=out, help=f"output directory (default {out}/)")
    parser.add_argument("--no-plots", action="store_true", help=f"skip the {figures}")
    parser.add_argument("--vm", action="store_true",
                        help="use the CasADi virtual machine instead of compiled C")
