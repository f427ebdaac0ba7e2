# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
planner_node: keeps the latest Scene and answers the ~/place service (PlaceObject).

A thin shell around PlacementPlanner. Requests run on a multi-threaded executor in a reentrant
callback group and take a planner from a small pool, so a long search blocks neither new scenes
nor other requests; a request that waits longer than its budget for a free planner gets
STATUS_TIMEOUT. Every answer carries a status and a reason; no request can stop the node.
"""

from __future__ import annotations

from dataclasses import replace
import itertools
import pathlib
import queue
import sys
import threading
import time
from typing import NoReturn

from msg_adapters.errors import AdapterError
from msg_adapters.executables import run_node
from msg_adapters.markers import footprint_markers
from msg_adapters.parameters import declare_parameters
from msg_adapters.place import msg_to_request, result_to_msg
from msg_adapters.scene import msg_to_scene
import numpy as np
from placing_common.cell import DEFAULT_CELL_FILE, load_cell
from placing_common.place import PlaceResult, PlaceStatus, PlanningStatistics
from placing_interfaces.msg import Scene as SceneMsg
from placing_interfaces.srv import PlaceObject
from placing_planner.errors import PlannerError
from placing_planner.parameters import SCHEMA
from placing_planner.planner import DEFAULT_PLANNER_FILE, load_planner_config, PlacementPlanner
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import MarkerArray

__all__ = ['PlannerNode', 'spin', 'main']


class PlannerNode(Node):
    """Subscribes to scenes, serves ~/place, publishes candidate footprints on ~/markers."""

    def __init__(self, **kwargs) -> None:
        super().__init__('planner_node', **kwargs)
        self.values = declare_parameters(self, SCHEMA)
        self.cell = load_cell(pathlib.Path(self.values['cell_file'] or DEFAULT_CELL_FILE))
        config = load_planner_config(self.values['planner_file'] or DEFAULT_PLANNER_FILE)
        self._pool: queue.Queue = queue.Queue()
        for _ in range(self.values['planners']):
            self._pool.put(PlacementPlanner(config, self.cell))
        self._scene = None
        self._scene_received = 0.0
        self._scene_lock = threading.Lock()
        self._request_numbers = itertools.count(1)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._scene_subscription = self.create_subscription(
            SceneMsg, self.values['scene_topic'], self._on_scene, latched,
            callback_group=MutuallyExclusiveCallbackGroup())
        # Deeper than the default 10, so that a burst of requests is queued, not overwritten.
        self.create_service(PlaceObject, '~/place', self._on_place,
                            qos_profile=QoSProfile(depth=100),
                            callback_group=ReentrantCallbackGroup())
        self.marker_publisher = self.create_publisher(MarkerArray, '~/markers', latched)
        self.get_logger().info(
            f'serving {self.get_fully_qualified_name()}/place with {self.values["planners"]} '
            f'planner(s); scenes from {self._scene_subscription.topic_name}')

    def _on_scene(self, msg) -> None:
        try:
            scene = msg_to_scene(msg)
        except AdapterError as err:
            self.get_logger().error(f'ignored a scene: {err}', throttle_duration_sec=5.0)
            return
        with self._scene_lock:
            self._scene, self._scene_received = scene, time.monotonic()

    def _latest_scene(self):
        with self._scene_lock:
            return self._scene, time.monotonic() - self._scene_received

    def _answer(self, request_msg) -> PlaceResult:
        started = time.perf_counter()
        frame = self.cell.world_frame
        try:
            request = msg_to_request(request_msg)
        except AdapterError as err:
            return PlaceResult(PlaceStatus.INVALID_REQUEST, str(err), frame)
        scene, age = self._latest_scene()
        if scene is None:
            return PlaceResult(PlaceStatus.NO_SCENE, 'no scene received yet on '
                               f'{self._scene_subscription.topic_name}', frame)
        max_age = self.values['max_scene_age']
        if max_age > 0 and age > max_age:
            return PlaceResult(PlaceStatus.STALE_SCENE, f'the latest scene arrived {age:.1f} s '
                               f'ago; max_scene_age is {max_age:.1f} s', frame, scene.stamp_ns)
        budget = request.time_budget
        if not np.isfinite(budget) or budget <= 0:
            return PlaceResult(PlaceStatus.INVALID_REQUEST,
                               f'time_budget must be positive, got {budget}', frame)
        try:
            planner = self._pool.get(timeout=min(budget, 600.0))
        except queue.Empty:
            return PlaceResult(PlaceStatus.TIMEOUT, f'every planner stayed busy for the whole '
                               f'budget of {budget:.2f} s', frame, scene.stamp_ns)
        waited = time.perf_counter() - started
        try:
            remaining = replace(request, time_budget=budget - waited)
            if remaining.time_budget <= 0.01:
                return PlaceResult(PlaceStatus.TIMEOUT, f'waited {waited:.2f} s for a free '
                                   'planner; no budget left', frame, scene.stamp_ns)
            result = planner.plan(scene, remaining, np.random.default_rng(self.values['seed']))
        finally:
            self._pool.put(planner)
        if self.values['publish_markers'] and result.candidates:
            self._publish_footprints(planner, request, result)
        return result

    def _publish_footprints(self, planner: PlacementPlanner, request, result) -> None:
        try:
            size = planner.object_for(request).size
        except PlannerError:
            return
        half = np.asarray(size) / 2
        corners = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1]]) * half
        faces = []
        for candidate in result.candidates:
            matrix = candidate.pose.matrix()
            faces.append(corners @ matrix[:3, :3].T + matrix[:3, 3])
        self.marker_publisher.publish(footprint_markers(
            result.frame_id, result.stamp_ns, faces, [c.objective for c in result.candidates]))

    def _on_place(self, request_msg, response_msg):
        number = next(self._request_numbers)
        started = time.perf_counter()
        try:
            result = self._answer(request_msg)
        except Exception as err:  # noqa: B902 - a request must never stop the node
            self.get_logger().error(f'place request failed: {type(err).__name__}: {err}')
            result = PlaceResult(PlaceStatus.INTERNAL_ERROR,
                                 f'internal error: {type(err).__name__}: {err}',
                                 self.cell.world_frame)
        if result.statistics.total_time == 0.0:
            result = PlaceResult(result.status, result.reason, result.frame_id, result.stamp_ns,
                                 result.candidates, result.trajectory,
                                 PlanningStatistics(total_time=time.perf_counter() - started))
        self.get_logger().info(
            f'request {number}: {result.status.name}: {result.reason} '
            f'({1e3 * (time.perf_counter() - started):.0f} ms)')
        return result_to_msg(result)


def spin(node: PlannerNode) -> None:
    """Spin node on a multi-threaded executor until its context shuts down."""
    executor = MultiThreadedExecutor(num_threads=node.values['planners'] + 8,
                                     context=node.context)
    executor.add_node(node)
    try:
        # spin() can miss a shutdown that lands while it waits; a bounded wait cannot.
        while node.context.ok():
            executor.spin_once(timeout_sec=0.1)
    finally:
        # Also when a signal interrupts spin_once: its wait, left suspended, holds the node's
        # handle, and destroy_node would wait for it forever.
        executor.shutdown(timeout_sec=1.0)


def main(args=None) -> NoReturn:
    """Run the node on a multi-threaded executor until Ctrl-C or shutdown; end the process."""
    run_node(PlannerNode, spin, (PlannerError, ValueError), args)


if __name__ == '__main__':
    sys.exit(main())
