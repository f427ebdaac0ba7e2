# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Errors raised by the perception core: each says what is wrong and what was expected."""

from __future__ import annotations

__all__ = ['PerceptionError', 'ConfigError', 'InputShapeError']


class PerceptionError(ValueError):
    """Base class of the perception core's errors."""


class ConfigError(PerceptionError):
    """A stage's configuration holds a value outside its documented range."""


class InputShapeError(PerceptionError):
    """An input array has the wrong shape, dtype or does not match its companion arrays."""
