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
from placing_perception.validation import check_number, organized_mask, organized_planes

__all__ = ['WorkingVolumeConfig', 'WorldCloud', 'to_world']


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
        rows = np.flatnonzero(self.mask.any(axis=1))
        cols = np.flatnonzero(self.mask.any(axis=0))
        if len(rows) == 0:
            return slice(0, 0), slice(0, 0)
        return slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1)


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
    matrix = world_T_optical.matrix()
    rotation = matrix[:3, :3].astype(np.float32)
    translation = matrix[:3, 3].astype(np.float32)
    depth = planes[2]
    mask = valid & (depth >= np.float32(config.min_depth))
    mask &= depth <= np.float32(config.max_depth)
    world = (rotation @ planes.reshape(3, -1)).reshape((3,) + shape)
    world += translation[:, None, None]
    half_x = np.float32(container.inner_size[0] / 2 + config.margin)
    half_y = np.float32(container.inner_size[1] / 2 + config.margin)
    mask &= np.abs(world[0]) <= half_x
    mask &= np.abs(world[1]) <= half_y
    mask &= world[2] >= np.float32(-config.floor_tolerance)
    if math.isfinite(config.max_height):
        mask &= world[2] <= np.float32(config.max_height)
    world *= mask
    return WorldCloud(world, mask, depth * mask, matrix[:3, 3].copy())
