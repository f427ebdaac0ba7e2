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
import threading
import time

from msg_adapters.errors import AdapterError
from msg_adapters.markers import scene_markers
from msg_adapters.parameters import declare_parameters, ParameterSpec
from msg_adapters.pointcloud import pointcloud2_to_organized
from msg_adapters.scene import scene_to_msg
import numpy as np
from placing_common.cell import DEFAULT_CELL_FILE, load_cell
from placing_interfaces.msg import Scene as SceneMsg
from placing_perception.decimation import DecimationConfig, METHODS
from placing_perception.errors import PerceptionError
from placing_perception.hope import HopeConfig
from placing_perception.normals import NormalConfig
from placing_perception.obstacles import ObstacleConfig
from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline, PerceptionStatus
from placing_perception.regions import RegionFilterConfig
from placing_perception.temporal_filter import TemporalFilterConfig
from placing_perception.transform import WorkingVolumeConfig
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

__all__ = ['PerceptionNode', 'PARAMETERS', 'main', 'perception_config']

D435_TOPIC = '/camera/camera/depth/color/points'

PARAMETERS = [
    ParameterSpec('input_topic', D435_TOPIC, 'organized PointCloud2 of the D435 '
                  '(realsense-ros with pointcloud.ordered_pc:=true)', read_only=True),
    ParameterSpec('input_reliability', 'reliable', 'QoS reliability of the subscription; '
                  'reliable matches realsense-ros and delivers large clouds through Fast DDS',
                  choices=('reliable', 'best_effort'), read_only=True),
    ParameterSpec('cell_file', '', 'cell description (world frame, container, camera '
                  'extrinsic); empty: the package config/cell.yaml', read_only=True),
    ParameterSpec('process_latest_only', True, 'drop queued frames and process only the '
                  'newest (true), or every frame in order (false)'),
    ParameterSpec('queue_depth', 10, 'frames kept waiting when processing every frame', '',
                  1, 1000),
    ParameterSpec('expected_frame_id', '', 'frame the clouds must be in; empty: the cell '
                  'camera frame'),
    ParameterSpec('max_points', 4_000_000, 'largest cloud accepted (height x width)',
                  'points', 1, 100_000_000),
    ParameterSpec('max_age', 0.0, 'drop clouds whose stamp is older than this against the '
                  'node clock; 0 disables (recorded bags carry old stamps)', 's', 0.0, 3600.0),
    ParameterSpec('publish_markers', True, 'publish ~/markers for RViz'),
    ParameterSpec('error_log_period', 2.0, 'shortest time between two reports of the same '
                  'kind of bad input (the others are counted)', 's', 0.0, 3600.0),
    ParameterSpec('decimation.factor', 4, 'keep one pixel in factor x factor (thesis: 4)', '',
                  1, 8),
    ParameterSpec('decimation.method', 'subsample', 'subsample (thesis Eq. 3.1) or '
                  "librealsense's block median / mean", choices=METHODS),
    ParameterSpec('temporal.enabled', True, 'run the temporal filter'),
    ParameterSpec('temporal.alpha', 0.4, 'weight of the current frame (librealsense: 0.4)',
                  '', 0.0, 1.0),
    ParameterSpec('temporal.delta', 20.0, 'largest change still smoothed (librealsense: 20)',
                  'depth units (mm)', 0.001, 10000.0),
    ParameterSpec('temporal.persistence', 3, 'hole filling: librealsense persistency index '
                  '(3: valid in 2 of the last 4)', '', 0, 8),
    ParameterSpec('volume.min_depth', 0.1, 'nearest depth kept', 'm', 0.0, 10.0),
    ParameterSpec('volume.max_depth', 1.5, 'farthest depth kept (thesis: 1.5)', 'm', 0.05,
                  10.0),
    ParameterSpec('volume.margin', 0.01, 'growth of the container inside footprint kept', 'm',
                  0.0, 0.5),
    ParameterSpec('obstacles.inflation', 1.10, 'cuboid base inflation k (thesis: 1.10)', '',
                  1.0, 3.0),
    ParameterSpec('obstacles.cell_size', 0.01, 'merge grid cell edge', 'm', 0.001, 0.2),
    ParameterSpec('obstacles.height_step', 0.01, 'box heights rounded up to this', 'm',
                  0.0001, 0.2),
    ParameterSpec('obstacles.shadow_margin', 0.015, 'heights grown by this in x and y, over '
                  "what the sensor's stereo shadow hides beside tall objects", 'm', 0.0, 0.5),
    ParameterSpec('normals.window_radius', 2.5, 'integral-image window radius at 1 m',
                  'pixels', 0.5, 64.0),
    ParameterSpec('normals.depth_change_factor', 0.02, 'depth edge where a neighbour step '
                  'exceeds this times z^2 (no smoothing across it)', '1/m', 0.0001, 1.0),
    ParameterSpec('normals.max_radius', 4, 'largest window radius', 'pixels', 1, 64),
    ParameterSpec('hope.theta_max', 0.28, 'largest normal tilt of a horizontal point (99th '
                  'percentile on a flat floor at 0.85 m; thesis set-up: 0.531)', 'rad', 0.0,
                  1.5707963),
    ParameterSpec('hope.dz_max', 0.005, 'largest height step between joined neighbours', 'm',
                  0.0001, 0.1),
    ParameterSpec('hope.min_points', 20, 'smallest region', 'points', 1, 1_000_000),
    ParameterSpec('hope.connectivity', 4, 'grid neighbours joined', '', 4, 8,
                  choices=(4, 8)),
    ParameterSpec('regions.max_tilt', 0.08, 'largest plane tilt (thesis: 0.08)', 'rad', 0.0,
                  1.5707963),
    ParameterSpec('regions.max_curvature', 0.02, 'largest surface variation (thesis: 0.02)',
                  '', 0.0, 0.3333),
    ParameterSpec('regions.min_area', 0.0003, 'smallest region outline area', 'm^2', 0.0,
                  10.0),
    ParameterSpec('regions.min_height', -1.0, 'regions lower than this world z are ignored '
                  '(-1: none below the floor)', 'm', -1.0, 5.0),
]


def perception_config(values: dict, stride_in_adapter: bool = False) -> PerceptionConfig:
    """
    Build the frozen PerceptionConfig from parameter values.

    With stride_in_adapter the plain subsampling happens while reading the message (no copy),
    and the pipeline's decimation factor is 1.
    """
    factor = values['decimation.factor']
    method = values['decimation.method']
    if stride_in_adapter and method == 'subsample':
        factor = 1
    return PerceptionConfig(
        decimation=DecimationConfig(factor=factor, method=method),
        temporal=TemporalFilterConfig(alpha=values['temporal.alpha'],
                                      delta=values['temporal.delta'],
                                      persistence=values['temporal.persistence'],
                                      enabled=values['temporal.enabled']),
        volume=WorkingVolumeConfig(min_depth=values['volume.min_depth'],
                                   max_depth=values['volume.max_depth'],
                                   margin=values['volume.margin']),
        obstacles=ObstacleConfig(inflation=values['obstacles.inflation'],
                                 cell_size=values['obstacles.cell_size'],
                                 height_step=values['obstacles.height_step'],
                                 shadow_margin=values['obstacles.shadow_margin']),
        normals=NormalConfig(window_radius=values['normals.window_radius'],
                             max_radius=values['normals.max_radius'],
                             depth_change_factor=values['normals.depth_change_factor']),
        hope=HopeConfig(theta_max=values['hope.theta_max'], dz_max=values['hope.dz_max'],
                        min_points=values['hope.min_points'],
                        connectivity=values['hope.connectivity']),
        regions=RegionFilterConfig(max_tilt=values['regions.max_tilt'],
                                   max_curvature=values['regions.max_curvature'],
                                   min_area=values['regions.min_area'],
                                   min_height=values['regions.min_height']))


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
        self.values = declare_parameters(self, PARAMETERS, self._check_parameters)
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
        self.create_subscription(PointCloud2, self.values['input_topic'], self._on_cloud,
                                 QoSProfile(depth=10, reliability=reliability))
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
    def _on_cloud(self, msg) -> None:
        self.counters.received += 1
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


def main(args=None) -> None:
    """Run the node until Ctrl-C or shutdown."""
    rclpy.init(args=args)
    node = None
    try:
        node = PerceptionNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
