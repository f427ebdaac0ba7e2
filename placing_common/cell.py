# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The robot cell: the known support (a roller container or an open table), the camera, the robot.

A cell file (config/cell.yaml) names the world frame, either a `container:` or a `table:` (the
surface objects are placed on or in), the camera extrinsic and the robot base. Every key is
checked: an unknown one (a typo such as `postion:`) is refused with the valid ones named.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import pathlib

import numpy as np
from placing_common.errors import CellError
from placing_common.geometry import Pose
from placing_common.resources import config_file
import yaml

__all__ = ['Cell', 'Container', 'Table', 'DEFAULT_CELL_FILE', 'load_cell', 'cell_from_mapping']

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
        """Validate: positive finite lengths."""
        object.__setattr__(self, 'inner_size', _size('container inner_size', self.inner_size))
        for name in ('wall_height', 'wall_thickness', 'floor_thickness'):
            object.__setattr__(self, name, _length(f'container {name}', getattr(self, name)))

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
class Table:
    """
    An open table (or a shelf board): a top plate, axis-aligned in the world frame, no walls.

    The top surface is the plane z = 0, centred on the world origin. inner_size: (x, y) of the
    top [m] (the name is shared with Container: the footprint objects are placed on);
    thickness: of the top plate [m].
    """

    inner_size: tuple = (1.2, 0.8)
    thickness: float = 0.03

    def __post_init__(self) -> None:
        """Validate: positive finite lengths."""
        object.__setattr__(self, 'inner_size', _size('table size', self.inner_size))
        object.__setattr__(self, 'thickness', _length('table thickness', self.thickness))

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the top plate as (1, 3) centres and (1, 3) sizes [m]."""
        sx, sy = self.inner_size
        return (np.array([[0.0, 0.0, -self.thickness / 2]]),
                np.array([[sx, sy, self.thickness]]))

    def contains_xy(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Return (N,) bool: which (N, 2) points lie over the top, shrunk by margin [m]."""
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        half = np.array(self.inner_size) / 2 - margin
        return np.all(np.abs(xy) <= half, axis=1)


@dataclass(frozen=True)
class Cell:
    """
    World frame name, the support, the camera pose (world_T_optical) and the robot base.

    container: the Container or Table that objects are placed in or on.
    """

    world_frame: str = 'world'
    container: Container | Table = field(default_factory=Container)
    camera_frame: str = 'camera_depth_optical_frame'
    camera_pose: Pose = field(default_factory=lambda: Pose(
        [0.0, 0.0, 0.85], [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]))
    robot_base: Pose = field(default_factory=lambda: Pose([-0.55, 0.0, 0.30]))


_KEYS = {
    '': {'world_frame', 'container', 'table', 'camera', 'robot'},
    'container': {'inner_size', 'wall_height', 'wall_thickness', 'floor_thickness'},
    'table': {'size', 'thickness'},
    'camera': {'frame_id', 'position', 'orientation'},
    'robot': {'base_position', 'base_orientation'},
}


def load_cell(path: str | pathlib.Path = DEFAULT_CELL_FILE) -> Cell:
    """Read a cell file (see config/cell.yaml); missing keys keep their defaults."""
    try:
        with open(path, encoding='utf-8') as stream:
            data = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as err:
        raise CellError(f'cannot read the cell file {path}: {err}') from err
    try:
        return cell_from_mapping(data)
    except CellError as err:
        raise CellError(f'{path}: {err}') from err


def cell_from_mapping(data: dict | None) -> Cell:
    """Build a Cell from a cell file's mapping; CellError names an unknown or bad key."""
    data = _section(data, '')
    if 'container' in data and 'table' in data:
        raise CellError('a cell has a container or a table, not both')
    defaults = Cell()
    camera = _section(data.get('camera'), 'camera')
    robot = _section(data.get('robot'), 'robot')
    try:
        if 'table' in data:
            table = _section(data['table'], 'table')
            support = Table(**({'inner_size': table.pop('size')} if 'size' in table else {}),
                            **table)
        else:
            support = Container(**_section(data.get('container'), 'container'))
        return Cell(
            world_frame=str(data.get('world_frame', defaults.world_frame)),
            container=support,
            camera_frame=str(camera.get('frame_id', defaults.camera_frame)),
            camera_pose=Pose(camera.get('position', defaults.camera_pose.position),
                             camera.get('orientation', defaults.camera_pose.orientation)),
            robot_base=Pose(robot.get('base_position', defaults.robot_base.position),
                            robot.get('base_orientation', defaults.robot_base.orientation)),
        )
    except CellError:
        raise
    except (TypeError, ValueError) as err:
        raise CellError(str(err)) from err


def _section(data, name: str) -> dict:
    label = f'section {name!r}' if name else 'the cell file'
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise CellError(f'{label} must be a mapping, got {type(data).__name__}')
    unknown = sorted(set(map(str, data)) - _KEYS[name])
    if unknown:
        where = f' in {name!r}' if name else ''
        raise CellError(f'unknown key{"s" if len(unknown) > 1 else ""} {unknown}{where}; '
                        f'valid: {sorted(_KEYS[name])}')
    return dict(data)


def _length(name: str, value) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError) as err:
        raise CellError(f'{name} must be a length [m], got {value!r}') from err
    if not (math.isfinite(value) and value > 0):
        raise CellError(f'{name} must be positive and finite [m], got {value}')
    return value


def _size(name: str, value) -> tuple:
    try:
        size = tuple(float(v) for v in value)
    except (TypeError, ValueError) as err:
        raise CellError(f'{name} must be two positive lengths [m], got {value!r}') from err
    if len(size) != 2 or not all(math.isfinite(v) and v > 0 for v in size):
        raise CellError(f'{name} must be two positive lengths [m], got {size}')
    return size
