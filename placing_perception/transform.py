# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Camera optical frame -> world frame, and the crop to the working volume.

The grid is kept: outputs are organized (H, W) arrays with a mask, so later stages can use grid
neighbours. The working volume is the inside of the container grown by a margin in x and y,
from a little below the floor's top (z = 0) up to max_height, and depths (optical z) between
min_depth and max_depth.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from placing_common.cell import Container
from placing_common.geometry import Pose
from placing_perception.jit import kernel
from placing_perception.validation import check_number, organized_mask, organized_planes

__all__ = ['WorkingVolumeConfig', 'WorldCloud', 'to_world', 'to_world_window']


@dataclass(frozen=True)
class WorkingVolumeConfig:
    """
    Crop limits.

    min_depth, max_depth: optical z range kept [m] (thesis: working depth <= 1.5 m; the D435
        sees nothing nearer than about 0.1-0.3 m, and the grasped object may hang there);
    margin: growth of the container's inner footprint in x and y [m]: keeps objects touching
        a wall; more than the wall thickness would keep the walls' tops;
    floor_tolerance: how far below the floor's top points are kept [m] (depth noise);
    max_height: highest world z kept [m] (inf: no limit other than the depth range).
    """

    min_depth: float = 0.1
    max_depth: float = 1.5
    margin: float = 0.01
    floor_tolerance: float = 0.02
    max_height: float = math.inf

    def __post_init__(self) -> None:
        object.__setattr__(self, 'min_depth', check_number('min_depth', self.min_depth, 0.0))
        object.__setattr__(self, 'max_depth',
                           check_number('max_depth', self.max_depth, self.min_depth,
                                        low_open=True, high=100.0))
        object.__setattr__(self, 'margin', check_number('margin', self.margin, -0.2, 1.0))
        object.__setattr__(self, 'floor_tolerance',
                           check_number('floor_tolerance', self.floor_tolerance, 0.0, 1.0))
        object.__setattr__(self, 'max_height',
                           check_number('max_height', self.max_height, 0.0, low_open=True))


@dataclass(frozen=True, eq=False)
class WorldCloud:
    """
    An organized cloud in the world frame.

    planes: (3, H, W) float32 world x, y, z [m] where mask, 0 elsewhere;
    mask: (H, W) bool, valid and inside the working volume;
    depth: (H, W) float32 optical z of each pixel [m] where mask, 0 elsewhere;
    viewpoint: (3,) float64 camera origin in the world [m].
    """

    planes: np.ndarray
    mask: np.ndarray
    depth: np.ndarray
    viewpoint: np.ndarray

    @property
    def count(self) -> int:
        """Return the number of points inside the working volume."""
        return int(np.count_nonzero(self.mask))

    def window(self, rows: slice, cols: slice) -> WorldCloud:
        """Return the sub-grid rows x cols (contiguous copies)."""
        return WorldCloud(np.ascontiguousarray(self.planes[:, rows, cols]),
                          np.ascontiguousarray(self.mask[rows, cols]),
                          np.ascontiguousarray(self.depth[rows, cols]), self.viewpoint)

    def bounding_window(self) -> tuple[slice, slice]:
        """Return the (rows, cols) slices of the smallest window holding every masked pixel."""
        top, bottom, left, right = _window(np.ascontiguousarray(self.mask))
        return slice(top, bottom), slice(left, right)


def _limits(world_T_optical: Pose, container: Container, config: WorkingVolumeConfig) -> tuple:
    """Return the float32 rotation, translation and crop limits the kernels take."""
    matrix = world_T_optical.matrix()
    limits = np.array([config.min_depth, config.max_depth,
                       container.inner_size[0] / 2 + config.margin,
                       container.inner_size[1] / 2 + config.margin,
                       -config.floor_tolerance,
                       config.max_height if math.isfinite(config.max_height) else np.inf],
                      np.float32)
    return (matrix[:3, :3].astype(np.float32), matrix[:3, 3].astype(np.float32), limits,
            matrix[:3, 3].copy())


def to_world(planes, valid, world_T_optical: Pose, container: Container,
             config: WorkingVolumeConfig | None = None) -> WorldCloud:
    """
    Transform an organized cloud to the world and crop it.

    planes: (3, H, W) x, y, z [m] in the camera optical frame, finite everywhere (invalid
    pixels may hold any finite value; TemporalFilter.apply_planes returns 0 there);
    valid: (H, W) bool; world_T_optical: pose of the optical frame in the world;
    container: the known container (inner footprint centred on the world origin, floor top at
    z = 0).
    """
    config = config if config is not None else WorkingVolumeConfig()
    planes = organized_planes(planes)
    shape = planes.shape[1:]
    valid = organized_mask(valid, shape)
    rotation, translation, limits, viewpoint = _limits(world_T_optical, container, config)
    world = np.empty(planes.shape, np.float32)
    depth = np.empty(shape, np.float32)
    mask = np.empty(shape, bool)
    _world_crop(planes, valid, rotation, translation, limits, world, depth, mask)
    return WorldCloud(world, mask, depth, viewpoint)


def to_world_window(planes, valid, world_T_optical: Pose, container: Container,
                    config: WorkingVolumeConfig | None = None) -> WorldCloud:
    """to_world(...).window(*to_world(...).bounding_window()): the cropped cloud's window."""
    cloud = to_world(planes, valid, world_T_optical, container, config)
    top, bottom, left, right = _window(cloud.mask)
    return cloud.window(slice(top, bottom), slice(left, right))


@kernel
def _world_point(planes, i, j, rotation, translation):
    """Return world x, y, z of pixel (i, j) (float32, rotation then translation)."""
    x, y, z = planes[0, i, j], planes[1, i, j], planes[2, i, j]
    wx = rotation[0, 0] * x + rotation[0, 1] * y + rotation[0, 2] * z + translation[0]
    wy = rotation[1, 0] * x + rotation[1, 1] * y + rotation[1, 2] * z + translation[1]
    wz = rotation[2, 0] * x + rotation[2, 1] * y + rotation[2, 2] * z + translation[2]
    return wx, wy, wz


@kernel
def _world_crop(planes, valid, rotation, translation, limits, world, depth, mask):
    """
    Write world planes, optical depth and the working-volume mask (0 outside it), one pass.

    limits: min depth, max depth, half x, half y, lowest z, highest z.
    """
    height, width = mask.shape
    for i in range(height):
        for j in range(width):
            z = planes[2, i, j]
            wx, wy, wz = _world_point(planes, i, j, rotation, translation)
            inside = (valid[i, j] & (z >= limits[0]) & (z <= limits[1])
                      & (abs(wx) <= limits[2]) & (abs(wy) <= limits[3])
                      & (wz >= limits[4]) & (wz <= limits[5]))
            mask[i, j] = inside
            zero = np.float32(0)
            world[0, i, j] = wx if inside else zero
            world[1, i, j] = wy if inside else zero
            world[2, i, j] = wz if inside else zero
            depth[i, j] = z if inside else zero


@kernel
def _window(mask):
    """Return (top, bottom, left, right) of the smallest window holding mask; 0s if empty."""
    height, width = mask.shape
    top, bottom, left, right = height, 0, width, 0
    for i in range(height):
        for j in range(width):
            if mask[i, j]:
                top, bottom = min(top, i), max(bottom, i + 1)
                left, right = min(left, j), max(right, j + 1)
    if bottom <= top:
        return 0, 0, 0, 0
    return top, bottom, left, right
