"""Argument types of the command-line tools: whole numbers, numbers, seeds in a range.

Each is an ``argparse`` type whose error names the flag as the user typed it and the values
it allows (argparse then prints one line and exits 2).
"""
from __future__ import annotations

import argparse
import math

__all__ = ["whole_number", "positive_int", "seed", "number", "positive_float", "SEED_MAX",
           "MAX_THREADS", "MAX_COUNT"]

#: Largest seed (NumPy's and SciPy's legacy seeding take 32 bits).
SEED_MAX = 2 ** 32 - 1
#: Most threads a command starts (more than any machine's cores only adds overhead).
MAX_THREADS = 1024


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


def positive_float(flag: str):
    """An argparse type: a finite number > 0; errors name ``flag`` as the user typed it."""
    return number(flag, 0.0, low_open=True)
