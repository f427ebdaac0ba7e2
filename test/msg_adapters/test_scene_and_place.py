# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Scene and PlaceObject conversions: plain dataclasses -> messages -> CDR -> dataclasses."""

from msg_adapters.errors import MessageContentError
from msg_adapters.place import msg_to_request, msg_to_result, request_to_msg, result_to_msg
from msg_adapters.scene import msg_to_scene, scene_to_msg
import numpy as np
from placing_common.geometry import Pose
from placing_common.place import (JointTrajectory, PlacementCandidate, PlaceRequest,
                                  PlaceResult, PlaceStatus, PlanningStatistics)
from placing_common.scene import Region, Scene
import pytest

rclpy_serialization = pytest.importorskip('rclpy.serialization')


def cdr_round_trip(msg):
    raw = rclpy_serialization.serialize_message(msg)
    return rclpy_serialization.deserialize_message(raw, type(msg))


def make_scene(rng):
    points = rng.uniform(-0.3, 0.3, size=(50, 3)).astype(np.float32)
    regions = tuple(
        Region(id=i, height=0.1 * i, centroid=[0.01 * i, 0.0, 0.1 * i], major_axis=[1, 0, 0],
               minor_axis=[0, 1, 0], area=0.02 + i, tilt=0.01, curvature=0.002,
               outline=rng.uniform(-0.2, 0.2, size=(5, 2)),
               point_indices=rng.choice(50, size=7, replace=False))
        for i in range(3))
    return Scene(frame_id='world', stamp_ns=1_765_000_000_000_000_001,
                 source_frame_id='camera_depth_optical_frame',
                 obstacle_centers=rng.normal(size=(4, 3)), obstacle_sizes=rng.uniform(
                     0.01, 0.3, size=(4, 3)), regions=regions, support_points=points,
                 processing_time=0.0042)


def test_scene_round_trip():
    scene = make_scene(np.random.default_rng(3))
    back = msg_to_scene(cdr_round_trip(scene_to_msg(scene)))
    assert (back.frame_id, back.stamp_ns, back.source_frame_id) == (
        scene.frame_id, scene.stamp_ns, scene.source_frame_id)
    np.testing.assert_array_equal(back.obstacle_centers, scene.obstacle_centers)
    np.testing.assert_array_equal(back.obstacle_sizes, scene.obstacle_sizes)
    np.testing.assert_array_equal(back.support_points, scene.support_points)
    assert back.processing_time == scene.processing_time
    for mine, theirs in zip(scene.regions, back.regions, strict=True):
        assert (mine.id, mine.height, mine.area) == (theirs.id, theirs.height, theirs.area)
        np.testing.assert_allclose(theirs.outline, mine.outline, atol=1e-7)  # Point32
        np.testing.assert_array_equal(theirs.point_indices, mine.point_indices)
        np.testing.assert_array_equal(theirs.centroid, mine.centroid)


def test_empty_scene_round_trip():
    back = msg_to_scene(cdr_round_trip(scene_to_msg(Scene())))
    assert back.regions == () and back.support_points.shape == (0, 3)
    assert back.obstacle_centers.shape == (0, 3)


def test_scene_with_ragged_obstacles_is_refused():
    msg = scene_to_msg(make_scene(np.random.default_rng(4)))
    msg.obstacle_centers = [0.0, 1.0]
    with pytest.raises(MessageContentError, match='multiple of 3'):
        msg_to_scene(msg)


def test_region_indexing_beyond_the_cloud_is_refused():
    msg = scene_to_msg(make_scene(np.random.default_rng(5)))
    msg.regions[0].point_indices = [0, 999]
    with pytest.raises(MessageContentError, match='beyond'):
        msg_to_scene(msg)


def test_request_round_trip_keeps_invalid_values_for_the_planner():
    request = PlaceRequest(object_name='', object_size=[0.26, float('nan'), -1.0],
                           grasp=Pose([0, 0, 0.05], [0, 0, 0.3826834, 0.9238795]),
                           time_budget=0.0, max_candidates=5)
    back = msg_to_request(cdr_round_trip(request_to_msg(request)))
    np.testing.assert_array_equal(back.object_size, request.object_size)
    np.testing.assert_allclose(back.grasp.orientation, request.grasp.orientation)
    assert (back.time_budget, back.max_candidates) == (0.0, 5)


def test_zero_quaternion_grasp_is_refused():
    msg = request_to_msg(PlaceRequest(object_name='box'))
    msg.grasp.orientation.w = 0.0
    with pytest.raises(MessageContentError, match='non-zero quaternion'):
        msg_to_request(msg)


def test_result_round_trip():
    candidates = tuple(PlacementCandidate(Pose.from_xyz_yaw([0.1 * i, 0.0, 0.05], 0.3 * i),
                                          objective=-0.05 - i, region_id=i,
                                          joint_positions=np.linspace(0, 1, 7) * i)
                       for i in range(3))
    trajectory = JointTrajectory([f'panda_joint{i}' for i in range(1, 8)],
                                 np.random.default_rng(0).normal(size=(4, 7)),
                                 np.zeros((4, 7)), [0.0, 0.25, 0.5, 1.125])
    stats = PlanningStatistics(time_to_first_feasible=0.012, time_to_best=0.2,
                               search_time=0.3, motion_time=0.1, total_time=0.45,
                               rollouts=812, collision_checks=900, support_checks=700,
                               ik_calls=650, feasible_placements=40)
    result = PlaceResult(PlaceStatus.SUCCESS, 'placed on region 0', 'world', 99, candidates,
                         trajectory, stats)
    back = msg_to_result(cdr_round_trip(result_to_msg(result)))
    assert back.status is PlaceStatus.SUCCESS and back.reason == result.reason
    assert back.placement == candidates[0].pose
    assert [c.region_id for c in back.candidates] == [0, 1, 2]
    np.testing.assert_array_equal(back.trajectory.positions, trajectory.positions)
    np.testing.assert_allclose(back.trajectory.time_from_start, trajectory.time_from_start)
    assert back.statistics == stats


def test_failed_result_has_no_placement():
    result = PlaceResult(PlaceStatus.NO_SCENE, 'no scene received yet')
    back = msg_to_result(cdr_round_trip(result_to_msg(result)))
    assert back.status is PlaceStatus.NO_SCENE and back.placement is None


def test_status_codes_match_the_service_constants():
    from placing_interfaces.srv import PlaceObject
    for status in PlaceStatus:
        assert getattr(PlaceObject.Response, f'STATUS_{status.name}') == status.value
