# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
perception_node: D435 organized PointCloud2 -> placing_interfaces/Scene + RViz markers.

A thin shell: parameters become a frozen PerceptionConfig, msg_adapters converts, the
PerceptionPipeline computes, the node publishes. Frames are processed on a worker thread, so a
slow frame never blocks the subscription; bad frames are logged (rate-limited) and dropped,
and the last good scene stays latched on ~/scene.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass
import math
import pathlib
import sys
import threading
import time

from msg_adapters.cdr import pointcloud2_from_cdr
from msg_adapters.errors import AdapterError
from msg_adapters.executables import run_node
from msg_adapters.markers import scene_markers
from msg_adapters.parameters import declare_parameters
from msg_adapters.pointcloud import pointcloud2_to_organized
from msg_adapters.scene import scene_to_msg
import numpy as np
from placing_common.cell import DEFAULT_CELL_FILE, load_cell
from placing_interfaces.msg import Scene as SceneMsg
from placing_perception.errors import PerceptionError
from placing_perception.parameters import perception_config, SCHEMA
from placing_perception.pipeline import PerceptionPipeline, PerceptionStatus
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

__all__ = ['PerceptionNode', 'main']


@dataclass
class Counters:
    """What happened to the frames since start."""

    received: int = 0
    processed: int = 0
    published: int = 0
    dropped_queue: int = 0
    rejected: int = 0
    empty: int = 0


class PerceptionNode(Node):
    """Subscribes to the D435 cloud, publishes ~/scene (latched) and ~/markers."""

    def __init__(self, **kwargs) -> None:
        super().__init__('perception_node', **kwargs)
        self.values = declare_parameters(self, SCHEMA, self._check_parameters)
        cell_file = self.values['cell_file'] or DEFAULT_CELL_FILE
        self.cell = load_cell(pathlib.Path(cell_file))
        self.counters = Counters()
        self._lock = threading.Condition()
        self._queue: collections.deque = collections.deque()
        self._pipeline = PerceptionPipeline(perception_config(self.values, True), self.cell)
        self._last_stamp_ns = -1
        self._last_shape: tuple = ()
        self._stop = False
        self._busy = False
        self._log_state: dict = {}

        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.scene_publisher = self.create_publisher(SceneMsg, '~/scene', latched)
        self.marker_publisher = self.create_publisher(MarkerArray, '~/markers', latched)
        reliability = (ReliabilityPolicy.RELIABLE if self.values['input_reliability']
                       == 'reliable' else ReliabilityPolicy.BEST_EFFORT)
        # Raw: the serialized bytes, read by msg_adapters.cdr without converting the data array.
        self.create_subscription(PointCloud2, self.values['input_topic'], self._on_cloud,
                                 QoSProfile(depth=10, reliability=reliability), raw=True)
        self._worker = threading.Thread(target=self._work, name='perception', daemon=True)
        self._worker.start()
        self.get_logger().info(
            f'listening on {self.values["input_topic"]}; world frame {self.cell.world_frame}, '
            f'camera frame {self.cell.camera_frame}, decimation '
            f'{self.values["decimation.factor"]} ({self.values["decimation.method"]})')

    # Parameters --------------------------------------------------------------------------
    def _check_parameters(self, values: dict) -> str | None:
        try:
            config = perception_config(values, True)
        except (PerceptionError, ValueError) as err:
            return str(err)
        if hasattr(self, '_pipeline'):
            with self._lock:
                self._pipeline = PerceptionPipeline(config, self.cell)
        return None

    # Input -----------------------------------------------------------------------------------
    def _on_cloud(self, raw: bytes) -> None:
        self.counters.received += 1
        try:
            msg = pointcloud2_from_cdr(raw)
        except AdapterError as err:
            self._reject(type(err).__name__, f'not a readable PointCloud2: {err}')
            return
        points = int(msg.height) * int(msg.width)
        if points > self.values['max_points']:
            self._reject('size', f'cloud of {msg.width} x {msg.height} = {points} points '
                         f'exceeds max_points {self.values["max_points"]}')
            return
        with self._lock:
            if self.values['process_latest_only']:
                self.counters.dropped_queue += len(self._queue)
                self._queue.clear()
            elif len(self._queue) >= self.values['queue_depth']:
                self._queue.popleft()
                self.counters.dropped_queue += 1
            self._queue.append(msg)
            self._lock.notify()

    def _reject(self, kind: str, reason: str) -> None:
        """Count a dropped cloud; report each kind of problem at most every error_log_period."""
        self.counters.rejected += 1
        now = time.monotonic()
        last, suppressed = self._log_state.get(kind, (-math.inf, 0))
        if now - last < self.values['error_log_period']:
            self._log_state[kind] = (last, suppressed + 1)
            return
        more = f' ({suppressed} more like it since the last report)' if suppressed else ''
        self._log_state[kind] = (now, 0)
        self.get_logger().error(f'dropped a cloud: {reason}; still serving the last good '
                                f'scene{more}')

    # Processing ------------------------------------------------------------------------------
    def _work(self) -> None:
        while True:
            with self._lock:
                while not self._queue and not self._stop:
                    self._lock.wait(timeout=0.5)
                if self._stop:
                    return
                msg = self._queue.popleft()
                pipeline = self._pipeline
                self._busy = True
            try:
                self._process(msg, pipeline)
            except Exception as err:  # noqa: B902 - a frame must never stop the node
                self._reject('internal', f'unexpected {type(err).__name__}: {err}')
            finally:
                with self._lock:
                    self._busy = False
        self._log_state: dict = {}

    def _stride(self) -> int:
        return (self.values['decimation.factor']
                if self.values['decimation.method'] == 'subsample' else 1)

    def _process(self, msg, pipeline: PerceptionPipeline) -> None:
        try:
            cloud = pointcloud2_to_organized(msg, with_rgb=False, stride=self._stride())
        except AdapterError as err:
            self._reject(type(err).__name__, str(err))
            return
        expected = self.values['expected_frame_id'] or self.cell.camera_frame
        if cloud.frame_id != expected:
            self._reject('frame', f'frame_id {cloud.frame_id!r}, expected {expected!r}')
            return
        if cloud.stamp_ns < self._last_stamp_ns:
            self._reject('stamp', f'stamp went backwards by '
                         f'{(self._last_stamp_ns - cloud.stamp_ns) / 1e9:.3f} s; the temporal '
                         'filter starts again from the next frame')
            pipeline.reset()
            self._last_stamp_ns = cloud.stamp_ns
            return
        max_age = self.values['max_age']
        if max_age > 0:
            age = (self.get_clock().now().nanoseconds - cloud.stamp_ns) / 1e9
            if age > max_age:
                self._reject('stale', f'stale cloud: {age:.2f} s old, max_age {max_age:.2f} s')
                return
        self._last_stamp_ns = cloud.stamp_ns
        shape = (int(msg.height), int(msg.width))
        if self._last_shape and shape != self._last_shape:
            self.get_logger().warn(f'resolution changed from {self._last_shape[1]}x'
                                   f'{self._last_shape[0]} to {shape[1]}x{shape[0]}; the '
                                   'temporal filter starts again')
            pipeline.reset()
        self._last_shape = shape
        if not cloud.valid.any():
            self._reject('invalid', 'every point of the cloud is invalid (no depth)')
            return
        result = pipeline.process(np.asarray(cloud.xyz), cloud.valid, cloud.stamp_ns,
                                  cloud.frame_id)
        self.counters.processed += 1
        if result.status is not PerceptionStatus.OK:
            self.counters.empty += 1
            self.get_logger().warn(f'frame gave no scene: {result.reason}',
                                   throttle_duration_sec=2.0)
            return
        self.scene_publisher.publish(scene_to_msg(result.scene))
        if self.values['publish_markers']:
            self.marker_publisher.publish(scene_markers(result.scene))
        self.counters.published += 1
        scene = result.scene
        self.get_logger().info(
            f'scene {self.counters.published}: {len(scene.regions)} regions, '
            f'{len(scene.obstacle_centers)} boxes, {result.timings_ms["total"]:.1f} ms '
            f'(received {self.counters.received}, dropped {self.counters.dropped_queue}, '
            f'rejected {self.counters.rejected})', throttle_duration_sec=5.0)

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Wait until every queued frame is processed (for tests and tools)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                if not self._queue and not self._busy:
                    return True
            time.sleep(0.01)
        return False

    def destroy_node(self) -> None:
        """Stop the worker thread, then the node."""
        with self._lock:
            self._stop = True
            self._lock.notify()
        self._worker.join(timeout=5.0)
        super().destroy_node()


def main(args=None) -> int:
    """Run the node until Ctrl-C or shutdown."""
    return run_node(PerceptionNode, rclpy.spin, (PerceptionError, ValueError), args)


if __name__ == '__main__':
    sys.exit(main())
