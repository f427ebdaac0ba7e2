# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Errors raised by the planner core: each says what is wrong and what was expected."""

from __future__ import annotations

__all__ = ['PlannerError', 'ConfigError', 'RobotModelError', 'CatalogError', 'InputError']


class PlannerError(ValueError):
    """Base class of the planner core's errors."""


class ConfigError(PlannerError):
    """A configuration holds a value outside its documented range, or an unknown key."""


class RobotModelError(PlannerError):
    """The robot description cannot be found or does not name the configured joints/frames."""


class CatalogError(PlannerError):
    """The object catalog file is malformed or names an object twice."""


class InputError(PlannerError):
    """An input array or object has the wrong shape or content for a planner function."""
