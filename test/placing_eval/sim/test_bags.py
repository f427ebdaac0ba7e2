# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The committed bags in bags/: realsense-ros's layout, and consistent with their ground truth."""

from __future__ import annotations

import functools
import pathlib

from msg_adapters.pointcloud import pointcloud2_to_organized, PointFieldType
import numpy as np
from placing_common.cell import load_cell
from placing_eval.sim.bag_io import MSGTYPE, TOPIC
from placing_eval.sim.ground_truth import load
from placing_eval.sim.noise import depth_rms
from placing_eval.sim.scenes import SCENE_NAMES
import pytest
from rosbags.highlevel import AnyReader


BAGS = pathlib.Path(__file__).resolve().parents[3] / 'bags'
WIDTH, HEIGHT = 848, 480


@functools.lru_cache(maxsize=None)
def frames(name: str) -> tuple:
    """Return the bag's (timestamp, message) pairs, deserialized with rosbags."""
    with AnyReader([BAGS / name]) as reader:
        assert [(c.topic, c.msgtype) for c in reader.connections] == [(TOPIC, MSGTYPE)]
        return tuple((t, reader.deserialize(raw, c.msgtype))
                     for c, t, raw in reader.messages())


@pytest.mark.parametrize('name', SCENE_NAMES)
def test_bag_is_an_organized_realsense_cloud(name):
    messages = frames(name)
    assert len(messages) >= 10
    stamps = []
    for timestamp, msg in messages:
        assert (msg.height, msg.width) == (HEIGHT, WIDTH)
        layout = [(f.name, f.offset, f.datatype, f.count) for f in msg.fields]
        assert layout == [('x', 0, PointFieldType.FLOAT32, 1), ('y', 4, PointFieldType.FLOAT32, 1),
                          ('z', 8, PointFieldType.FLOAT32, 1),
                          ('rgb', 16, PointFieldType.FLOAT32, 1)]
        assert msg.point_step == 20 and msg.row_step == 20 * WIDTH
        assert not msg.is_bigendian and not msg.is_dense
        assert len(msg.data) == 20 * WIDTH * HEIGHT
        assert msg.header.frame_id == 'camera_depth_optical_frame'
        cloud = pointcloud2_to_organized(msg)
        assert cloud.xyz.shape == (HEIGHT, WIDTH, 3) and cloud.rgb.shape == (HEIGHT, WIDTH, 3)
        assert 0.5 < cloud.valid.mean() < 1.0
        assert np.all(cloud.xyz[~cloud.valid] == 0.0)
        assert np.all(cloud.xyz[..., 2][cloud.valid] > 0.1)
        assert cloud.stamp_ns == timestamp
        stamps.append(timestamp)
    steps = np.diff(stamps)
    assert steps.min() >= 33_333_333 and steps.max() <= 33_333_334
    # Frames differ: the noise changes from frame to frame.
    first, second = (pointcloud2_to_organized(m).xyz[..., 2] for _, m in messages[:2])
    assert np.mean(first != second) > 0.2


@pytest.mark.parametrize('name', SCENE_NAMES)
def test_ground_truth_matches_the_cell(name):
    truth = load(BAGS / name)
    cell = load_cell()
    assert truth.scene == name and truth.recording['frames'] == len(frames(name))
    assert truth.container == cell.container
    assert truth.camera_pose == cell.camera_pose
    assert (truth.camera.width, truth.camera.height) == (WIDTH, HEIGHT)
    assert truth.objects[0].name == 'container' and len(truth.objects) >= 2
    assert (BAGS / f'{name}.png').stat().st_size > 10_000


def _world_points(truth, msg):
    cloud = pointcloud2_to_organized(msg)
    return truth.optical_to_world(cloud.xyz[cloud.valid])


@pytest.mark.parametrize('name', SCENE_NAMES)
def test_cloud_agrees_with_the_support_surfaces(name):
    truth = load(BAGS / name)
    points = _world_points(truth, frames(name)[0][1])
    camera_z = truth.camera_pose.position[2]
    checked = 0
    for surface in truth.surfaces:
        if surface.area < 0.002:  # lids, caps and slivers: too few pixels to judge
            continue
        sigma = float(depth_rms(camera_z - surface.height, truth.camera.fx, truth.noise))
        tolerance = 4 * sigma + surface.tolerance + truth.noise.depth_unit * 1.5
        above = points[surface.exposed(points[:, :2], margin=0.01)]
        dz = above[:, 2] - surface.height
        if surface.kind == 'film':
            # The camera sees through the film: nothing rises above it.
            assert np.mean(dz <= tolerance) > 0.99, surface.name
            continue
        if surface.visible_fraction < 0.3:
            continue
        assert len(above) > 100, surface.name
        assert np.mean(np.abs(dz) <= tolerance) > 0.9, surface.name
        # A good share of the exposed, visible area has points (1 cm cells).
        cells = {tuple(c) for c in np.floor(above[:, :2] / 0.01).astype(int)}
        seen = len(cells) * 1e-4 / surface.area
        assert seen > 0.6 * surface.visible_fraction, surface.name
        checked += 1
    assert checked >= 2
