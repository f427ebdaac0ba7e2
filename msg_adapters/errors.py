# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Errors raised by msg_adapters: each says what is wrong and what was expected."""

from __future__ import annotations

__all__ = ['AdapterError', 'CloudFieldError', 'CloudLayoutError', 'UnorganizedCloudError',
           'MessageContentError']


class AdapterError(ValueError):
    """Base class: a message could not be converted."""


class CloudFieldError(AdapterError):
    """A PointCloud2 lacks a needed field, or a field has an unsupported datatype."""


class CloudLayoutError(AdapterError):
    """A PointCloud2's sizes disagree: point_step, row_step, width, height and data length."""


class UnorganizedCloudError(AdapterError):
    """An unorganized cloud (height 1) arrived where an organized H x W one is needed."""


class MessageContentError(AdapterError):
    """A scene or service message holds values its plain dataclass cannot represent."""
