# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The whole pipeline on synthetic D435 frames of a cluttered container."""

from __future__ import annotations

import numpy as np
from placing_common.cell import Cell
from placing_common.geometry import Pose
from placing_eval.sim.synthetic import (add_depth_noise, CameraModel, cluttered_scene,
                                        container_scene, render)
from placing_perception import pipeline as pipeline_module
from placing_perception.errors import ConfigError
from placing_perception.obstacles import points_inside_boxes
from placing_perception.pipeline import (PerceptionConfig, PerceptionPipeline, PerceptionStatus,
                                         STAGES)
import pytest
from scipy.spatial.transform import Rotation

CAMERA = CameraModel()


@pytest.fixture(scope='module')
def frames():
    rng = np.random.default_rng(7)
    clean = render(CAMERA, Cell().camera_pose, cluttered_scene())
    return [add_depth_noise(clean, CAMERA, rng) for _ in range(4)]


def test_cluttered_scene(frames):
    pipeline = PerceptionPipeline()
    for frame in frames:
        result = pipeline.process(frame, stamp_ns=42, frame_id='camera_depth_optical_frame')
    assert result.status == PerceptionStatus.OK
    assert set(STAGES) | {'total'} == set(result.timings_ms)
    scene = result.scene
    assert scene.frame_id == 'world' and scene.stamp_ns == 42
    heights = sorted(round(region.height, 2) for region in scene.regions)
    # floor and the three box tops; the top of the ball (a cap of about 0.16 m) is rejected as
    # bent (it passed the thesis's post-filter)
    for expected in (0.0, 0.12, 0.2, 0.32):
        assert any(abs(h - expected) < 0.01 for h in heights), heights
    assert not any(abs(h - 0.16) < 0.01 for h in heights)
    assert any(c.reason == 'bent' for c in result.candidates)
    tilted = [c for c in result.candidates if c.reason == 'tilt']
    assert tilted and all(abs(c.tilt - 0.1) < 0.02 for c in tilted)
    top = max(scene.regions, key=lambda region: region.height)
    # the outline loses about two grid pixels (1 cm) along each depth edge: no normals there
    assert 0.8 * 0.26 * 0.30 < top.area <= 0.26 * 0.30
    assert abs(abs(top.major_axis[1]) - 1.0) < 0.05
    assert np.all(np.abs(scene.support_points[top.point_indices, 2] - 0.32) < 0.01)
    assert points_inside_boxes(scene.support_points, scene.obstacle_centers,
                               scene.obstacle_sizes).all()
    assert len(scene.obstacle_centers) < 1000


def test_result_labels_number_the_candidates(frames):
    result = PerceptionPipeline().process(frames[0])
    assert result.labels.shape == result.planes.shape[1:]
    # a candidate per label that holds points (the refinement leaves some numbers unused)
    assert {c.label for c in result.candidates} == set(np.unique(result.labels)) - {0}
    accepted = iter(result.scene.regions)
    for candidate in result.candidates:
        members = result.labels == candidate.label
        assert np.count_nonzero(members) == candidate.points
        if candidate.accepted:
            region = next(accepted)
            # a region's support points are its label's pixels, in the same row-major order
            np.testing.assert_array_equal(result.scene.support_points[region.point_indices],
                                          result.planes[:, members].T)


def test_degenerate_inputs_give_empty_scenes():
    pipeline = PerceptionPipeline()
    blank = np.zeros((720, 1280, 3), np.float32)
    result = pipeline.process(blank)
    assert result.status == PerceptionStatus.EMPTY and not result.scene.regions
    assert len(result.scene.obstacle_centers) == 5
    nan = np.full((48, 64, 3), np.nan, np.float32)
    assert pipeline.process(nan).status == PerceptionStatus.EMPTY
    tiny = np.full((1, 1, 3), 0.5, np.float32)
    assert pipeline.process(tiny).status in (PerceptionStatus.OK, PerceptionStatus.EMPTY)
    other = pipeline.process(blank, frame_id='camera_color_optical_frame')
    assert other.status == PerceptionStatus.FRAME_MISMATCH and 'camera_color' in other.reason


@pytest.fixture(scope='module')
def empty_container_frames():
    rng = np.random.default_rng(1)
    clean = render(CAMERA, Cell().camera_pose, container_scene())
    return [add_depth_noise(clean, CAMERA, rng) for _ in range(3)]


@pytest.mark.parametrize('pitch_deg, floor_found', [(0.0, True), (4.0, True), (5.0, False)])
def test_pitched_camera_transform(empty_container_frames, pitch_deg, floor_found):
    """
    Thesis figure 3.11: tilt the scene by adding pitch to the camera transform.

    With the thesis's bound of 0.08 rad (4.58 degrees) the floor is still accepted at 4 degrees
    and rejected at 5; the thesis reports losing it at about 4 degrees.
    """
    cell = Cell()
    pitch = Rotation.from_euler('y', np.radians(pitch_deg))
    pose = Pose(cell.camera_pose.position,
                (pitch * Rotation.from_quat(cell.camera_pose.orientation)).as_quat())
    pipeline = PerceptionPipeline(PerceptionConfig(), cell)
    for frame in empty_container_frames:
        result = pipeline.process(frame, world_T_optical=pose)
    floor = max(result.candidates, key=lambda candidate: candidate.points)
    assert floor.points > 12000
    assert floor.tilt == pytest.approx(np.radians(pitch_deg), abs=0.005)
    assert floor.accepted == floor_found


def test_config_types_are_checked():
    with pytest.raises(ConfigError):
        PerceptionConfig(hope=0.02)


def test_support_cloud_kernel_equals_numpy():
    rng = np.random.default_rng(11)
    planes = rng.normal(size=(3, 30, 40)).astype(np.float32)
    mask = rng.random((30, 40)) < 0.6
    mask[0, 0] = False  # a pixel before the first point
    points, index = pipeline_module._support_cloud(planes, mask)
    np.testing.assert_array_equal(points, np.stack([planes[i][mask] for i in range(3)], axis=1))
    assert points.dtype == np.float32
    np.testing.assert_array_equal(index, np.cumsum(mask.ravel()).reshape(mask.shape) - 1)
