# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Errors raised by placing_eval.sim: each says what is wrong and what was expected."""

from __future__ import annotations

__all__ = ['SimError', 'SimConfigError', 'SceneBuildError', 'GroundTruthError']


class SimError(Exception):
    """Base class of placing_eval.sim's errors."""


class SimConfigError(SimError, ValueError):
    """A configuration value (camera, noise model, generator option) is out of range."""


class SceneBuildError(SimError, ValueError):
    """A scene could not be built: unknown name, objects that do not fit or overlap."""


class GroundTruthError(SimError, ValueError):
    """A ground-truth file is missing, malformed or of another format version."""
