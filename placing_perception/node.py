# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
perception_node: D435 organized PointCloud2 -> placing_interfaces/Scene + RViz markers.

A thin shell: parameters become a frozen PerceptionConfig, msg_adapters converts, the
PerceptionPipeline computes, the node publishes. Each frame is processed in the subscription's
callback (its own mutually exclusive callback group), taken raw from the DDS reader only when the
previous frame is done: the reader keeps the newest frame only (process_latest_only) or
queue_depth frames, so a frame that is skipped is never copied out of DDS, and the one processed
is the newest there is. Bad frames are logged (rate-limited) and dropped, and the last good scene
stays latched on ~/scene. Each frame's step times are logged at debug level.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass
import math
import pathlib
import statistics
import sys
import time
from typing import NoReturn

from msg_adapters.cdr import pointcloud2_from_cdr
from msg_adapters.errors import AdapterError
from msg_adapters.executables import retain_freed_memory, run_node
from msg_adapters.markers import scene_markers
from msg_adapters.parameters import declare_parameters
from msg_adapters.pointcloud import pointcloud2_to_organized, warm_up_reader
from msg_adapters.scene import scene_to_msg
import numpy as np
from placing_common.cell import DEFAULT_CELL_FILE, load_cell
from placing_interfaces.msg import Scene as SceneMsg
from placing_perception.errors import PerceptionError
from placing_perception.parameters import perception_config, SCHEMA
from placing_perception.pipeline import PerceptionPipeline, PerceptionStatus
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.logging import LoggingSeverity
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

__all__ = ['PerceptionNode', 'main', 'STEPS']

# The steps of one frame whose wall and CPU times [ms] are logged: 'wait' (wall only) from the
# DDS reception to the callback (time in the reader's history and the raw take), 'read' the CDR
# header and the stride read, 'pipeline' PerceptionPipeline.process, 'scene' building the Scene
# message, 'publish' publishing it, 'markers' building and publishing ~/markers, 'total' the
# callback.
STEPS = ('wait', 'read', 'pipeline', 'scene', 'publish', 'markers', 'total')
INFO_PERIOD = 5.0  # s between two info lines about the scenes


@dataclass
class Counters:
    """
    What happened to the frames since start.

    received: frames taken from DDS; dropped_queue: frames never taken, counted from the gaps in
    the publisher's sequence numbers (replaced in the reader's history by a newer frame while one
    was processed, or lost on the way).
    """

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
        self._pipeline = None
        self._subscription = None
        self.values = declare_parameters(self, SCHEMA, self._check_parameters)
        cell_file = self.values['cell_file'] or DEFAULT_CELL_FILE
        self.cell = load_cell(pathlib.Path(cell_file))
        self.counters = Counters()
        self._pipeline = self._build_pipeline(self.values)
        self._last_stamp_ns = -1
        self._last_shape: tuple = ()
        self._last_sequence = None
        self._markers_sent = -math.inf
        self._info_sent = -math.inf
        self._busy = False
        self._log_state: dict = {}
        self._step_ms = {step: collections.deque(maxlen=300) for step in STEPS}

        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.scene_publisher = self.create_publisher(SceneMsg, '~/scene', latched)
        self.marker_publisher = self.create_publisher(MarkerArray, '~/markers', latched)
        self._frames = MutuallyExclusiveCallbackGroup()
        self._subscribe(self.values)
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
        if self._pipeline is not None and (
                config != self._pipeline.config or _stride(values) != _stride(self.values)):
            self._pipeline = self._build_pipeline(values, config)
        if self._subscription is not None and _history_depth(values) != _history_depth(
                self.values):
            self._subscribe(values)
        return None

    def _build_pipeline(self, values: dict, config=None) -> PerceptionPipeline:
        warm_up_reader()  # the strided read's kernel, like the pipeline's own warm-up
        return PerceptionPipeline(config or perception_config(values, True), self.cell)

    def _subscribe(self, values: dict) -> None:
        """(Re)create the raw subscription; its DDS history is the only frame queue."""
        if self._subscription is not None:
            self.destroy_subscription(self._subscription)
        reliability = (ReliabilityPolicy.RELIABLE if values['input_reliability'] == 'reliable'
                       else ReliabilityPolicy.BEST_EFFORT)
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=_history_depth(values),
                         reliability=reliability)
        # Raw: the serialized bytes, read by msg_adapters.cdr without converting the data array.
        self._subscription = self.create_subscription(
            PointCloud2, values['input_topic'], self._on_cloud, qos, raw=True,
            callback_group=self._frames)
        self._last_sequence = None

    # Input -----------------------------------------------------------------------------------
    def _on_cloud(self, raw: bytes, info: dict) -> None:
        debug = self.get_logger().get_effective_level() <= LoggingSeverity.DEBUG
        steps = _StepTimer(cpu=debug)
        received_ns = info.get('received_timestamp') or time.time_ns()
        steps.times['wait'] = (max(0.0, (time.time_ns() - received_ns) / 1e6),)
        self._busy = True
        try:
            self.counters.received += 1
            self._count_skipped(info.get('publication_sequence_number'))
            self._process(raw, self._pipeline, steps)
        except Exception as err:  # noqa: B902 - a frame must never stop the node
            if _interrupted(err):
                # Ctrl-C while a compiled kernel ran: numba returns it as a SystemError
                raise KeyboardInterrupt from None
            if self.context.ok() and not _stopping(err, self.context):
                self._reject('internal', f'unexpected {type(err).__name__}: {err}')
            # else the node is shutting down (Ctrl-C) while a frame was in flight: nothing lost
        finally:
            steps.total()
            self._record(steps.times, debug)
            self._busy = False

    def _count_skipped(self, sequence) -> None:
        """Count the frames the reader's history replaced before they were taken."""
        if sequence is None:
            return
        if self._last_sequence is not None and sequence > self._last_sequence:
            self.counters.dropped_queue += sequence - self._last_sequence - 1
        self._last_sequence = sequence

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
    def _process(self, raw: bytes, pipeline: PerceptionPipeline, steps: _StepTimer) -> None:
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
        try:
            cloud = pointcloud2_to_organized(msg, with_rgb=False, stride=_stride(self.values))
        except AdapterError as err:
            self._reject(type(err).__name__, str(err))
            return
        steps.lap('read')
        if not self._acceptable(cloud, msg, pipeline):
            return
        result = pipeline.process(np.asarray(cloud.xyz), cloud.valid, cloud.stamp_ns,
                                  cloud.frame_id)
        steps.lap('pipeline')
        self.counters.processed += 1
        if result.status is not PerceptionStatus.OK:
            self.counters.empty += 1
            self.get_logger().warn(f'frame gave no scene: {result.reason}',
                                   throttle_duration_sec=2.0)
            return
        self._publish(result, steps)

    def _acceptable(self, cloud, msg, pipeline: PerceptionPipeline) -> bool:
        """Check frame, stamp order, age, resolution and content; reject (False) or go on."""
        expected = self.values['expected_frame_id'] or self.cell.camera_frame
        if cloud.frame_id != expected:
            self._reject('frame', f'frame_id {cloud.frame_id!r}, expected {expected!r}')
            return False
        if cloud.stamp_ns < self._last_stamp_ns:
            self._reject('stamp', f'stamp went backwards by '
                         f'{(self._last_stamp_ns - cloud.stamp_ns) / 1e9:.3f} s; the temporal '
                         'filter starts again from the next frame')
            pipeline.reset()
            self._last_stamp_ns = cloud.stamp_ns
            return False
        max_age = self.values['max_age']
        if max_age > 0:
            age = (self.get_clock().now().nanoseconds - cloud.stamp_ns) / 1e9
            if age > max_age:
                self._reject('stale', f'stale cloud: {age:.2f} s old, max_age {max_age:.2f} s')
                return False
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
            return False
        return True

    def _publish(self, result, steps: _StepTimer) -> None:
        scene = result.scene
        msg = scene_to_msg(scene)
        steps.lap('scene')
        self.scene_publisher.publish(msg)
        steps.lap('publish')
        self._publish_markers(scene)
        steps.lap('markers')
        self.counters.published += 1
        now = time.monotonic()
        if now - self._info_sent < INFO_PERIOD:
            return
        self._info_sent = now
        self.get_logger().info(
            f'scene {self.counters.published}: {len(scene.regions)} regions, '
            f'{len(scene.obstacle_centers)} boxes, {result.timings_ms["total"]:.1f} ms '
            f'(received {self.counters.received}, dropped {self.counters.dropped_queue}, '
            f'rejected {self.counters.rejected}); median ms per frame: {self._medians()}')

    def _publish_markers(self, scene) -> None:
        """Build ~/markers only while subscribed, at most once per marker_period."""
        if (not self.values['publish_markers']
                or self.marker_publisher.get_subscription_count() == 0):
            return
        now = time.monotonic()
        if now - self._markers_sent < self.values['marker_period']:
            return
        self._markers_sent = now
        self.marker_publisher.publish(scene_markers(scene))

    def _record(self, steps: dict, debug: bool) -> None:
        for step, value in steps.items():
            self._step_ms[step].append(value[0])
        if debug:
            self.get_logger().debug('frame steps [ms, wall/cpu]: ' + ' '.join(
                f'{step}={"/".join(f"{v:.2f}" for v in steps[step])}' for step in STEPS
                if step in steps))

    def _medians(self) -> str:
        return ', '.join(f'{step} {statistics.median(values):.1f}'
                         for step, values in self._step_ms.items() if values)

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Wait until the frame being processed is done (for tests and tools)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if not self._busy:
                return True
            time.sleep(0.01)
        return False


def _interrupted(err: BaseException) -> bool:
    """Return True when a KeyboardInterrupt is among err's causes and contexts."""
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, KeyboardInterrupt):
            return True
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return False


# what CPython raises when an exception was set while a C-level call ran: in this node only a
# signal does that (rclpy's handler shuts the context down a moment after)
_SET_DURING_CALL = 'returned a result with an exception set'


def _stopping(err: BaseException, context, wait: float = 1.0) -> bool:
    """Return True when err is a call interrupted by the stop (the context goes down)."""
    if not (isinstance(err, SystemError) and _SET_DURING_CALL in str(err)):
        return False
    deadline = time.monotonic() + wait
    while context.ok() and time.monotonic() < deadline:
        time.sleep(0.01)
    return not context.ok()


def _stride(values: dict) -> int:
    """Return the read stride: the decimation factor for plain subsampling, else 1."""
    return values['decimation.factor'] if values['decimation.method'] == 'subsample' else 1


def _history_depth(values: dict) -> int:
    """Return the frames the DDS reader keeps untaken: 1 (the newest) or queue_depth."""
    return 1 if values['process_latest_only'] else values['queue_depth']


class _StepTimer:
    """
    The steps of one frame: times = {step: (wall [ms],) or (wall, CPU [ms])}.

    The thread's CPU time is read only with cpu (a system call each: at debug level).
    """

    def __init__(self, cpu: bool) -> None:
        self.times: dict = {}
        self._cpu = cpu
        self._start = self._tick = self._now()

    def _now(self) -> tuple:
        return ((time.perf_counter_ns(), time.thread_time_ns()) if self._cpu
                else (time.perf_counter_ns(),))

    def lap(self, step: str) -> None:
        """Store the time since the last lap as step's."""
        now = self._now()
        self.times[step] = tuple((b - a) / 1e6 for a, b in zip(self._tick, now))
        self._tick = now

    def total(self) -> None:
        """Store the time since the start as 'total'."""
        self.times['total'] = tuple((b - a) / 1e6 for a, b in zip(self._start, self._now()))


def main(args=None) -> NoReturn:
    """Run the node until Ctrl-C or shutdown; end the process with its exit code."""
    retain_freed_memory()  # before the first cloud: each raw take allocates two 18 MB buffers
    run_node(PerceptionNode, rclpy.spin, (PerceptionError, ValueError), args)


if __name__ == '__main__':
    sys.exit(main())
