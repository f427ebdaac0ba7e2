# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The chapter-4 experiments end to end through a live graph.

For every scene/object pair of placing_eval.planner.experiments, the recorded bag's frames go to
perception_node, its latched scenes to planner_node, and a task executive calls ~/place. The
test asserts the thesis's outcomes: where a placement is found and where none is, that nothing
is placed across the two can stacks, and that the lowest layer is chosen.
"""

import math
import time

from msg_adapters.place import msg_to_result, request_to_msg
import numpy as np
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner import experiments
from placing_planner.catalog import load_catalog
from placing_planner.object_model import top_grasp
from placing_planner.planner import DEFAULT_PLANNER_FILE, load_planner_config
import pytest

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

TOPIC = '/camera/camera/depth/color/points'
# [s] a task executive's budget; at 1 s the search misses the lower layer for the can package
# in the boxes scene about one run in four (the feasible set there is a narrow band).
BUDGET = 10.0  # [s] a bound for a slow machine: the rollouts end the search
ROLLOUTS = 500
# Pairs where this project does not reach the thesis's outcome: (reason, strict). In rollout
# mode each outcome is the same in every run, so every mark is strict: a fix shows up as an
# unexpected pass.
SHORT_OF_THE_THESIS = {
    'water_bottles/box_26x20': ('the simulated bottle film is seen as film at 0.41 m and the '
                                'box under it at 0.20 m alternately: no normals, no region',
                                True),
    'pet_food/box_26x20': ('the support test (vertices and points every 1.5 cm along each '
                           'edge, 1.5 cm radius, at the release height) accepts a few spots on '
                           'the bag; against the truth the box overhangs at most about 10.5 mm '
                           'there and drops stably (make eval-planner), where the thesis finds '
                           'no place', True),
}


class Cell:
    """perception_node, planner_node, a camera stand-in and an executive on one executor."""

    def __init__(self, context, planner_file):
        from placing_interfaces.msg import Scene
        from placing_interfaces.srv import PlaceObject
        from placing_perception.node import PerceptionNode
        from placing_planner.node import PlannerNode
        from sensor_msgs.msg import PointCloud2
        self.perception = PerceptionNode(context=context, parameter_overrides=[
            Parameter('process_latest_only', value=False),
            Parameter('publish_markers', value=False)])
        self.planner = PlannerNode(context=context, parameter_overrides=[
            Parameter('planner_file', value=str(planner_file))])
        self.executive = rclpy.create_node('executive', context=context)
        self.scenes = []
        self.executive.create_subscription(
            Scene, '/perception_node/scene', self.scenes.append,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.camera = self.executive.create_publisher(
            PointCloud2, TOPIC, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.client = self.executive.create_client(PlaceObject, '/planner_node/place')
        self.executor = MultiThreadedExecutor(num_threads=8, context=context)
        for node in (self.perception, self.planner, self.executive):
            self.executor.add_node(node)
        assert self.spin_until(lambda: self.camera.get_subscription_count() > 0
                               and self.client.service_is_ready())

    def spin_until(self, done, timeout=60.0):
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)
        return done()

    def play(self, scene_name: str, min_height: float) -> None:
        """Send every frame of a bag, then wait for its last scene to reach the planner."""
        self.perception.set_parameters([Parameter(
            'regions.min_height', value=max(-1.0, min_height))])
        with AnyReader([experiments.bag_path(scene_name)]) as reader:
            connections = [c for c in reader.connections if c.topic == TOPIC]
            frames = [bytes(raw) for _, _, raw in reader.messages(connections=connections)]
        self.perception._pipeline.reset()
        self.perception._last_stamp_ns = -1
        before = self.perception.counters.published
        for raw in frames[:-1]:
            self.camera.publish(raw)
        # A replayed bag repeats its stamps: only a scene that arrives after the last frame was
        # sent, with that frame's stamp, is this replay's last scene.
        sent_last = time.monotonic()
        self.camera.publish(frames[-1])
        assert self.spin_until(
            lambda: self.perception.counters.published == before + len(frames))
        assert self.spin_until(lambda: self.scenes)
        last_ns = self.perception._last_stamp_ns

        def planner_has_it():
            scene, age = self.planner._latest_scene()
            return (scene is not None and scene.stamp_ns == last_ns
                    and time.monotonic() - age > sent_last)
        assert self.spin_until(planner_has_it)

    def place(self, object_name: str, candidates: int = 3):
        model = load_catalog()[object_name]
        future = self.client.call_async(request_to_msg(PlaceRequest(
            object_name=object_name, grasp=top_grasp(model), time_budget=BUDGET,
            max_candidates=candidates)))
        assert self.spin_until(future.done, timeout=BUDGET + 30.0)
        return msg_to_result(future.result()), model

    def close(self):
        self.executor.shutdown()
        for node in (self.perception, self.planner, self.executive):
            node.destroy_node()


@pytest.fixture(scope='module')
def cell(tmp_path_factory):
    import os
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(os.environ['ROS_DOMAIN_ID']))
    # Rollout mode: the search checks ROLLOUTS placements whatever the load, so each outcome
    # is the same in every run (only RRTConnect's transits are not seeded).
    planner_file = experiments.rollout_planner_file(
        tmp_path_factory.mktemp('planner') / 'planner.yaml', ROLLOUTS)
    graph = Cell(context, planner_file)
    yield graph
    graph.close()
    context.try_shutdown()


def _cases():
    for entry in experiments.EXPERIMENTS:
        reason, strict = SHORT_OF_THE_THESIS.get(entry.name, (None, False))
        marks = [pytest.mark.xfail(reason=reason, strict=strict)] if reason else []
        yield pytest.param(entry, id=entry.name, marks=marks)


@pytest.mark.parametrize('entry', _cases())
def test_chapter4_outcome(cell, entry):
    truth = experiments.load_truth(entry.scene)
    cell.play(entry.scene, experiments.min_height(entry, truth))
    result, model = cell.place(entry.object_name)
    if not entry.expect_found:
        assert result.status in (PlaceStatus.NO_PLACEMENT, PlaceStatus.TIMEOUT), result.reason
        assert not result.candidates
        return
    assert result.status is PlaceStatus.SUCCESS, result.reason
    assert len(result.trajectory.time_from_start) >= 2
    stacks = experiments.stack_footprints(truth) if entry.scene == 'semi_filled' else {}
    for candidate in result.candidates:
        footprint = experiments.box_footprint(model.size, candidate.pose.matrix())
        assert not experiments.spans_stacks(footprint, stacks), 'placed across the can stacks'
    scene = cell.planner._latest_scene()[0]  # the one it planned in
    bottom = result.placement.position[2] - model.size[2] / 2
    chosen = {r.id: r for r in scene.regions}[result.candidates[0].region_id]
    assert math.isclose(bottom, chosen.height, abs_tol=0.03)
    if entry.scene == 'boxes':  # the lowest layer first
        tops = sorted({round(s.height, 2) for s in truth.surfaces if s.kind == 'solid'})
        assert bottom < tops[-1] - 0.03, f'placed at {bottom:.3f} m, not on the lower layer'
    # best first; placements within motion_tie of the best come in the order of the arm's
    # move to them (PlacementPlanner.rank), so a later one is better by at most that
    tie = load_planner_config(DEFAULT_PLANNER_FILE).motion_tie
    assert np.all(np.diff([c.objective for c in result.candidates]) <= tie + 1e-9)
