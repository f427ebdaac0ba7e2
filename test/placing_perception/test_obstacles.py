# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Obstacle boxes: conservative (every point and every Alg. 5 cuboid covered) and few."""

from __future__ import annotations

import numpy as np
from placing_common.cell import Cell
from placing_eval.sim.synthetic import add_depth_noise, CameraModel, cluttered_scene, render
from placing_perception.errors import ConfigError
from placing_perception.obstacles import (estimate_obstacles, ObstacleConfig,
                                          points_inside_boxes, quad_cuboids)
from placing_perception.transform import to_world
import pytest


@pytest.fixture(scope='module')
def world_cloud():
    cell = Cell()
    camera = CameraModel(width=320, height=180)
    rng = np.random.default_rng(3)
    xyz = add_depth_noise(render(camera, cell.camera_pose, cluttered_scene()), camera, rng)
    xyz[rng.random(xyz.shape[:2]) < 0.05] = 0
    planes = np.ascontiguousarray(xyz.transpose(2, 0, 1))
    return cell, to_world(planes, planes[2] > 0, cell.camera_pose, cell.container)


def box_corners(centers: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
    return (centers[:, None, :] + sizes[:, None, :] / 2 * signs[None]).reshape(-1, 3)


@pytest.mark.parametrize('config', [ObstacleConfig(), ObstacleConfig(quad_block=1),
                                    ObstacleConfig(cell_size=0.02, height_step=0.03,
                                                   quad_block=3)])
def test_conservative_and_far_fewer_boxes(world_cloud, config):
    cell, cloud = world_cloud
    result = estimate_obstacles(cloud.planes, cloud.mask, cell.container, config)
    points = np.stack([cloud.planes[i][cloud.mask] for i in range(3)], axis=1)
    assert points_inside_boxes(points, result.centers, result.sizes, tolerance=0.0).all()
    quad_centers, quad_sizes = quad_cuboids(cloud.planes, cloud.mask, config)
    assert len(quad_centers) > 10000
    assert result.block_count <= len(quad_centers) / config.quad_block ** 2 + 400
    corners = box_corners(quad_centers, quad_sizes)
    assert points_inside_boxes(corners, result.centers, result.sizes, tolerance=0.0).all()
    assert result.merged_count < len(quad_centers) / 50
    merged_top = (result.centers[:, 2] + result.sizes[:, 2] / 2)[:result.merged_count]
    assert merged_top.max() <= points[:, 2].max() + config.height_step + 1e-4
    bottoms = (result.centers[:, 2] - result.sizes[:, 2] / 2)[:result.merged_count]
    assert np.allclose(bottoms, config.floor_height)
    assert len(result.centers) == result.merged_count + 5


def test_inflation_grows_each_quad_base():
    planes = np.zeros((3, 2, 2), np.float32)
    planes[0] = [[0.0, 0.0], [0.1, 0.1]]
    planes[1] = [[0.0, 0.2], [0.0, 0.2]]
    planes[2] = 0.3
    centers, sizes = quad_cuboids(planes, np.ones((2, 2), bool))
    assert np.allclose(sizes, [[0.11, 0.22, 0.3]]) and np.allclose(centers, [[0.05, 0.1, 0.15]])


def test_degenerate_inputs(world_cloud):
    cell, cloud = world_cloud
    empty = estimate_obstacles(cloud.planes, np.zeros_like(cloud.mask), cell.container)
    assert empty.merged_count == 0 and len(empty.centers) == 5
    row = estimate_obstacles(cloud.planes[:, :1], cloud.mask[:1], None)
    points = np.stack([cloud.planes[i][:1][cloud.mask[:1]] for i in range(3)], axis=1)
    points = points[points[:, 2] > 0]
    assert points_inside_boxes(points, row.centers, row.sizes, tolerance=0.0).all()
    with pytest.raises(ConfigError):
        ObstacleConfig(inflation=0.9)
