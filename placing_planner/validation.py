# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Shared checks for config values, and building frozen config dataclasses from mappings."""

from __future__ import annotations

import dataclasses
import math
import typing

import placing_common.validation as common
from placing_planner.errors import ConfigError

__all__ = ['check_number', 'check_int', 'check_flag', 'check_vector', 'config_from_mapping']


def check_number(name: str, value, low: float = -math.inf, high: float = math.inf,
                 low_open: bool = False, high_open: bool = False) -> float:
    """Return value as a float, or raise ConfigError unless low <= value <= high."""
    return common.check_number(name, value, low, high, low_open, high_open, error=ConfigError)


def check_int(name: str, value, low: int, high: int | None = None) -> int:
    """Return value as an int, or raise ConfigError unless integral and low <= value <= high."""
    return common.check_int(name, value, low, high, error=ConfigError)


def check_flag(name: str, value) -> bool:
    """Return value as a bool, or raise ConfigError unless it is True or False."""
    return common.check_flag(name, value, error=ConfigError)


def check_vector(name: str, values, size: int | None = None, finite: bool = True) -> tuple:
    """Return values as a tuple of floats, or raise ConfigError (wrong length, not numbers)."""
    try:
        numbers = tuple(float(v) for v in values)
    except (TypeError, ValueError) as err:
        raise ConfigError(f'{name} must be a list of numbers, got {values!r}') from err
    if size is not None and len(numbers) != size:
        raise ConfigError(f'{name} must have {size} values, got {len(numbers)}')
    if finite and not all(math.isfinite(v) for v in numbers):
        raise ConfigError(f'{name} must be finite, got {values!r}')
    return numbers


def config_from_mapping(cls, data: typing.Mapping | None, name: str = ''):
    """
    Build the frozen dataclass cls from a mapping of its field names.

    Missing keys keep their defaults; unknown keys raise ConfigError (a typo must not pass
    silently).
    """
    data = dict(data or {})
    fields = {field.name for field in dataclasses.fields(cls)}
    unknown = sorted(set(data) - fields)
    if unknown:
        label = name or cls.__name__
        raise ConfigError(f'{label}: unknown keys {unknown}; known: {sorted(fields)}')
    return cls(**data)
