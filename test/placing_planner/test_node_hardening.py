# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Bad place requests each get the right status and a reason; the node keeps serving."""

import math
import pathlib

from placing_common.geometry import Pose
from placing_common.place import PlaceRequest, PlaceStatus
from placing_common.scene import Scene
from placing_eval.planner.synthetic import two_box_scene
import pytest

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

HERE = pathlib.Path(__file__).resolve().parent


def _graph_module():
    import importlib.util
    spec = importlib.util.spec_from_file_location('planner_node_graph', HERE / 'test_node.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


GRAPH = _graph_module()


def box(size, **changes):
    values = {'object_name': '', 'object_size': size, 'time_budget': 0.5, 'max_candidates': 1,
              'grasp': Pose([0.0, 0.0, 0.2])}
    values.update(changes)
    return PlaceRequest(**values)


BAD_REQUESTS = [
    ('zero size', box([0.0, 0.1, 0.1]), 'object_size'),
    ('negative size', box([0.1, -0.1, 0.1]), 'object_size'),
    ('NaN size', box([0.1, math.nan, 0.1]), 'object_size'),
    ('inf size', box([0.1, 0.1, math.inf]), 'object_size'),
    ('absurd size', box([40.0, 0.1, 0.1]), 'not plausible'),
    ('unknown name', box([0.1, 0.1, 0.1], object_name='grand_piano'), 'grand_piano'),
    ('through the gripper', box([0.2, 0.2, 0.2], grasp=Pose()), 'gripper'),
    ('zero budget', box([0.1, 0.1, 0.1], time_budget=0.0), 'time_budget'),
    ('negative budget', box([0.1, 0.1, 0.1], time_budget=-3.0), 'time_budget'),
    ('NaN budget', box([0.1, 0.1, 0.1], time_budget=math.nan), 'time_budget'),
    ('too many candidates', box([0.1, 0.1, 0.1], max_candidates=5000), 'max_candidates'),
]


def test_bad_requests_get_invalid_request_with_a_reason(ros_context):
    graph = GRAPH.Graph(ros_context)
    try:
        graph.publish_scene(two_box_scene())
        results = graph.call(*[request for _, request, _ in BAD_REQUESTS])
        for (name, _, words), result in zip(BAD_REQUESTS, results):
            assert result.status is PlaceStatus.INVALID_REQUEST, (name, result.reason)
            assert words in result.reason, (name, result.reason)
        (good,) = graph.call(GRAPH.small_box())
        assert good.status is PlaceStatus.SUCCESS, good.reason
    finally:
        graph.close()


def test_scene_without_regions_gives_no_placement(ros_context):
    graph = GRAPH.Graph(ros_context)
    try:
        graph.publish_scene(Scene(frame_id='world', stamp_ns=1))
        (result,) = graph.call(GRAPH.small_box())
        assert result.status is PlaceStatus.NO_PLACEMENT and 'no horizontal regions' in (
            result.reason)
    finally:
        graph.close()
