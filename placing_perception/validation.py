# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Shared checks: config values in range, organized arrays of the expected shape and dtype."""

from __future__ import annotations

import math

import numpy as np
import placing_common.validation as common
from placing_perception.errors import ConfigError, InputShapeError

__all__ = ['check_number', 'check_int', 'check_flag', 'organized_xyz', 'organized_planes',
           'organized_mask', 'organized_depth']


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


def organized_xyz(xyz, name: str = 'xyz') -> np.ndarray:
    """Return an (H, W, 3) float32 array (a view when it already is one) or raise."""
    array = np.asarray(xyz)
    if array.ndim != 3 or array.shape[2] != 3 or array.shape[0] < 1 or array.shape[1] < 1:
        raise InputShapeError(f'{name} must be an organized H x W x 3 array, got {array.shape}')
    if not np.issubdtype(array.dtype, np.floating):
        raise InputShapeError(f'{name} must hold floating point coordinates, got {array.dtype}')
    return array.astype(np.float32, copy=False)


def organized_planes(planes, name: str = 'planes') -> np.ndarray:
    """Return (3, H, W) float32 x, y, z planes (a view when they already are) or raise."""
    array = np.asarray(planes)
    if array.ndim != 3 or array.shape[0] != 3 or array.shape[1] < 1 or array.shape[2] < 1:
        raise InputShapeError(f'{name} must be 3 x H x W coordinate planes, got {array.shape}')
    if not np.issubdtype(array.dtype, np.floating):
        raise InputShapeError(f'{name} must hold floating point coordinates, got {array.dtype}')
    return array.astype(np.float32, copy=False)


def organized_depth(depth, name: str = 'depth') -> np.ndarray:
    """Return an (H, W) float32 depth image [m] (0 or non-finite: no depth) or raise."""
    array = np.asarray(depth)
    if array.ndim != 2 or array.shape[0] < 1 or array.shape[1] < 1:
        raise InputShapeError(f'{name} must be an H x W image, got {array.shape}')
    if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
        raise InputShapeError(f'{name} must be numeric, got {array.dtype}')
    return array.astype(np.float32, copy=False)


def organized_mask(mask, shape: tuple, name: str = 'valid') -> np.ndarray:
    """Return an (H, W) bool mask matching shape (H, W) or raise."""
    array = np.asarray(mask)
    if array.shape != tuple(shape):
        raise InputShapeError(f'{name} must have shape {tuple(shape)}, got {array.shape}')
    if array.dtype != np.bool_:
        raise InputShapeError(f'{name} must be a bool mask, got {array.dtype}')
    return array
