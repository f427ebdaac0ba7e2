# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Camera -> world with the cell's extrinsic, and the crop to the working volume."""

from __future__ import annotations

import numpy as np
from placing_common.cell import Cell
from placing_common.geometry import Pose
from placing_perception.errors import ConfigError
from placing_perception.transform import to_world, WorkingVolumeConfig
import pytest


def test_cell_extrinsic_maps_optical_axes():
    cell = Cell()
    points = np.array([[0.0, 0.0, 0.85], [0.1, 0.0, 0.5], [0.0, 0.2, 0.6], [0.0, 0.0, 1.6],
                       [0.0, 0.0, 0.05], [0.0, 0.35, 0.85], [0.0, 0.0, 0.0]], np.float32)
    planes = np.ascontiguousarray(points.T.reshape(3, 1, -1))
    cloud = to_world(planes, planes[2] > 0, cell.camera_pose, cell.container)
    world = cloud.planes[:, 0].T
    assert np.allclose(world[0], [0.0, 0.0, 0.0], atol=1e-6)
    assert np.allclose(world[1], [0.0, 0.1, 0.35], atol=1e-6)
    assert np.allclose(world[2], [0.2, 0.0, 0.25], atol=1e-6)
    # too deep, too near, beyond the x walls, invalid
    assert cloud.mask[0].tolist() == [True, True, True, False, False, False, False]
    assert np.all(cloud.planes[:, 0, ~cloud.mask[0]] == 0) and cloud.depth[0, 1] == np.float32(0.5)
    assert np.allclose(cloud.viewpoint, [0.0, 0.0, 0.85])


def test_margin_floor_tolerance_and_window():
    cell = Cell()
    pose = Pose([0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0])
    world = np.array([[0.305, 0.0, 0.1], [0.315, 0.0, 0.1], [0.0, 0.0, -0.01],
                      [0.0, 0.0, -0.03], [0.0, 0.405, 0.2]])
    optical = (world - pose.position) @ pose.matrix()[:3, :3]
    planes = np.zeros((3, 3, 4), np.float32)
    planes[:, 1, :4] = optical[:4].T
    planes[:, 2, 2] = optical[4]
    cloud = to_world(planes, planes[2] > 0, pose, cell.container,
                     WorkingVolumeConfig(margin=0.01))
    assert cloud.mask[1].tolist() == [True, False, True, False] and cloud.mask[2, 2]
    rows, cols = cloud.bounding_window()
    assert (rows, cols) == (slice(1, 3), slice(0, 3))
    window = cloud.window(rows, cols)
    assert window.planes.shape == (3, 2, 3) and window.count == cloud.count == 3


def test_config_validation():
    with pytest.raises(ConfigError):
        WorkingVolumeConfig(min_depth=1.0, max_depth=0.5)
    with pytest.raises(ConfigError):
        WorkingVolumeConfig(max_height=0)
