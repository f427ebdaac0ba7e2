# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Rigid transforms as plain data: a position and a unit quaternion."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ['Pose']


def _vector(values, size: int, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64).reshape(-1)
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise ValueError(f'{name} must be {size} finite numbers, got {values!r}')
    return array


@dataclass(frozen=True)
class Pose:
    """
    Pose of a child frame in a parent frame.

    position: (3,) float64 [m]; orientation: (4,) float64 unit quaternion (x, y, z, w), as in
    geometry_msgs/Pose. A quaternion that is not of unit length is normalised; a zero one is
    refused.
    """

    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    orientation: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))

    def __post_init__(self) -> None:
        position = _vector(self.position, 3, 'position')
        orientation = _vector(self.orientation, 4, 'orientation')
        norm = float(np.linalg.norm(orientation))
        if norm < 1e-9:
            raise ValueError('orientation must be a non-zero quaternion (x, y, z, w)')
        object.__setattr__(self, 'position', position)
        object.__setattr__(self, 'orientation', orientation / norm)

    @classmethod
    def from_matrix(cls, matrix: np.ndarray) -> Pose:
        """Build from a (4, 4) homogeneous transform parent_T_child."""
        matrix = np.asarray(matrix, dtype=np.float64)
        if matrix.shape != (4, 4):
            raise ValueError(f'a homogeneous transform is 4 x 4, got {matrix.shape}')
        return cls(matrix[:3, 3], Rotation.from_matrix(matrix[:3, :3]).as_quat())

    @classmethod
    def from_xyz_yaw(cls, xyz, yaw: float) -> Pose:
        """Build from a position [m] and a rotation about +z [rad]."""
        return cls(xyz, Rotation.from_euler('z', yaw).as_quat())

    def matrix(self) -> np.ndarray:
        """Return the (4, 4) homogeneous transform parent_T_child."""
        out = np.eye(4)
        out[:3, :3] = Rotation.from_quat(self.orientation).as_matrix()
        out[:3, 3] = self.position
        return out

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Pose):
            return NotImplemented
        return bool(np.array_equal(self.position, other.position)
                    and np.array_equal(self.orientation, other.orientation))

    __hash__ = None
