# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The default cell's robot: a UR10 with a vacuum tool, its payload and its pre-place pose."""

from dataclasses import replace
import math

import fcl
import numpy as np
from placing_common.cell import Container
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner.synthetic import two_box_scene
from placing_planner.collision import ArmShapes, CollisionWorld
from placing_planner.errors import ConfigError, RobotModelError
from placing_planner.object_model import box_object, top_grasp
from placing_planner.planner import PlacementPlanner, PlannerConfig
from placing_planner.robot import IkConfig, RobotModel, tool_down_matrix, ToolConfig
import pytest
from scipy.spatial.transform import Rotation

UR10_ARM = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
            'wrist_2_joint', 'wrist_3_joint')


def test_the_ur10_has_six_joints_and_the_vacuum_tool(ur10, default_config):
    assert ur10.joint_names == UR10_ARM and ur10.dof == 6
    assert np.all(ur10.lower >= -2 * math.pi) and np.all(ur10.upper <= 2 * math.pi)
    tool = default_config.robot.tool
    assert [p.name for p in tool.parts] == ['vacuum_flange', 'vacuum_body', 'vacuum_cup']
    for part in tool.parts:
        assert part.name in ur10.geometry_links
    # The TCP is the cup's lip: tool.length along tool0's z, same orientation.
    flange = ur10.model.getFrameId('tool0')
    q = ur10.preplace
    ur10.tool_pose(q)
    world_T_flange = (ur10._base * ur10.data.oMf[flange]).homogeneous
    offset = np.linalg.inv(world_T_flange) @ ur10.tool_pose(q)
    np.testing.assert_allclose(offset[:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(offset[:3, 3], [0.0, 0.0, tool.length], atol=1e-12)
    assert abs(tool.length - 0.25) < 1e-12
    # The carried mass: the rated payload less the tool.
    assert ur10.max_object_mass == pytest.approx(10.0 - 0.8)


def test_vacuum_tool_is_in_the_collision_world(ur10, ur10_shapes):
    tool = ur10.tool_pose(ur10.preplace)
    axis = tool[:3, 2]                         # approach direction (down)
    cube = [0.02, 0.02, 0.02]

    def world_with(centre):
        return CollisionWorld(ur10, ur10_shapes, np.array([centre]), np.array([cube]), None)

    # Cup: lip to 3 cm above it, radius 4 cm; body: 3-23 cm, radius 3 cm; flange: 23-25 cm,
    # radius 4.5 cm (above the lip, along -axis).
    inside = world_with(tool[:3, 3] - 0.015 * axis)
    assert inside.arm_collision(ur10.preplace, explain=True) == 'vacuum_cup hits the scene'
    assert world_with(tool[:3, 3] + 0.025 * axis).arm_collision(ur10.preplace) == ''
    side = tool[:3, 0]
    body = tool[:3, 3] - 0.13 * axis
    assert world_with(body + 0.035 * side).arm_collision(
        ur10.preplace, explain=True) == 'vacuum_body hits the scene'
    assert world_with(body + 0.052 * side).arm_collision(ur10.preplace) == ''
    flange = tool[:3, 3] - 0.235 * axis
    assert world_with(flange + 0.05 * side).arm_collision(
        ur10.preplace, explain=True) == 'vacuum_flange hits the scene'
    assert world_with(flange + 0.07 * side).arm_collision(ur10.preplace) == ''
    # The cup may touch a held object, the body may not.
    assert ur10_shapes.gripper[list(ur10_shapes.links).index('vacuum_cup')]
    assert ur10_shapes.hand[list(ur10_shapes.links).index('vacuum_body')]


def test_ur10_ik_round_trips(ur10):
    rng = np.random.default_rng(11)
    config = IkConfig(time_limit=0.05, max_iterations=200, restarts=3)
    solved, trials = 0, 40
    for _ in range(trials):
        q = np.clip(ur10.preplace + rng.normal(0.0, 0.4, 6), ur10.lower, ur10.upper)
        target = ur10.tool_pose(q)
        result = ur10.ik(target, ur10.preplace, rng, config)
        if not result.success:
            continue
        solved += 1
        reached = ur10.tool_pose(result.q)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 2e-4
        assert Rotation.from_matrix(reached[:3, :3].T @ target[:3, :3]).magnitude() < 2e-3
        assert ur10.within_limits(result.q)
    assert solved >= 0.9 * trials


def test_ur10_reach_sphere_holds_every_sampled_tool_position(ur10):
    # The shoulder's offset from the pan axis: the sphere is centred on the axes' meeting point.
    rng = np.random.default_rng(5)
    base_inverse = np.linalg.inv(ur10.world_T_base)
    for q in rng.uniform(ur10.lower, ur10.upper, (500, ur10.dof)):
        tool = base_inverse @ ur10.tool_pose(q)
        assert np.linalg.norm(tool[:3, 3] - ur10.reach_centre) <= ur10.reach_radius
    assert ur10.reach_radius < 1.3 + 0.25 + 0.1   # the UR10's reach plus the tool, not more


def test_preplace_tool_pose_is_solved_at_start(ur10, default_config, default_cell):
    pose = ur10.tool_pose(ur10.preplace)
    np.testing.assert_allclose(pose, tool_down_matrix((0.0, 0.0, 0.75), 0.0), atol=1e-4)
    assert ur10.within_limits(ur10.preplace)
    elbow = ur10.joint_names.index('elbow_joint')
    assert ur10.preplace[elbow] > 0.5       # the seed's branch: elbow up
    world = CollisionWorld(ur10, ArmShapes(ur10), np.zeros((0, 3)), np.zeros((0, 3)),
                           default_cell.container)
    assert world.arm_collision(ur10.preplace, explain=True) == ''
    # Raw joint values still work: the solved configuration given as it is.
    raw = replace(default_config.robot, preplace_tool_pose=(),
                  preplace_configuration=tuple(ur10.preplace))
    assert np.array_equal(RobotModel(raw, default_cell.robot_base).preplace, ur10.preplace)
    # Another pose is solved to that pose; one out of reach is refused at start.
    moved = replace(default_config.robot, preplace_tool_pose=(0.1, -0.1, 0.7, 0.5))
    robot = RobotModel(moved, default_cell.robot_base)
    np.testing.assert_allclose(robot.tool_pose(robot.preplace),
                               tool_down_matrix((0.1, -0.1, 0.7), 0.5), atol=1e-4)
    with pytest.raises(ConfigError, match='preplace_tool_pose'):
        RobotModel(replace(default_config.robot, preplace_tool_pose=(2.0, 0.0, 0.7, 0.0)),
                   default_cell.robot_base)


def test_no_link_pair_touches_in_every_configuration(ur10, ur10_shapes, default_config):
    # Without an SRDF only neighbouring links are skipped; a pair in contact in every
    # configuration would make every state invalid and would belong in
    # allowed_collision_pairs. 500 random configurations: none is (the largest share is
    # the forearm and wrist 2, about a quarter).
    assert default_config.robot.allowed_collision_pairs == ()
    rng = np.random.default_rng(0)
    items = [fcl.CollisionObject(shape, fcl.Transform()) for shape in ur10_shapes.shapes]
    pairs = ur10_shapes.pairs
    touching = np.zeros(len(pairs), dtype=int)
    samples = 500
    for q in rng.uniform(ur10.lower, ur10.upper, (samples, ur10.dof)):
        placements = ur10.base_placements(q)
        for item, geometry in zip(items, ur10_shapes.geometry):
            matrix = placements[int(geometry)].homogeneous
            item.setTransform(fcl.Transform(matrix[:3, :3], matrix[:3, 3]))
        for k, (i, j) in enumerate(pairs):
            result = fcl.CollisionResult()
            fcl.collide(items[i], items[j], fcl.CollisionRequest(), result)
            touching[k] += result.is_collision
    assert touching.max() < 0.5 * samples
    checked = {frozenset((ur10_shapes.links[i], ur10_shapes.links[j])) for i, j in pairs}
    assert frozenset(('upper_arm_link', 'forearm_link')) not in checked      # neighbours
    assert frozenset(('forearm_link', 'vacuum_cup')) in checked
    assert frozenset(('base_link', 'upper_arm_link')) in checked


def test_a_request_heavier_than_the_payload_is_refused(planner, default_cell, default_config):
    # The Panda's 3 kg against the 8.4 kg can package: both masses in the reason.
    grasp = top_grasp(planner.catalog['can_package'])
    result = planner.plan(two_box_scene(), PlaceRequest(object_name='can_package', grasp=grasp,
                                                        time_budget=0.5),
                          np.random.default_rng(0))
    assert result.status is PlaceStatus.INVALID_REQUEST
    assert '8.4 kg' in result.reason and '3 kg' in result.reason
    # The UR10 carries 10 kg less its 0.8 kg tool: 9.5 kg is refused, 9.0 kg is not.
    heavy = box_object([0.3, 0.2, 0.1], 9.5, name='anvil')
    light = box_object([0.3, 0.2, 0.1], 9.0, name='crate')
    ur10_planner = PlacementPlanner(default_config, default_cell, {'anvil': heavy, 'crate': light})
    refused = ur10_planner.plan(two_box_scene(), PlaceRequest(
        object_name='anvil', grasp=top_grasp(heavy), time_budget=0.5), np.random.default_rng(0))
    assert refused.status is PlaceStatus.INVALID_REQUEST
    for words in ('9.5 kg', '9.2 kg', 'payload 10 kg', '0.8 kg'):
        assert words in refused.reason
    accepted = ur10_planner.plan(two_box_scene(), PlaceRequest(
        object_name='crate', grasp=top_grasp(light), time_budget=0.5), np.random.default_rng(0))
    assert accepted.status is not PlaceStatus.INVALID_REQUEST, accepted.reason


def test_the_default_cell_places_a_box_with_a_trajectory(default_planner):
    planner = default_planner
    model = planner.catalog['box_26x16']
    result = planner.plan(two_box_scene(), PlaceRequest(
        object_name='box_26x16', grasp=top_grasp(model), time_budget=2.0),
        np.random.default_rng(1))
    assert result.status is PlaceStatus.SUCCESS, result.reason
    trajectory = result.trajectory
    assert trajectory.joint_names == UR10_ARM
    np.testing.assert_allclose(trajectory.positions[0], planner.robot.preplace)
    best = result.candidates[0]
    world_T_object = planner.robot.tool_pose(best.joint_positions) @ top_grasp(model).matrix()
    np.testing.assert_allclose(world_T_object, best.pose.matrix(), atol=5e-4)


def test_tool_configs_are_checked(default_config, default_cell):
    with pytest.raises(ConfigError, match='at least one part'):
        ToolConfig(parts=())
    with pytest.raises(ConfigError, match='unknown keys'):
        ToolConfig(parts=({'name': 'cup', 'radius': 0.02, 'length': 0.02, 'colour': 'red'},))
    with pytest.raises(ConfigError, match='distinct'):
        ToolConfig(parts=({'name': 'cup', 'radius': 0.02, 'length': 0.02},) * 2)
    with pytest.raises(ConfigError):
        ToolConfig(parts=({'name': 'cup', 'radius': 0.0, 'length': 0.02},))
    box = ToolConfig(parts=({'name': 'plate', 'size': [0.1, 0.05, 0.01]},), mass=0.3)
    assert box.length == pytest.approx(0.01)
    robot_config = default_config.robot
    with pytest.raises(RobotModelError, match='mount frame'):
        RobotModel(replace(robot_config, tool=replace(robot_config.tool, mount_frame='nope')),
                   default_cell.robot_base)
    with pytest.raises(ConfigError, match='as heavy as the payload'):
        RobotModel(replace(robot_config, payload=0.5), default_cell.robot_base)
    with pytest.raises(ConfigError, match='exceed the URDF'):
        RobotModel(replace(robot_config, joint_limits=(('elbow_joint', -4.0, 4.0),)),
                   default_cell.robot_base)
    with pytest.raises(ConfigError, match='joint_limits'):
        replace(robot_config, joint_limits=(('no_joint', -1.0, 1.0),))


def test_the_panda_cell_file_is_the_code_default(panda_config):
    assert panda_config == PlannerConfig()
    assert panda_config.robot.payload == 3.0 and panda_config.robot.tool is None


def test_cell_files_differ_only_in_the_robot(cell, default_cell):
    assert cell.container == default_cell.container == Container()
    assert cell.camera_pose == default_cell.camera_pose
    assert cell.world_frame == default_cell.world_frame
    assert cell.robot_base != default_cell.robot_base
