# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The robot cell: the known roller container, the camera extrinsic and the robot base."""

from __future__ import annotations

from dataclasses import dataclass, field
import pathlib

import numpy as np
from placing_common.geometry import Pose
from placing_common.resources import config_file
import yaml

__all__ = ['Cell', 'Container', 'DEFAULT_CELL_FILE', 'load_cell']

DEFAULT_CELL_FILE = config_file('cell.yaml')


@dataclass(frozen=True)
class Container:
    """
    A roller container: a floor plate and four walls, axis-aligned in the world frame.

    The floor's top surface is the plane z = 0, centred on the world origin.
    inner_size: (x, y) inside dimensions [m]; wall_height above the floor top [m];
    wall_thickness, floor_thickness [m].
    """

    inner_size: tuple = (0.60, 0.80)
    wall_height: float = 0.45
    wall_thickness: float = 0.02
    floor_thickness: float = 0.03

    def __post_init__(self) -> None:
        size = tuple(float(v) for v in self.inner_size)
        if len(size) != 2 or min(size) <= 0:
            raise ValueError(f'container inner_size must be two positive lengths, got {size}')
        for name in ('wall_height', 'wall_thickness', 'floor_thickness'):
            if not float(getattr(self, name)) > 0:
                raise ValueError(f'container {name} must be positive')
        object.__setattr__(self, 'inner_size', size)

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the floor and the four walls as (5, 3) centres and (5, 3) sizes [m]."""
        sx, sy = self.inner_size
        t, h, f = self.wall_thickness, self.wall_height, self.floor_thickness
        outer_x, outer_y = sx + 2 * t, sy + 2 * t
        centers = np.array([
            [0.0, 0.0, -f / 2],
            [-(sx + t) / 2, 0.0, (h - f) / 2],
            [(sx + t) / 2, 0.0, (h - f) / 2],
            [0.0, -(sy + t) / 2, (h - f) / 2],
            [0.0, (sy + t) / 2, (h - f) / 2],
        ])
        sizes = np.array([
            [outer_x, outer_y, f],
            [t, outer_y, h + f],
            [t, outer_y, h + f],
            [sx, t, h + f],
            [sx, t, h + f],
        ])
        return centers, sizes

    def contains_xy(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Return (N,) bool: which (N, 2) points lie inside the walls, shrunk by margin [m]."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        half = np.array(self.inner_size) / 2 - margin
        return np.all(np.abs(xy) <= half, axis=1)


@dataclass(frozen=True)
class Cell:
    """World frame name, the container, the camera pose (world_T_optical) and the robot base."""

    world_frame: str = 'world'
    container: Container = field(default_factory=Container)
    camera_frame: str = 'camera_depth_optical_frame'
    camera_pose: Pose = field(default_factory=lambda: Pose(
        [0.0, 0.0, 0.85], [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]))
    robot_base: Pose = field(default_factory=lambda: Pose([-0.55, 0.0, 0.30]))


def load_cell(path: str | pathlib.Path = DEFAULT_CELL_FILE) -> Cell:
    """Read a cell file (see config/cell.yaml); missing keys keep their defaults."""
    with open(path, encoding='utf-8') as stream:
        data = yaml.safe_load(stream) or {}
    defaults = Cell()
    container = Container(**data.get('container', {}))
    camera = data.get('camera', {})
    robot = data.get('robot', {})
    return Cell(
        world_frame=str(data.get('world_frame', defaults.world_frame)),
        container=container,
        camera_frame=str(camera.get('frame_id', defaults.camera_frame)),
        camera_pose=Pose(camera.get('position', defaults.camera_pose.position),
                         camera.get('orientation', defaults.camera_pose.orientation)),
        robot_base=Pose(robot.get('base_position', defaults.robot_base.position),
                        robot.get('base_orientation', defaults.robot_base.orientation)),
    )
