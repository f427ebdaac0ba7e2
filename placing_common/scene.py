# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The perception core's output: obstacle cuboids and horizontal support regions."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ['Region', 'Scene']


def _array(values, dtype, shape_tail: tuple, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=dtype)
    if array.size == 0:
        array = array.reshape((0,) + shape_tail)
    if array.ndim != 1 + len(shape_tail) or array.shape[1:] != shape_tail:
        want = ' x '.join(['N'] + [str(s) for s in shape_tail])
        raise ValueError(f'{name} must be {want}, got shape {array.shape}')
    return array


@dataclass(frozen=True, eq=False)
class Region:
    """
    A horizontal support region in the world frame (+z up).

    Attributes
    ----------
    id : int
        Unique within one Scene.
    height : float
        Mean z of the region's points [m].
    centroid : (3,) float64
        Mean of the region's points [m].
    major_axis, minor_axis : (3,) float64
        Horizontal principal axes (unit, z = 0); major_axis carries the larger variance and
        (major, minor, +z) is right-handed.
    area : float
        Area of the outline polygon [m^2].
    tilt : float
        Angle between the least-squares plane normal and +z [rad].
    curvature : float
        Surface variation l0 / (l0 + l1 + l2) of the point covariance [1].
    outline : (K, 2) float64
        Outline polygon in the xy plane, counter-clockwise seen from above [m].
    point_indices : (M,) uint32
        Indices of the region's points into Scene.support_points.

    """

    id: int  # noqa: A003
    height: float
    centroid: np.ndarray
    major_axis: np.ndarray
    minor_axis: np.ndarray
    area: float
    tilt: float
    curvature: float
    outline: np.ndarray
    point_indices: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, 'id', int(self.id))
        for name in ('height', 'area', 'tilt', 'curvature'):
            object.__setattr__(self, name, float(getattr(self, name)))
        for name in ('centroid', 'major_axis', 'minor_axis'):
            vector = np.asarray(getattr(self, name), dtype=np.float64).reshape(-1)
            if vector.shape != (3,):
                raise ValueError(f'Region.{name} must have 3 components, got {vector.shape}')
            object.__setattr__(self, name, vector)
        object.__setattr__(self, 'outline', _array(self.outline, np.float64, (2,), 'outline'))
        indices = np.asarray(self.point_indices).reshape(-1)
        if indices.size and (not np.issubdtype(indices.dtype, np.integer) or indices.min() < 0):
            raise ValueError('Region.point_indices must be non-negative integers')
        object.__setattr__(self, 'point_indices', indices.astype(np.uint32))


@dataclass(frozen=True, eq=False)
class Scene:
    """
    One processed frame, in the world frame.

    Attributes
    ----------
    frame_id : str
        The world frame.
    stamp_ns : int
        Stamp of the source cloud [ns since the epoch].
    source_frame_id : str
        Frame of the source cloud.
    obstacle_centers, obstacle_sizes : (N, 3) float64
        Axis-aligned obstacle cuboids: centres and full edge lengths [m].
    regions : tuple of Region
        Horizontal support regions.
    support_points : (P, 3) float32
        Cropped, filtered points [m]; Region.point_indices index its rows.
    processing_time : float
        Wall time the pipeline spent on the frame [s].

    """

    frame_id: str = 'world'
    stamp_ns: int = 0
    source_frame_id: str = ''
    obstacle_centers: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    obstacle_sizes: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    regions: tuple = ()
    support_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.float32))
    processing_time: float = 0.0

    def __post_init__(self) -> None:
        centers = _array(self.obstacle_centers, np.float64, (3,), 'obstacle_centers')
        sizes = _array(self.obstacle_sizes, np.float64, (3,), 'obstacle_sizes')
        if centers.shape != sizes.shape:
            raise ValueError(f'{len(centers)} obstacle centres but {len(sizes)} sizes')
        if sizes.size and sizes.min() < 0:
            raise ValueError('obstacle sizes must be non-negative')
        points = _array(self.support_points, np.float32, (3,), 'support_points')
        regions = tuple(self.regions)
        for region in regions:
            if region.point_indices.size and int(region.point_indices.max()) >= len(points):
                raise ValueError(f'region {region.id} indexes beyond the {len(points)} '
                                 'support points')
        object.__setattr__(self, 'obstacle_centers', centers)
        object.__setattr__(self, 'obstacle_sizes', sizes)
        object.__setattr__(self, 'support_points', points)
        object.__setattr__(self, 'regions', regions)
        object.__setattr__(self, 'stamp_ns', int(self.stamp_ns))
        object.__setattr__(self, 'processing_time', float(self.processing_time))
