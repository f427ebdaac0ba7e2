# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""perception_node in a live graph: fed a recorded bag's raw frames, it publishes scenes."""

import pathlib
import time

from msg_adapters.pointcloud import organized_to_pointcloud2
from msg_adapters.scene import msg_to_scene
import numpy as np
from placing_perception.parameters import SCHEMA
import pytest

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
import yaml  # noqa: E402

BAGS = pathlib.Path(__file__).resolve().parents[2] / 'bags'
TOPIC = '/camera/camera/depth/color/points'


def raw_frames(name: str) -> list[bytes]:
    bag = BAGS / name
    if not bag.is_dir():
        pytest.skip(f'bag {name} not generated')
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic == TOPIC]
        return [bytes(raw) for _, _, raw in reader.messages(connections=connections)]


class Graph:
    """A perception node, a camera publisher and a scene listener on one executor."""

    def __init__(self, context, overrides=()):
        from placing_interfaces.msg import Scene
        from placing_perception.node import PerceptionNode
        from sensor_msgs.msg import PointCloud2
        self.node = PerceptionNode(context=context, parameter_overrides=list(overrides))
        self.helper = rclpy.create_node('camera_and_listener', context=context)
        self.scenes = []
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.helper.create_subscription(Scene, '/perception_node/scene',
                                        self.scenes.append, latched)
        self.camera = self.helper.create_publisher(
            PointCloud2, TOPIC, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.executor = MultiThreadedExecutor(num_threads=2, context=context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.helper)
        self.spin_until(lambda: self.camera.get_subscription_count() > 0)

    def spin_until(self, done, timeout=20.0):
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        return done()

    def publish(self, msg, wait=True):
        before = self.node.counters.received
        self.camera.publish(msg)
        if wait:
            assert self.spin_until(lambda: self.node.counters.received > before)
            assert self.node.wait_idle()
            self.spin_until(lambda: False, timeout=0.2)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.helper.destroy_node()


def test_every_frame_of_a_bag_becomes_a_scene(ros_context):
    frames = raw_frames('toolbox')
    graph = Graph(ros_context, [Parameter('process_latest_only', value=False)])
    try:
        for raw in frames:
            graph.publish(raw)
        assert graph.spin_until(lambda: graph.node.counters.published == len(frames))
        assert graph.spin_until(lambda: graph.scenes)
        scene = msg_to_scene(graph.scenes[-1])
        assert scene.frame_id == 'world' and scene.source_frame_id == (
            'camera_depth_optical_frame')
        assert len(scene.regions) >= 1 and len(scene.obstacle_centers) >= 5
        assert graph.node.counters.rejected == 0
    finally:
        graph.close()


def test_bad_clouds_are_refused_and_the_node_keeps_going(ros_context):
    frames = raw_frames('toolbox')
    graph = Graph(ros_context, [Parameter('process_latest_only', value=False),
                                Parameter('max_points', value=500_000)])
    try:
        graph.publish(frames[0])
        assert graph.node.counters.published == 1
        first = graph.node._last_stamp_ns
        camera = 'camera_depth_optical_frame'
        flat = organized_to_pointcloud2(np.ones((1, 50, 3), np.float32), frame_id=camera,
                                        stamp_ns=first + 1)
        zeros = organized_to_pointcloud2(np.zeros((48, 64, 3), np.float32), frame_id=camera,
                                         stamp_ns=first + 2)
        foreign = organized_to_pointcloud2(np.ones((48, 64, 3), np.float32),
                                           frame_id='somewhere_else', stamp_ns=first + 3)
        huge = organized_to_pointcloud2(np.ones((720, 1280, 3), np.float32), frame_id=camera,
                                        stamp_ns=first + 4)
        for bad in (flat, zeros, foreign, huge):
            graph.publish(bad)
        assert graph.node.counters.rejected == 4
        assert graph.node.counters.published == 1
        graph.publish(frames[1])
        assert graph.node.counters.published == 2
        graph.publish(frames[0])  # its stamp is older than frames[1]'s
        assert graph.node.counters.rejected == 5 and graph.node.counters.published == 2
    finally:
        graph.close()


def test_parameter_file_holds_the_declared_defaults():
    path = pathlib.Path(__file__).resolve().parents[2] / 'config' / 'perception.yaml'
    tree = yaml.safe_load(path.read_text())['/**/perception_node']['ros__parameters']

    def flatten(prefix, branch):
        for key, value in branch.items():
            name = f'{prefix}{key}'
            if isinstance(value, dict):
                yield from flatten(name + '.', value)
            else:
                yield name, value

    assert dict(flatten('', tree)) == SCHEMA.defaults()


def restamped(raw: bytes, stamp_ns: int) -> bytes:
    from msg_adapters.cdr import with_header_stamp
    return with_header_stamp(raw, stamp_ns)


def test_only_the_newest_waiting_frame_is_taken_and_the_others_are_counted(ros_context):
    from msg_adapters.cdr import header_stamp_ns
    frames = raw_frames('toolbox')
    graph = Graph(ros_context)
    try:
        graph.publish(frames[0])
        first = header_stamp_ns(frames[0])
        burst = [restamped(frames[1 + i % (len(frames) - 1)], first + (i + 1) * 10**8)
                 for i in range(5)]
        for raw in burst:  # sent while the node does not spin: they wait in its DDS reader
            graph.camera.publish(raw)
        time.sleep(1.0)
        assert graph.spin_until(lambda: graph.node.counters.received == 2)
        assert graph.node.wait_idle()
        graph.spin_until(lambda: False, timeout=0.5)
        counters = graph.node.counters
        assert counters.received == 2 and counters.published == 2
        assert counters.dropped_queue == 4
        assert msg_to_scene(graph.scenes[-1]).stamp_ns == header_stamp_ns(burst[-1])
    finally:
        graph.close()


def test_switching_to_every_frame_keeps_each_waiting_frame(ros_context):
    from msg_adapters.cdr import header_stamp_ns
    frames = raw_frames('toolbox')
    graph = Graph(ros_context)
    try:
        result = graph.node.set_parameters([Parameter('process_latest_only', value=False)])
        assert result[0].successful
        assert graph.spin_until(lambda: graph.camera.get_subscription_count() == 1)
        first = header_stamp_ns(frames[0])
        burst = [restamped(raw, first + i * 10**8) for i, raw in enumerate(frames[:3])]
        graph.spin_until(lambda: False, timeout=0.5)
        for raw in burst:
            graph.camera.publish(raw)
        time.sleep(1.0)
        assert graph.spin_until(lambda: graph.node.counters.published == 3)
        assert graph.node.counters.dropped_queue == 0
    finally:
        graph.close()


def test_markers_are_built_only_for_a_subscriber_and_at_most_once_a_period(ros_context):
    from visualization_msgs.msg import MarkerArray
    frames = raw_frames('toolbox')
    graph = Graph(ros_context, [Parameter('process_latest_only', value=False),
                                Parameter('marker_period', value=3600.0)])
    try:
        graph.publish(frames[0])
        assert graph.node._markers_sent == -float('inf')  # nobody listens: none built
        markers = []
        graph.helper.create_subscription(MarkerArray, '/perception_node/markers',
                                         markers.append, QoSProfile(
                                             depth=10, reliability=ReliabilityPolicy.RELIABLE))
        assert graph.spin_until(lambda: graph.node.marker_publisher.get_subscription_count())
        for raw in frames[1:3]:
            graph.publish(raw)
        assert graph.spin_until(lambda: markers) and len(markers) == 1
        assert {m.ns for m in markers[0].markers} >= {'obstacles', 'regions'}
        assert graph.node.set_parameters([Parameter('marker_period', value=0.0)])[0].successful
        graph.publish(restamped(frames[0], 2 * 10**18))
        assert graph.spin_until(lambda: len(markers) == 2)
    finally:
        graph.close()
