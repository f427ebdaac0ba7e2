# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Demo of what exists so far: a D435-shaped organized cloud through a live ROS 2 graph.

One node publishes an 848 x 480 organized PointCloud2 in realsense-ros's layout at 30 Hz,
another receives it and converts it with msg_adapters; the demo prints what arrived and the
latency. It is replaced by the full bag -> perception -> planner demo as those parts land.
"""

from __future__ import annotations

import argparse
import statistics
import time

from msg_adapters.pointcloud import organized_to_pointcloud2, pointcloud2_to_organized
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2


def synthetic_frame(width: int, height: int, rng: np.random.Generator) -> np.ndarray:
    """Return (H, W, 3) float32 points of a floor 0.85 m below a camera, with holes [m]."""
    f_px = width / 2 / np.tan(np.radians(87) / 2)
    u, v = np.meshgrid(np.arange(width) - width / 2, np.arange(height) - height / 2)
    z = 0.85 + rng.normal(0, 0.85 ** 2 * 0.08 / (f_px * 0.05), size=u.shape)
    xyz = np.stack([u * z / f_px, v * z / f_px, z], axis=-1).astype(np.float32)
    xyz[rng.random(u.shape) < 0.05] = 0.0
    return xyz


def main() -> None:
    """Publish and receive a few frames, then print a summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--frames', type=int, default=30)
    parser.add_argument('--width', type=int, default=848)
    parser.add_argument('--height', type=int, default=480)
    args = parser.parse_args()
    rclpy.init()
    sender = rclpy.create_node('demo_camera')
    receiver = rclpy.create_node('demo_listener')
    executor = SingleThreadedExecutor()
    executor.add_node(sender)
    executor.add_node(receiver)
    latencies, valid_share = [], []

    def received(msg: PointCloud2) -> None:
        cloud = pointcloud2_to_organized(msg)
        latencies.append((time.time_ns() - cloud.stamp_ns) / 1e6)
        valid_share.append(float(cloud.valid.mean()))

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    receiver.create_subscription(PointCloud2, '/camera/camera/depth/color/points', received,
                                 qos)
    publisher = sender.create_publisher(PointCloud2, '/camera/camera/depth/color/points', qos)
    rng = np.random.default_rng(0)
    frame = synthetic_frame(args.width, args.height, rng)
    try:
        deadline = time.monotonic() + 5.0
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        for _ in range(args.frames):
            publisher.publish(organized_to_pointcloud2(
                frame, frame_id='camera_depth_optical_frame', stamp_ns=time.time_ns()))
            end = time.monotonic() + 1 / 30
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=max(0.0, end - time.monotonic()))
        deadline = time.monotonic() + 2.0
        while len(latencies) < args.frames and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        sender.destroy_node()
        receiver.destroy_node()
        rclpy.try_shutdown()
    print(f'received {len(latencies)} of {args.frames} organized {args.width}x{args.height} '
          'clouds through Fast DDS')
    if latencies:
        print(f'median latency {statistics.median(latencies):.1f} ms (publish -> arrays), '
              f'valid points {100 * statistics.median(valid_share):.1f} %')


if __name__ == '__main__':
    main()
