# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""RobotModel: the URDF loads, IK round trips, unreachable targets fail within the time bound."""

import math
import time

import numpy as np
from placing_common.geometry import Pose
from placing_planner.errors import ConfigError, RobotModelError
from placing_planner.robot import IkConfig, IkStatus, RobotConfig, RobotModel, tool_down_matrix
import pytest
from scipy.spatial.transform import Rotation


def test_model_has_the_seven_arm_joints_and_the_tool(robot):
    assert robot.joint_names == tuple(f'panda_joint{i}' for i in range(1, 8))
    assert robot.dof == 7
    assert np.all(robot.lower < robot.upper)
    assert robot.velocity_limits.shape == (7,)
    # Adjacent links never form a self-collision pair; SRDF 'Never' pairs are dropped too.
    pairs = {frozenset((robot.geometry_links[i], robot.geometry_links[j]))
             for i, j in robot.self_collision_pairs}
    assert frozenset(('panda_link3', 'panda_link4')) not in pairs
    assert frozenset(('panda_link0', 'panda_link2')) not in pairs
    assert frozenset(('panda_link0', 'panda_hand')) in pairs


def test_preplace_configuration_looks_down_at_the_container(robot, cell):
    pose = robot.tool_pose(robot.preplace)
    assert np.linalg.norm(pose[:2, 3]) < 0.01
    assert abs(pose[2, 3] - 0.75) < 0.01
    assert pose[2, 3] > cell.container.wall_height + 0.2
    assert pose[:3, 2] @ [0, 0, -1] > math.cos(math.radians(1))
    # The base pose comes from the cell.
    np.testing.assert_allclose(robot.world_T_base[:3, 3], cell.robot_base.position)


def test_ik_round_trip_from_the_preplace_seed(robot):
    rng = np.random.default_rng(7)
    config = IkConfig(time_limit=0.05, max_iterations=200, restarts=3)
    solved = 0
    trials = 40
    for _ in range(trials):
        q = np.clip(robot.preplace + rng.normal(0.0, 0.4, 7), robot.lower, robot.upper)
        target = robot.tool_pose(q)
        result = robot.ik(target, robot.preplace, rng, config)
        if not result.success:
            continue
        solved += 1
        reached = robot.tool_pose(result.q)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 2e-4
        angle = Rotation.from_matrix(reached[:3, :3].T @ target[:3, :3]).magnitude()
        assert angle < 2e-3
        assert robot.within_limits(result.q)
    assert solved >= 0.9 * trials


def test_ik_free_yaw_matches_only_the_tool_axis(robot):
    rng = np.random.default_rng(3)
    target = tool_down_matrix([0.05, 0.1, 0.3], 2.0)
    result = robot.ik(target, robot.preplace, rng, IkConfig(time_limit=0.05), free_yaw=True)
    assert result.success
    reached = robot.tool_pose(result.q)
    np.testing.assert_allclose(reached[:3, 3], target[:3, 3], atol=2e-4)
    assert reached[:3, 2] @ target[:3, 2] > math.cos(2e-3)


def test_unreachable_poses_fail_within_the_bounds(robot):
    rng = np.random.default_rng(0)
    far = tool_down_matrix([1.5, 0.0, 0.2], 0.0)            # 2 m from the base
    result = robot.ik(far, robot.preplace, rng, IkConfig())
    assert result.status is IkStatus.OUT_OF_REACH and result.iterations == 0
    shoulder = robot.world_T_base[:3, :3] @ robot.reach_centre + robot.world_T_base[:3, 3]
    assert np.linalg.norm(far[:3, 3] - shoulder) > robot.reach_radius
    # Inside the reach sphere but inside the robot's own base: only the bounds stop it.
    inside = tool_down_matrix(robot.world_T_base[:3, 3] + [0.0, 0.0, 0.05], 0.0)
    config = IkConfig(time_limit=0.005, max_iterations=100000, restarts=1000)
    began, began_cpu = time.perf_counter(), time.thread_time()
    result = robot.ik(inside, robot.preplace, rng, config)
    elapsed, busy = time.perf_counter() - began, time.thread_time() - began_cpu
    assert result.status is IkStatus.TIMEOUT
    # It stops at its limit: the work it does (this thread's CPU time) stays within 10 times
    # the limit; the wall time also counts what a shared machine's scheduler takes from it.
    assert elapsed >= 0.005 and busy < 0.05 and elapsed < 1.0
    assert result.position_error > 0.01
    bounded = robot.ik(inside, robot.preplace, rng, IkConfig(max_iterations=20, restarts=0,
                                                             time_limit=10.0))
    assert bounded.status is IkStatus.NO_CONVERGENCE and bounded.iterations <= 20


def test_rows_within_limits_is_within_limits_row_by_row(robot):
    rng = np.random.default_rng(1)
    span = robot.upper - robot.lower
    states = rng.uniform(robot.lower - 0.2 * span, robot.upper + 0.2 * span, (500, robot.dof))
    states[:5] = robot.lower
    states[5:10] = robot.upper
    inside = robot.rows_within_limits(states)
    assert inside.tolist() == [robot.within_limits(q) for q in states]
    assert 10 <= inside.sum() < 500
    assert not robot.rows_within_limits(np.zeros((3, robot.dof + 1))).any()


def test_reach_sphere_holds_every_sampled_tool_position(robot):
    rng = np.random.default_rng(9)
    base_inverse = np.linalg.inv(robot.world_T_base)
    for q in rng.uniform(robot.lower, robot.upper, (500, robot.dof)):
        tool = base_inverse @ robot.tool_pose(q)
        assert np.linalg.norm(tool[:3, 3] - robot.reach_centre) <= robot.reach_radius


def test_base_pose_moves_the_tool(cell):
    moved = RobotModel(base=Pose([-0.45, 0.1, 0.30]))
    reference = RobotModel(base=cell.robot_base)
    shift = moved.tool_pose(moved.preplace)[:3, 3] - reference.tool_pose(moved.preplace)[:3, 3]
    np.testing.assert_allclose(shift, [0.10, 0.1, 0.0], atol=1e-9)


def test_bad_configs_are_refused():
    with pytest.raises(ConfigError):
        IkConfig(time_limit=0)
    with pytest.raises(ConfigError):
        RobotConfig(preplace_configuration=(0.0, 1.0))
    with pytest.raises(RobotModelError):
        RobotModel(RobotConfig(tool_frame='no_such_frame'))
    with pytest.raises(RobotModelError):
        RobotModel(RobotConfig(arm_joints=('panda_joint1', 'elbow'),
                               preplace_configuration=(0.0, 0.0)))
    with pytest.raises(ConfigError):
        RobotModel(RobotConfig(preplace_configuration=(0, 0, 0, 0, 0, 0, 0)))  # joint4 < 0
