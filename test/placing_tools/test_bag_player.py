# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The bag player delivers every frame of a bag to a subscriber in a live ROS graph."""

from __future__ import annotations

import time

from msg_adapters.factories import RosbagsFactory
from msg_adapters.pointcloud import organized_to_pointcloud2, pointcloud2_to_organized
import numpy as np
from placing_eval.sim.bag_io import MSGTYPE, TOPIC, typestore, write_bag
import pytest

rclpy = pytest.importorskip('rclpy')
from placing_tools.bag_player import (BagPlayer, BagPlayerError, parse_remaps,  # noqa: E402, I100
                                      PLAYER_QOS)
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

pytestmark = pytest.mark.ros

FRAMES = 6
PERIOD_NS = 33_333_333


def _make_bag(path, frames: int = FRAMES):
    """Write a bag of small organized clouds whose first point carries the frame number."""
    store, factory = typestore(), RosbagsFactory(typestore())
    sent = []

    def messages():
        for index in range(frames):
            xyz = np.zeros((6, 8, 3), dtype=np.float32)
            xyz[..., 2] = 0.5
            xyz[0, 0] = (index, 0.0, 1.0)
            msg = organized_to_pointcloud2(xyz, np.full((6, 8, 3), 9, np.uint8),
                                           frame_id='camera_depth_optical_frame',
                                           stamp_ns=1_000_000_000 + index * PERIOD_NS,
                                           factory=factory)
            sent.append(xyz)
            yield 1_000_000_000 + index * PERIOD_NS, bytes(store.serialize_cdr(msg, MSGTYPE))

    write_bag(path, messages(), zstd_level=1)
    return sent


def _play(ctx, bag, overrides, topic=TOPIC, timeout=20.0):
    from sensor_msgs.msg import PointCloud2
    listener = rclpy.create_node('listener', context=ctx)
    received = []
    listener.create_subscription(PointCloud2, topic, received.append, PLAYER_QOS)
    player = BagPlayer(context=ctx, parameter_overrides=[
        Parameter('bag', value=str(bag))] + overrides)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(listener)
    executor.add_node(player)
    began = time.monotonic()
    try:
        # Let discovery match the endpoints before the first message goes out.
        while listener.count_publishers(topic) < 1 and time.monotonic() - began < timeout:
            executor.spin_once(timeout_sec=0.05)
        executor.spin_until_future_complete(player.finished, timeout_sec=timeout)
        end = time.monotonic() + 1.0
        while len(received) < player.published and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        return player.published, received, time.monotonic() - began
    finally:
        executor.shutdown()
        player.destroy_node()
        listener.destroy_node()


def test_player_delivers_every_frame(ros_context, tmp_path):
    sent = _make_bag(tmp_path / 'bag')
    published, received, _ = _play(ros_context, tmp_path / 'bag', [Parameter('rate', value=4.0)])
    assert published == FRAMES
    assert len(received) == FRAMES
    for index, msg in enumerate(received):
        cloud = pointcloud2_to_organized(msg)
        assert cloud.shape == (6, 8)
        np.testing.assert_array_equal(cloud.xyz, sent[index])
        assert cloud.stamp_ns == 1_000_000_000 + index * PERIOD_NS


def test_player_keeps_recorded_timing_scaled_by_rate(ros_context, tmp_path):
    _make_bag(tmp_path / 'bag', frames=10)
    recorded = 9 * PERIOD_NS * 1e-9  # 0.3 s between first and last message
    _, received, elapsed = _play(ros_context, tmp_path / 'bag', [Parameter('rate', value=0.5)])
    assert len(received) == 10
    assert elapsed >= recorded / 0.5 * 0.9


def test_player_remaps_and_loops(ros_context, tmp_path):
    _make_bag(tmp_path / 'bag', frames=3)
    from sensor_msgs.msg import PointCloud2
    listener = rclpy.create_node('listener', context=ros_context)
    received = []
    listener.create_subscription(PointCloud2, '/points', received.append, PLAYER_QOS)
    player = BagPlayer(context=ros_context, parameter_overrides=[
        Parameter('bag', value=str(tmp_path / 'bag')), Parameter('rate', value=10.0),
        Parameter('loop', value=True), Parameter('remap', value=[f'{TOPIC}:=/points'])])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(listener)
    executor.add_node(player)
    try:
        end = time.monotonic() + 20.0
        while len(received) < 7 and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert len(received) >= 7  # more than two rounds of three
        assert player.rounds >= 2 and not player.finished.done()
        stamps = [pointcloud2_to_organized(msg).stamp_ns for msg in received]
        # Each round continues the stream: stamps grow by one recorded period throughout.
        np.testing.assert_array_equal(np.diff(stamps), PERIOD_NS)
        assert player.round_ns == 3 * PERIOD_NS
    finally:
        executor.shutdown()
        player.destroy_node()
        listener.destroy_node()


def test_player_refuses_bad_parameters(ros_context, tmp_path):
    _make_bag(tmp_path / 'bag', frames=1)
    with pytest.raises(BagPlayerError, match='bag'):
        BagPlayer(context=ros_context)
    with pytest.raises(BagPlayerError, match='topics'):
        BagPlayer(context=ros_context, parameter_overrides=[
            Parameter('bag', value=str(tmp_path / 'bag')),
            Parameter('topics', value=['/nothing'])])
    with pytest.raises(BagPlayerError, match='does not exist'):
        BagPlayer(context=ros_context, parameter_overrides=[
            Parameter('bag', value=str(tmp_path / 'missing'))])
    with pytest.raises(Exception, match='rate'):
        BagPlayer(context=ros_context, parameter_overrides=[
            Parameter('bag', value=str(tmp_path / 'bag')), Parameter('rate', value=0.0)])


def test_parse_remaps():
    assert parse_remaps(['/a:=/b', ' /c := /d ']) == {'/a': '/b', '/c': '/d'}
    with pytest.raises(BagPlayerError):
        parse_remaps(['/a=/b'])


def test_restamp_sets_the_current_time(ros_context, tmp_path):
    _make_bag(tmp_path / 'bag', frames=3)
    before = rclpy.clock.Clock().now().nanoseconds
    _, received, _ = _play(ros_context, tmp_path / 'bag', [Parameter('rate', value=10.0),
                                                           Parameter('restamp', value=True)])
    after = rclpy.clock.Clock().now().nanoseconds
    stamps = [pointcloud2_to_organized(msg).stamp_ns for msg in received]
    assert len(stamps) == 3 and all(before <= s <= after for s in stamps)
    assert stamps == sorted(stamps)
