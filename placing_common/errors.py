# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Errors of placing_common: a bad cell file, a missing installed file."""

from __future__ import annotations

__all__ = ['PlacingCommonError', 'CellError', 'ResourceError']


class PlacingCommonError(Exception):
    """Base of placing_common's errors."""


class CellError(PlacingCommonError, ValueError):
    """A cell description (config/cell.yaml) that cannot be used; the message says why."""


class ResourceError(PlacingCommonError, FileNotFoundError):
    """An installed file of the package (config, launch, bags) that cannot be found."""
