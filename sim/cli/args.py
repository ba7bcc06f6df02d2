"""Argument types and notices shared by every command-line tool."""
from __future__ import annotations

import argparse
import contextlib
import math
import sys
import warnings

__all__ = ["positive_float", "one_line_warnings", "check_model"]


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


def check_model(parser: argparse.ArgumentParser, name: str) -> None:
    """Exit 2 naming ``--model`` when ``name`` is not a loadable generated model (checked
    before any long work starts)."""
    from sim.model import ModelNotGeneratedError, StaleModelError, load_model

    try:
        load_model(name)
    except (ModelNotGeneratedError, StaleModelError, ValueError) as err:
        parser.error(f"argument --model: {err}")
