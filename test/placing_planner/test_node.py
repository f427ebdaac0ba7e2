# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""planner_node in a live graph: statuses, a placement, and eight requests at once."""

import time

from msg_adapters.place import msg_to_result, request_to_msg
from msg_adapters.scene import scene_to_msg
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner.synthetic import platform_scene, two_box_scene
from placing_planner.catalog import load_catalog
from placing_planner.object_model import top_grasp
import pytest

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402


class Graph:
    """A planner node, a scene publisher and a service client on one executor."""

    def __init__(self, context, overrides=()):
        from placing_interfaces.msg import Scene
        from placing_interfaces.srv import PlaceObject
        from placing_planner.node import PlannerNode
        self.node = PlannerNode(context=context, parameter_overrides=list(overrides))
        self.helper = rclpy.create_node('executive', context=context)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.scenes = self.helper.create_publisher(Scene, '/perception_node/scene', latched)
        self.client = self.helper.create_client(PlaceObject, '/planner_node/place',
                                                qos_profile=QoSProfile(depth=100))
        self.executor = MultiThreadedExecutor(num_threads=12, context=context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.helper)
        assert self.spin_until(self.client.service_is_ready)

    def spin_until(self, done, timeout=30.0):
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)
        return done()

    def publish_scene(self, scene):
        self.scenes.publish(scene_to_msg(scene))
        assert self.spin_until(lambda: self.node._latest_scene()[0] is not None)

    def call(self, *requests):
        futures = [self.client.call_async(request_to_msg(r)) for r in requests]
        assert self.spin_until(lambda: all(f.done() for f in futures), timeout=60.0)
        return [msg_to_result(f.result()) for f in futures]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.helper.destroy_node()


def small_box(**changes):
    values = {'object_name': 'small_box', 'grasp': top_grasp(load_catalog()['small_box']),
              'time_budget': 1.0, 'max_candidates': 3}
    values.update(changes)
    return PlaceRequest(**values)


def test_statuses_and_a_placement(ros_context):
    graph = Graph(ros_context)
    try:
        (no_scene,) = graph.call(small_box())
        assert no_scene.status is PlaceStatus.NO_SCENE and 'no scene' in no_scene.reason
        graph.publish_scene(two_box_scene())
        placed, unknown, bad_budget = graph.call(
            small_box(), small_box(object_name='piano'), small_box(time_budget=-1.0))
        assert placed.status is PlaceStatus.SUCCESS, placed.reason
        assert placed.placement is not None and len(placed.trajectory.time_from_start) > 1
        assert placed.statistics.total_time <= 1.5
        assert unknown.status is PlaceStatus.INVALID_REQUEST and 'piano' in unknown.reason
        assert bad_budget.status is PlaceStatus.INVALID_REQUEST
    finally:
        graph.close()


def test_stale_scene(ros_context):
    graph = Graph(ros_context, [Parameter('max_scene_age', value=0.2)])
    try:
        graph.publish_scene(two_box_scene())
        time.sleep(0.3)
        (stale,) = graph.call(small_box())
        assert stale.status is PlaceStatus.STALE_SCENE and 'max_scene_age' in stale.reason
    finally:
        graph.close()


def test_eight_requests_at_once_all_get_an_answer(ros_context):
    graph = Graph(ros_context)
    try:
        graph.publish_scene(two_box_scene())
        started = time.monotonic()
        results = graph.call(*[small_box(time_budget=0.5) for _ in range(8)])
        assert len(results) == 8
        assert {r.status for r in results} <= {PlaceStatus.SUCCESS, PlaceStatus.TIMEOUT}
        assert sum(r.status is PlaceStatus.SUCCESS for r in results) >= 2
        assert time.monotonic() - started < 10.0
        graph.publish_scene(two_box_scene())  # the node still takes scenes
        (after,) = graph.call(small_box())
        assert after.status is PlaceStatus.SUCCESS
    finally:
        graph.close()


def test_two_cells_in_one_graph_each_plan_in_their_own_scene(ros_context):
    from placing_interfaces.msg import Scene
    from placing_interfaces.srv import PlaceObject
    from placing_planner.node import PlannerNode
    heights = {'/cell1': 0.20, '/cell2': 0.12}
    planners = [PlannerNode(context=ros_context, namespace=ns) for ns in heights]
    helper = rclpy.create_node('executive', context=ros_context)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    executor = MultiThreadedExecutor(num_threads=12, context=ros_context)
    for node in planners + [helper]:
        executor.add_node(node)
    try:
        assert [p._scene_subscription.topic_name for p in planners] == [
            '/cell1/perception_node/scene', '/cell2/perception_node/scene']
        clients = {}
        for ns, height in heights.items():
            publisher = helper.create_publisher(Scene, f'{ns}/perception_node/scene', latched)
            publisher.publish(scene_to_msg(platform_scene((height,))))
            clients[ns] = helper.create_client(PlaceObject, f'{ns}/planner_node/place')
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and not all(
                p._latest_scene()[0] is not None for p in planners):
            executor.spin_once(timeout_sec=0.02)
        futures = {ns: client.call_async(request_to_msg(small_box()))
                   for ns, client in clients.items()}
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not all(f.done() for f in futures.values()):
            executor.spin_once(timeout_sec=0.02)
        for ns, future in futures.items():
            result = msg_to_result(future.result())
            assert result.status is PlaceStatus.SUCCESS, (ns, result.reason)
            assert abs(result.candidates[0].objective + heights[ns]) < 0.01, ns
    finally:
        executor.shutdown()
        for node in planners + [helper]:
            node.destroy_node()
