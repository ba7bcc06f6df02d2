"""Validation of settings fields: one message style for every frozen dataclass."""
from __future__ import annotations

import math
import numbers
from typing import get_args

from armctl.base.words import listing

__all__ = ["check_positive", "check_nonnegative", "check_choice", "choices_of", "whole_multiple",
           "is_number"]

#: How far from a whole multiple of the step a value may be, as a fraction of the step.
WHOLE_MULTIPLE_TOL = 1e-6


def is_number(value) -> bool:
    """A finite real number (NumPy scalars included, bool excluded)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def whole_multiple(value: float, step: float) -> int | None:
    """The whole ``k >= 1`` with ``|k step - value| <= 1e-6 step`` (or a few units in the last
    place of ``value``, what its own rounding allows), else None. The tolerance is a fraction
    of the step at any ``k``: a tolerance relative to ``value`` or to ``value / step`` grows
    with the horizon and, far enough out, accepts a value half a step off the grid."""
    k = round(value / step)
    slack = max(WHOLE_MULTIPLE_TOL * step, 8 * math.ulp(value))
    return int(k) if k >= 1 and abs(k * step - value) <= slack else None


def check_positive(owner: str, **values: float) -> None:
    """Raise ValueError unless every value is a finite number > 0."""
    for name, value in values.items():
        if not (is_number(value) and value > 0):
            raise ValueError(f"{owner}.{name} = {value!r} must be finite and > 0")


def check_nonnegative(owner: str, **values: float) -> None:
    """Raise ValueError unless every value is a finite number >= 0."""
    for name, value in values.items():
        if not (is_number(value) and value >= 0):
            raise ValueError(f"{owner}.{name} = {value!r} must be finite and >= 0")


def choices_of(literal) -> tuple[str, ...]:
    """The allowed values of a ``typing.Literal[...]`` type."""
    return get_args(literal)


def check_choice(owner: str, name: str, value: str, literal) -> None:
    """Raise ValueError unless ``value`` is one of the ``Literal[...]`` type's values."""
    choices = choices_of(literal)
    if value not in choices:
        raise ValueError(f"{owner}.{name} = {value!r}; choose from {listing(choices)}")
