# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Range checks for config values; each package raises its own error type through `error`."""

from __future__ import annotations

import math

import numpy as np

__all__ = ['check_number', 'check_int', 'check_flag']


def check_number(name: str, value, low: float = -math.inf, high: float = math.inf,
                 low_open: bool = False, high_open: bool = False, *,
                 error: type[Exception] = ValueError) -> float:
    """
    Return value as a float, or raise error unless low <= value <= high.

    low_open / high_open make that bound strict. NaN and booleans are always refused; inf only
    where a bound allows it.
    """
    if isinstance(value, bool):
        raise error(f'{name} must be a number, got {value!r}')
    try:
        number = float(value)
    except (TypeError, ValueError) as err:
        raise error(f'{name} must be a number, got {value!r}') from err
    too_low = number <= low if low_open else number < low
    too_high = number >= high if high_open else number > high
    if math.isnan(number) or too_low or too_high:
        left = '(' if low_open else '['
        right = ')' if high_open else ']'
        raise error(f'{name} must be in {left}{low}, {high}{right}, got {value!r}')
    return number


def check_int(name: str, value, low: int, high: int | None = None, *,
              error: type[Exception] = ValueError) -> int:
    """Return value as an int, or raise error unless integral and low <= value <= high."""
    try:
        integral = not isinstance(value, bool) and float(value).is_integer()
    except (TypeError, ValueError, OverflowError):
        integral = False
    if not integral:
        raise error(f'{name} must be an integer, got {value!r}')
    number = int(value)
    if number < low or (high is not None and number > high):
        bound = f'[{low}, {high}]' if high is not None else f'>= {low}'
        raise error(f'{name} must be in {bound}, got {value!r}')
    return number


def check_flag(name: str, value, *, error: type[Exception] = ValueError) -> bool:
    """
    Return value as a bool, or raise error unless it is True or False (numpy's too).

    Text such as 'False' is refused rather than read as true, as bool() would.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise error(f'{name} must be true or false, got {value!r}')
