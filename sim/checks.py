"""Validation of settings fields: one message style for every frozen dataclass."""
from __future__ import annotations

import math
from typing import get_args

__all__ = ["check_positive", "check_nonnegative", "check_choice", "choices_of"]


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_positive(owner: str, **values: float) -> None:
    """Raise ValueError unless every value is a finite number > 0."""
    for name, value in values.items():
        if not (_is_number(value) and value > 0):
            raise ValueError(f"{owner}.{name} = {value!r} must be finite and > 0")


def check_nonnegative(owner: str, **values: float) -> None:
    """Raise ValueError unless every value is a finite number >= 0."""
    for name, value in values.items():
        if not (_is_number(value) and value >= 0):
            raise ValueError(f"{owner}.{name} = {value!r} must be finite and >= 0")


def choices_of(literal) -> tuple[str, ...]:
    """The allowed values of a ``typing.Literal[...]`` type."""
    return get_args(literal)


def check_choice(owner: str, name: str, value: str, literal) -> None:
    """Raise ValueError unless ``value`` is one of the ``Literal[...]`` type's values."""
    choices = choices_of(literal)
    if value not in choices:
        raise ValueError(f"{owner}.{name} = {value!r}; choose from {list(choices)}")
