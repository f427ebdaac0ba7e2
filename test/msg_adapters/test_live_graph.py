# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Clouds, scenes and the place service through a live ROS 2 graph (rclpy + Fast DDS)."""

import time

from msg_adapters.cdr import header_stamp_ns, set_header_stamp
from msg_adapters.place import msg_to_request, msg_to_result, request_to_msg, result_to_msg
from msg_adapters.pointcloud import organized_to_pointcloud2, pointcloud2_to_organized
from msg_adapters.scene import msg_to_scene, scene_to_msg
from msg_adapters.serialized import publish_serialized
import numpy as np
from placing_common.geometry import Pose
from placing_common.place import PlacementCandidate, PlaceRequest, PlaceResult, PlaceStatus
from placing_common.scene import Region, Scene
import pytest

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402


def spin_until(executor, done, timeout=10.0):
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return done()


def test_organized_cloud_through_the_graph(ros_context):
    from sensor_msgs.msg import PointCloud2
    rng = np.random.default_rng(11)
    xyz = rng.uniform(0.3, 1.5, size=(480, 848, 3)).astype(np.float32)
    xyz[::7, ::5] = 0.0
    rgb = rng.integers(0, 256, size=xyz.shape, dtype=np.uint8)
    sender = rclpy.create_node('cloud_sender', context=ros_context)
    receiver = rclpy.create_node('cloud_receiver', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(sender)
    executor.add_node(receiver)
    received = []
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    receiver.create_subscription(PointCloud2, 'points', received.append, qos)
    publisher = sender.create_publisher(PointCloud2, 'points', qos)
    try:
        assert spin_until(executor, lambda: publisher.get_subscription_count() > 0)
        msg = organized_to_pointcloud2(xyz, rgb, frame_id='camera_depth_optical_frame',
                                       stamp_ns=42_000_000_007)
        for _ in range(3):
            publisher.publish(msg)
        assert spin_until(executor, lambda: len(received) == 3)
        cloud = pointcloud2_to_organized(received[-1])
        np.testing.assert_array_equal(cloud.xyz, xyz)
        np.testing.assert_array_equal(cloud.rgb, rgb)
        assert cloud.valid.sum() == xyz.shape[0] * xyz.shape[1] - np.count_nonzero(
            (xyz == 0).all(axis=-1))
        assert cloud.stamp_ns == 42_000_000_007
    finally:
        executor.shutdown()
        sender.destroy_node()
        receiver.destroy_node()


def test_a_serialized_cloud_restamped_in_place_is_published_as_it_is(ros_context):
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import PointCloud2
    rng = np.random.default_rng(12)
    xyz = rng.uniform(0.3, 1.5, size=(48, 64, 3)).astype(np.float32)
    buffer = bytearray(serialize_message(organized_to_pointcloud2(
        xyz, frame_id='camera_depth_optical_frame', stamp_ns=5)))
    sender = rclpy.create_node('raw_sender', context=ros_context)
    receiver = rclpy.create_node('raw_receiver', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(sender)
    executor.add_node(receiver)
    received = []
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    receiver.create_subscription(PointCloud2, 'raw_points', received.append, qos, raw=True)
    publisher = sender.create_publisher(PointCloud2, 'raw_points', qos)
    try:
        assert spin_until(executor, lambda: publisher.get_subscription_count() > 0)
        for stamp_ns in (7_000_000_001, 8_000_000_002):
            set_header_stamp(buffer, stamp_ns)
            publish_serialized(publisher, buffer)
        assert spin_until(executor, lambda: len(received) == 2)
        assert [header_stamp_ns(raw) for raw in received] == [7_000_000_001, 8_000_000_002]
        assert received[-1] == bytes(buffer)
        cloud = pointcloud2_to_organized(deserialize_cloud(received[0]))
        np.testing.assert_array_equal(cloud.xyz, xyz)
    finally:
        executor.shutdown()
        sender.destroy_node()
        receiver.destroy_node()


def deserialize_cloud(raw):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2
    return deserialize_message(raw, PointCloud2)


def test_latched_scene_reaches_a_late_subscriber(ros_context):
    from placing_interfaces.msg import Scene as SceneMsg
    region = Region(id=4, height=0.12, centroid=[0.1, 0.0, 0.12], major_axis=[0, 1, 0],
                    minor_axis=[-1, 0, 0], area=0.04, tilt=0.01, curvature=0.003,
                    outline=[[0, 0], [0.2, 0], [0.2, 0.2], [0, 0.2]], point_indices=[0, 1, 2])
    scene = Scene(frame_id='world', stamp_ns=10**18, source_frame_id='cam',
                  obstacle_centers=[[0, 0, 0.06]], obstacle_sizes=[[0.2, 0.2, 0.12]],
                  regions=(region,), support_points=np.zeros((3, 3), np.float32))
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    sender = rclpy.create_node('scene_sender', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(sender)
    sender.create_publisher(SceneMsg, 'scene', qos).publish(scene_to_msg(scene))
    receiver = rclpy.create_node('scene_receiver', context=ros_context)
    executor.add_node(receiver)
    received = []
    receiver.create_subscription(SceneMsg, 'scene', received.append, qos)
    try:
        assert spin_until(executor, lambda: received)
        back = msg_to_scene(received[0])
        assert back.regions[0].id == 4 and back.stamp_ns == 10**18
        np.testing.assert_array_equal(back.obstacle_sizes, scene.obstacle_sizes)
    finally:
        executor.shutdown()
        sender.destroy_node()
        receiver.destroy_node()


def test_place_service_round_trip(ros_context):
    from placing_interfaces.srv import PlaceObject
    server = rclpy.create_node('place_server', context=ros_context)
    client_node = rclpy.create_node('place_client', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(server)
    executor.add_node(client_node)
    seen = []

    def answer(request_msg, response_msg):
        request = msg_to_request(request_msg)
        seen.append(request)
        pose = Pose.from_xyz_yaw([0.1, -0.2, request.object_size[2] / 2], 0.5)
        result = PlaceResult(PlaceStatus.SUCCESS, f'placed {request.object_name}', 'world', 5,
                             (PlacementCandidate(pose, -pose.position[2], 2),))
        return result_to_msg(result)

    server.create_service(PlaceObject, 'place', answer)
    client = client_node.create_client(PlaceObject, 'place')
    try:
        assert spin_until(executor, client.service_is_ready)
        future = client.call_async(request_to_msg(PlaceRequest(
            object_name='small_box', object_size=[0.08, 0.19, 0.06], time_budget=1.0,
            max_candidates=3)))
        assert spin_until(executor, future.done)
        result = msg_to_result(future.result())
        assert result.status is PlaceStatus.SUCCESS and result.reason == 'placed small_box'
        np.testing.assert_allclose(result.placement.position, [0.1, -0.2, 0.03])
        assert seen[0].max_candidates == 3
    finally:
        executor.shutdown()
        server.destroy_node()
        client_node.destroy_node()
