# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Decimation of an organized cloud or depth image.

Two methods:

- 'subsample' (the thesis, Eq. 3.1, default): keep every d-th pixel of every d-th row, starting
  at (0, 0); ceil(H / d) x ceil(W / d) pixels. Nothing is merged, so depth edges stay sharp,
  and a decimated cloud is a view of the input (no copy).
- 'librealsense' (rs.decimation_filter): each d x d block becomes one pixel, the lower median
  of its valid depths for d = 2, 3 and their mean for d = 4..8; blocks with no valid pixel are
  invalid; floor(H / d) x floor(W / d) pixels (librealsense also pads its output with invalid
  pixels to a multiple of 4; that padding is left out here). For a cloud, the median picks the
  point with the median depth; the mean averages the valid points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_perception.errors import ConfigError
from placing_perception.jit import kernel
from placing_perception.validation import (check_int, organized_depth, organized_mask,
                                           organized_xyz)

__all__ = ['DecimationConfig', 'decimate_xyz', 'decimate_to_planes', 'decimate_depth',
           'METHODS']

METHODS = ('subsample', 'librealsense')


@dataclass(frozen=True)
class DecimationConfig:
    """factor: d [pixels], 1..8 (thesis: 4); method: one of METHODS (thesis: 'subsample')."""

    factor: int = 4
    method: str = 'subsample'

    def __post_init__(self) -> None:
        object.__setattr__(self, 'factor', check_int('factor', self.factor, 1, 8))
        if self.method not in METHODS:
            raise ConfigError(f'decimation method must be one of {METHODS}, got {self.method!r}')


def _blocks(image: np.ndarray, d: int) -> np.ndarray:
    """(H, W, ...) -> (H // d, W // d, d * d, ...) view-or-copy of the d x d blocks."""
    h, w = image.shape[0] // d, image.shape[1] // d
    tail = image.shape[2:]
    cropped = image[:h * d, :w * d]
    blocks = cropped.reshape((h, d, w, d) + tail).swapaxes(1, 2)
    return blocks.reshape((h, w, d * d) + tail)


def _median_index(depths: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index into the last axis of the lower median of the valid entries, and the valid count."""
    keyed = np.where(valid, depths, np.float32(np.inf))
    order = np.argsort(keyed, axis=-1, kind='stable')
    count = valid.sum(axis=-1)
    rank = np.maximum(count - 1, 0) // 2
    index = np.take_along_axis(order, rank[..., None], axis=-1)[..., 0]
    return index, count


def decimate_depth(depth, config: DecimationConfig | None = None) -> np.ndarray:
    """Decimate an (H, W) depth image [m] (0 or non-finite = no depth); return float32 [m]."""
    config = config if config is not None else DecimationConfig()
    depth = organized_depth(depth)
    d = config.factor
    if config.method == 'subsample' or d == 1:
        out = depth[::d, ::d]
        return np.where(np.isfinite(out) & (out > 0), out, np.float32(0))
    blocks = _blocks(depth, d)
    valid = np.isfinite(blocks) & (blocks > 0)
    if d <= 3:
        index, count = _median_index(blocks, valid)
        out = np.take_along_axis(blocks, index[..., None], axis=-1)[..., 0]
        return np.where(count > 0, out, np.float32(0)).astype(np.float32)
    count = valid.sum(axis=-1)
    total = np.where(valid, blocks, np.float32(0)).sum(axis=-1, dtype=np.float64)
    out = np.zeros(count.shape, np.float32)
    np.divide(total, count, out=out, where=count > 0, casting='unsafe')
    return out


def decimate_xyz(xyz, valid, config: DecimationConfig | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """
    Decimate an organized cloud.

    xyz: (H, W, 3) [m] in the camera optical frame; valid: (H, W) bool, or None for finite
    points with z > 0 (computed on the kept pixels only when subsampling).
    Return (h, w, 3) float32 points and the (h, w) bool mask ('subsample' returns views of
    xyz and valid).
    """
    config = config if config is not None else DecimationConfig()
    xyz = organized_xyz(xyz)
    d = config.factor
    if config.method == 'subsample' or d == 1:
        out = xyz[::d, ::d]
        if valid is None:
            return out, np.isfinite(out[..., 2]) & (out[..., 2] > 0)
        return out, organized_mask(valid, xyz.shape[:2])[::d, ::d]
    if valid is None:
        valid = np.ones(xyz.shape[:2], bool)
    valid = organized_mask(valid, xyz.shape[:2])
    blocks = _blocks(xyz, d)
    block_valid = _blocks(valid, d) & np.isfinite(blocks[..., 2]) & (blocks[..., 2] > 0)
    if d <= 3:
        index, count = _median_index(blocks[..., 2], block_valid)
        out = np.take_along_axis(blocks, index[..., None, None], axis=2)[:, :, 0]
        out = np.where((count > 0)[..., None], out, np.float32(0)).astype(np.float32)
        return out, count > 0
    count = block_valid.sum(axis=-1)
    total = np.where(block_valid[..., None], blocks, np.float32(0)).sum(axis=2, dtype=np.float64)
    out = np.zeros(count.shape + (3,), np.float32)
    np.divide(total, count[..., None], out=out, where=(count > 0)[..., None], casting='unsafe')
    return out, count > 0


def decimate_to_planes(xyz, valid, config: DecimationConfig | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """
    decimate_xyz, returning contiguous (3, h, w) float32 x, y, z planes and an (h, w) mask.

    valid None: finite points with z > 0. One strided pass over the input when subsampling.
    """
    config = config if config is not None else DecimationConfig()
    xyz = organized_xyz(xyz)
    if config.method == 'subsample' or config.factor == 1:
        d = config.factor
        shape = (-(-xyz.shape[0] // d), -(-xyz.shape[1] // d))
        planes = np.empty((3,) + shape, np.float32)
        small_valid = np.empty(shape, bool)
        given = (organized_mask(valid, xyz.shape[:2]) if valid is not None
                 else np.ones((1, 1), bool))
        _subsample_planes(xyz, given, valid is not None, d, planes, small_valid)
        return planes, small_valid
    small, small_valid = decimate_xyz(xyz, valid, config)
    return np.ascontiguousarray(small.transpose(2, 0, 1)), small_valid


@kernel
def _subsample_planes(xyz, given, use_given, d, planes, valid):
    """
    Every d-th pixel of every d-th row of (H, W, 3) xyz into (3, h, w) planes, in one pass.

    valid: (h, w) finite z > 0, and given (H, W) when use_given.
    """
    height, width = valid.shape
    for i in range(height):
        for j in range(width):
            for c in range(3):
                planes[c, i, j] = xyz[i * d, j * d, c]
            z = planes[2, i, j]
            ok = np.isfinite(z) and z > 0
            if use_given:
                ok = ok and given[i * d, j * d]
            valid[i, j] = ok
