# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
from dataclasses import replace
import math

import numpy as np
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner.synthetic import four_box_scene
from placing_planner.object_model import box_object, top_grasp
from placing_planner.planner import PlacementPlanner
from placing_planner.wrist_turns import allowed_turns, last_joint_rolls_tool, nearest_turn, \
    object_half_turn_symmetric, turned_pose, turned_states
import pytest


def _samples(robot):
    return np.stack([robot.preplace, (robot.lower + robot.upper) / 2])


def test_the_last_joint_of_both_arms_rolls_the_tool(robot, ur10):
    assert last_joint_rolls_tool(robot.tool_pose, _samples(robot))
    assert last_joint_rolls_tool(ur10.tool_pose, _samples(ur10))


def test_a_tool_centre_off_the_last_axis_does_not_roll(ur10):
    offset = np.eye(4)
    offset[0, 3] = 0.05

    def off_axis(q):
        return ur10.tool_pose(q) @ offset

    assert not last_joint_rolls_tool(off_axis, _samples(ur10))
    assert allowed_turns(False, True) == ()


def test_a_box_grasped_at_its_top_centre_is_half_turn_symmetric():
    box = box_object([0.26, 0.16, 0.1], 1.0)
    grasp = top_grasp(box).matrix()
    assert object_half_turn_symmetric(box.hull, grasp)
    assert allowed_turns(True, True) == (-2, -1, 1, 2)
    shifted = grasp.copy()
    shifted[0, 3] += 0.02
    assert not object_half_turn_symmetric(box.hull, shifted)
    wedge = np.array([[0, 0, 0], [0.2, 0, 0], [0, 0.1, 0], [0, 0, 0.1]], dtype=np.float64)
    assert not object_half_turn_symmetric(wedge, grasp)
    assert allowed_turns(True, False) == (-2, 2)


def test_the_turned_pose_takes_the_same_space():
    box = box_object([0.26, 0.16, 0.1], 1.0)
    grasp = top_grasp(box).matrix()
    world_T_object = np.eye(4)
    world_T_object[:3, 3] = [0.5, 0.1, 0.2]
    turned = turned_pose(world_T_object, grasp, 1)
    assert not np.allclose(turned, world_T_object)
    before = box.hull @ world_T_object[:3, :3].T + world_T_object[:3, 3]
    after = box.hull @ turned[:3, :3].T + turned[:3, 3]
    assert {tuple(v) for v in np.round(before, 9)} == {tuple(v) for v in np.round(after, 9)}
    np.testing.assert_allclose(turned_pose(world_T_object, grasp, 2), world_T_object)


def test_the_nearest_turn_saves_the_spin_within_the_limits():
    limits = np.full(3, 1.0)
    lower, upper = np.full(3, -2 * math.pi), np.full(3, 2 * math.pi)
    start = np.zeros(3)
    descent = np.array([[0.1, 0.2, 2.9], [0.1, 0.25, 2.95]])
    assert nearest_turn(start, descent, (-2, -1, 1, 2), limits, lower, upper) == -1
    np.testing.assert_allclose(turned_states(descent, -1)[:, -1], descent[:, -1] - math.pi)
    # Without the half turn only 2 pi steps remain, none of which helps here.
    assert nearest_turn(start, descent, (-2, 2), limits, lower, upper) == 0
    # The turn would leave the joint's range.
    narrow = upper.copy()
    narrow[-1] = 0.0
    assert nearest_turn(start, descent, (-1,), limits, np.full(3, -0.1), narrow) == 0
    # A gain below min_gain keeps the descent as it is.
    near = np.array([[0.0, 0.0, math.pi / 2 + 0.01]])
    assert nearest_turn(start, near, (-1,), limits, lower, upper) == 0


@pytest.fixture(scope='module')
def turning_planners(default_config, default_cell):
    def make(turns):
        config = replace(default_config, rollout_budget=400,
                         motion=replace(default_config.motion, wrist_turns=turns))
        return PlacementPlanner(config, default_cell)

    return make(False), make(True)


def test_the_planner_reaches_a_box_without_spinning_the_wrist(turning_planners):
    spinning, turning = turning_planners
    scene = four_box_scene()
    model = turning.catalog['box_26x16']
    grasp = top_grasp(model)
    # A budget whose motion share (30 %) the transits never reach: seed 3's takes 0.6-0.8 s of
    # RRTConnect's seeded iterations, and a deadline that cuts it on a loaded machine makes the
    # planner fall back to another candidate.
    request = PlaceRequest(object_name='box_26x16', grasp=grasp, time_budget=10.0)
    durations = {False: [], True: []}
    spins = {False: [], True: []}
    for seed in (1, 3):
        for planner in (spinning, turning):
            result = planner.plan(scene, request, np.random.default_rng(seed))
            assert result.status is PlaceStatus.SUCCESS, result.reason
            positions = np.asarray(result.trajectory.positions)
            turns = planner.config.motion.wrist_turns
            spins[turns].append(abs(positions[-1, -1] - positions[0, -1]))
            durations[turns].append(result.trajectory.duration)
            best = result.candidates[0]
            np.testing.assert_allclose(positions[-1], best.joint_positions, atol=1e-9)
            world_T_object = planner.robot.tool_pose(best.joint_positions) @ grasp.matrix()
            np.testing.assert_allclose(world_T_object, best.pose.matrix(), atol=5e-4)
    assert max(spins[False]) > math.pi / 2
    assert max(spins[True]) <= math.pi / 2 + 1e-6
    assert sum(durations[True]) < sum(durations[False])
