# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Motion: RRTConnect paths and descents are valid along their whole length; timing limits."""

from dataclasses import replace
import pathlib
import subprocess
import sys
import threading
import time

import numpy as np
from placing_common.cell import Container
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner.synthetic import four_box_scene, two_box_scene
from placing_planner.motion import (check_path, DESCENT_IK_TIME, MotionConfig,
                                    MotionPlanner)
from placing_planner.object_model import top_grasp
from placing_planner.placement import PlacementProblem
from placing_planner.planner import PlacementPlanner
from placing_planner.timing import (corner_stops, limit_violations, resample,
                                    time_parameterise, TimingConfig)
import pytest

DENSE = 0.005   # [rad], a quarter of OMPL's edge resolution


@pytest.fixture(scope='module')
def placements(planner):
    """Return a few feasible placements of the 26 x 20.5 box on the two-box scene."""
    scene = two_box_scene()
    model = planner.catalog['box_26x20']
    problem = PlacementProblem(model, top_grasp(model))
    # Neither pruning nor the lowest-first sweep: placements on several regions are wanted;
    # rollout mode, so that they do not depend on the machine's load.
    fast = planner.with_config(rollout_budget=300, mcts=planner.config.mcts.__class__(
        stop_at_bound=False, max_rollouts=300, prune_regions=False, sweep_chunk=0))
    outcome, _ = fast.search(scene, problem, np.random.default_rng(4), time.perf_counter() + 10)
    ranked = fast.rank(outcome.feasible)
    regions = {}
    for found in ranked:
        regions.setdefault(found.evaluation.region_index, found.evaluation)
    assert len(regions) >= 2
    return scene, problem, list(regions.values())


def test_motion_to_placements_is_valid_along_its_length(planner, placements):
    scene, problem, evaluations = placements
    world = planner.scene_data(scene).world
    rng = np.random.default_rng(0)
    for evaluation in evaluations:
        result = planner.motion.plan(world, planner.robot.preplace, evaluation.q, rng,
                                     time.perf_counter() + 5.0, problem.full_shape,
                                     problem.descent_shape, problem.tool_T_object,
                                     problem.model.hull)
        assert result.success, result.reason
        path = result.path
        np.testing.assert_allclose(path[0], planner.robot.preplace)
        np.testing.assert_allclose(path[-1], evaluation.q)
        world.attach(problem.full_shape, problem.tool_T_object)
        assert check_path(world, path[:result.descent_index + 1], DENSE) == ''
        world.attach(problem.descent_shape, problem.tool_T_object)
        assert check_path(world, path[result.descent_index:], DENSE) == ''
        # The descent is straight down: the tool keeps its x, y and orientation.
        tools = np.array([planner.robot.tool_pose(q) for q in path[result.descent_index:]])
        assert np.abs(tools[:, :2, 3] - tools[-1, :2, 3]).max() < 1e-3
        assert np.all(np.diff(tools[:, 2, 3]) < 0)
        check_trajectory(result.trajectory, planner.robot, path)


def check_trajectory(trajectory, robot, path):
    config = TimingConfig()
    assert trajectory.joint_names == robot.joint_names
    np.testing.assert_allclose(trajectory.positions[0], path[0])
    np.testing.assert_allclose(trajectory.positions[-1], path[-1], atol=1e-9)
    assert np.all(np.diff(trajectory.time_from_start) > 0)
    limit = robot.velocity_limits * config.velocity_scale
    assert np.all(np.abs(trajectory.velocities) <= limit * (1 + 1e-6))
    np.testing.assert_allclose(trajectory.velocities[[0, -1]], 0.0, atol=1e-9)
    # Within the velocity and acceleration limits everywhere, resampled at 1 kHz.
    assert limit_violations(trajectory, robot.velocity_limits, config) == 0


def test_rrt_connect_goes_around_an_obstacle(planner, make_world):
    robot = planner.robot
    start = robot.preplace
    goal = start + np.array([1.2, 0.3, 0.0, 0.3, 0.0, -0.2, 0.0])
    middle = robot.tool_pose((start + goal) / 2)[:3, 3]
    world = make_world([middle], [[0.12, 0.12, 0.12]], Container())
    assert world.arm_collision(start) == '' and world.arm_collision(goal) == ''
    assert world.arm_collision((start + goal) / 2) != ''
    motion = MotionPlanner(robot, MotionConfig(planning_time=2.0))
    for _ in range(5):
        path, reason, checks = motion.transit(world, start, goal, 2.0)
        assert path is not None, reason
        assert len(path) > 2 and checks > 0       # not the straight line
        np.testing.assert_allclose(path[[0, -1]], [start, goal])
        assert check_path(world, path, DENSE) == ''


def test_a_seeded_transit_repeats_its_path(planner, make_world):
    robot = planner.robot
    start = robot.preplace
    goal = start + np.array([1.2, 0.3, 0.0, 0.3, 0.0, -0.2, 0.0])
    middle = robot.tool_pose((start + goal) / 2)[:3, 3]
    world = make_world([middle], [[0.12, 0.12, 0.12]], Container())
    motion = MotionPlanner(robot, MotionConfig(planning_time=2.0))
    paths = {}
    for seed in (5, 6, 5, 6, 5):
        path, reason, _ = motion.transit(world, start, goal, 2.0, seed=seed)
        assert path is not None and len(path) > 2, reason
        if seed in paths:
            np.testing.assert_array_equal(path, paths[seed])
        paths[seed] = path
    # Another seed draws other samples: another path.
    assert paths[5].shape != paths[6].shape or not np.array_equal(paths[5], paths[6])


def test_a_seeded_motion_does_not_depend_on_the_wall_clock(default_config, default_cell):
    # Rollout mode: the transit's seeded calls end by their iterations. A planning_time far
    # below what they take, as on a loaded machine, must not skip one and change the answer.
    scene = four_box_scene()
    results = []
    for planning_time in (1e-9, 10.0):
        config = replace(default_config, rollout_budget=400, motion=replace(
            default_config.motion, planning_time=planning_time, wrist_turns=False))
        seeded = PlacementPlanner(config, default_cell)
        grasp = top_grasp(seeded.catalog['box_26x16'])
        request = PlaceRequest(object_name='box_26x16', grasp=grasp, time_budget=10.0)
        results.append(seeded.plan(scene, request, np.random.default_rng(3)))
    quick, slow = results
    assert quick.status is PlaceStatus.SUCCESS, quick.reason
    np.testing.assert_array_equal(quick.trajectory.positions, slow.trajectory.positions)
    np.testing.assert_array_equal(quick.candidates[0].pose.matrix(),
                                  slow.candidates[0].pose.matrix())


def test_time_parameterisation_respects_limits():
    velocity = np.array([1.0, 2.0])
    # A fine TOPP-RA grid (min_gridpoints 200) and no headroom: near the time optimum.
    config = TimingConfig(velocity_scale=1.0, acceleration_scale=1.0,
                          acceleration_limits=(4.0, 4.0), sample_period=0.001,
                          min_gridpoints=200, headroom=1.0)
    segments = [np.array([[0.0, 0.0], [1.0, 0.5]]), np.array([[1.0, 0.5], [1.0, -1.5]])]
    trajectory = time_parameterise(segments, ('a', 'b'), velocity, config)
    t, q, v = trajectory.time_from_start, trajectory.positions, trajectory.velocities
    assert np.all(np.abs(v) <= velocity * (1 + 1e-9))
    accel = np.diff(v, axis=0) / np.diff(t)[:, None]
    assert np.all(np.abs(accel) <= 4.0 * 1.01)
    # Reported velocities match the positions' finite differences.
    np.testing.assert_allclose(np.diff(q, axis=0) / np.diff(t)[:, None],
                               (v[1:] + v[:-1]) / 2, atol=2e-3)
    # Time-optimal, stopping between the segments: joint a's 1 rad at 1 rad/s and 4 rad/s^2
    # takes 0.25 + 0.75 + 0.25 s, joint b's 2 rad at 2 rad/s 0.5 + 0.5 + 0.5 s; the jumps of
    # the acceleration make a controller's cubic interpolation overshoot, which the retiming
    # pays for by stretching each segment a little.
    ideal = 1.25 + 1.5
    assert ideal - 1e-3 <= trajectory.duration <= ideal * 1.1


def test_no_nanobind_leak_warnings_at_exit(tmp_path):
    script = tmp_path / 'plan_once.py'
    script.write_text(
        'import numpy as np\n'
        'from placing_planner.robot import RobotModel\n'
        'from placing_planner.collision import ArmShapes, CollisionWorld\n'
        'from placing_planner.motion import MotionPlanner\n'
        'from placing_common.cell import Cell\n'
        'cell = Cell()\n'
        'robot = RobotModel(base=cell.robot_base)\n'
        'world = CollisionWorld(robot, ArmShapes(robot), np.zeros((0, 3)), np.zeros((0, 3)),'
        ' cell.container)\n'
        'goal = robot.preplace + np.array([0.8, 0.2, 0, 0.3, 0, -0.2, 0])\n'
        'path, reason, _ = MotionPlanner(robot).transit(world, robot.preplace, goal, 1.0)\n'
        'assert path is not None, reason\n'
        'print("ok")\n')
    repo = pathlib.Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, str(script)], cwd=repo, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert 'ok' in done.stdout
    assert 'leaked' not in done.stderr


def test_a_sharp_corner_inside_a_segment_keeps_the_limits_at_1khz():
    # The old retiming followed a polyline at a smooth rate: at a corner the velocity jumped.
    velocity = np.array([1.0, 1.0])
    config = TimingConfig(velocity_scale=1.0, acceleration_scale=1.0,
                          acceleration_limits=(3.0, 3.0))
    corner = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.2]])
    trajectory = time_parameterise([corner], ('a', 'b'), velocity, config)
    assert limit_violations(trajectory, velocity, config) == 0
    t, q, qd, qdd = resample(trajectory, 1000.0)
    assert np.max(np.abs(qdd)) <= 3.0 * (1 + 1e-6)
    # It passes through the waypoints without stopping there.
    np.testing.assert_allclose(trajectory.positions[[0, -1]], corner[[0, -1]], atol=1e-9)
    for waypoint in corner[1:-1]:
        nearest = np.argmin(np.linalg.norm(q - waypoint, axis=1))
        assert np.linalg.norm(q[nearest] - waypoint) < 0.05
        assert np.linalg.norm(qd[nearest]) > 0.1
    # Faster than stopping at every corner.
    stops = time_parameterise(corner_stops([corner]), ('a', 'b'), velocity, config)
    assert limit_violations(stops, velocity, config) == 0
    assert trajectory.duration < stops.duration
    # A path-speed bound holds too (the descent's tool speed).
    slow = time_parameterise([corner[:2]], ('a', 'b'), velocity, config, path_speeds=[0.2])
    assert np.max(np.linalg.norm(slow.velocities, axis=1)) <= 0.2 * (1 + 1e-3)
    assert slow.duration >= 1.0 / 0.2


def test_a_path_speed_bound_from_a_waypoint_on_needs_no_stop_there():
    velocity = np.array([1.0, 1.0])
    config = TimingConfig(velocity_scale=1.0, acceleration_scale=1.0,
                          acceleration_limits=(3.0, 3.0))
    line = np.column_stack([np.linspace(0.0, 2.0, 21), np.zeros(21)])
    trajectory = time_parameterise([line], ('a', 'b'), velocity, config, path_speeds=[0.2],
                                   slow_from=[15])
    assert limit_violations(trajectory, velocity, config) == 0
    t, q, qd, _ = resample(trajectory, 1000.0)
    speed = np.linalg.norm(qd, axis=1)
    # Fast before the waypoint at 1.5 rad, within the bound from there on, never at rest.
    assert speed[q[:, 0] < 1.0].max() > 0.5
    assert speed[q[:, 0] >= 1.5].max() <= 0.2 * (1 + 1e-3)
    # It does not stop at the waypoint where the bound begins.
    assert speed[np.abs(q[:, 0] - 1.5) < 0.02].min() > 0.1
    slow_all = time_parameterise([line], ('a', 'b'), velocity, config, path_speeds=[0.2])
    assert trajectory.duration < 0.5 * slow_all.duration


def test_the_transit_blends_into_the_descent_at_its_speed(planner, placements):
    scene, problem, evaluations = placements
    world = planner.scene_data(scene).world
    config = planner.motion.config
    stopping = MotionPlanner(planner.robot, replace(config, blend=False),
                             planner.config.ik)
    timing = config.timing
    blended = 0
    for evaluation in evaluations:
        rng = np.random.default_rng(1)
        result = planner.motion.plan(world, planner.robot.preplace, evaluation.q, rng,
                                     time.perf_counter() + 5.0, problem.full_shape,
                                     problem.descent_shape, problem.tool_T_object,
                                     problem.model.hull)
        assert result.success, result.reason
        trajectory = result.trajectory
        assert limit_violations(trajectory, planner.robot.velocity_limits, timing) == 0
        t, q, qd, _ = resample(trajectory, 1000.0)
        tools = np.array([planner.robot.tool_pose(state)[:3, 3] for state in q[::5]])
        final = planner.robot.tool_pose(evaluation.q)[:3, 3]
        low = tools[:, 2] - final[2] <= config.approach_height - 1e-3
        # The last approach_height: on the vertical line, within the descent speed.
        assert np.abs(tools[low, :2] - final[:2]).max() <= config.blend_tolerance + 1e-4
        speed = np.linalg.norm(np.diff(tools[low], axis=0), axis=1) / 0.005
        assert speed.max() <= config.descent_speed * 1.05
        world.attach(problem.full_shape, problem.tool_T_object)
        over = result.path[:result.descent_index + 1]
        down = result.path[result.descent_index:]
        stops, _ = stopping.retime(world, over, down, problem.descent_shape,
                                   problem.tool_T_object)
        assert trajectory.duration <= stops.duration + 1e-9
        moving = np.linalg.norm(qd, axis=1)[(t > 0.05) & (t < t[-1] - 0.05)]
        blended += bool(moving.min() > 1e-3)
    # At least one motion goes down without stopping at the top of the descent or above.
    assert blended >= 1


def test_a_descent_does_not_fail_on_a_busy_machine(planner, placements):
    """A thread whose C calls hold the GIL for milliseconds stalls the IK steps in between."""
    scene, problem, evaluations = placements
    world = planner.scene_data(scene).world
    world.attach(problem.descent_shape, problem.tool_T_object)
    ik = replace(planner.motion.ik_config, time_limit=0.002)

    def descend():
        return planner.motion.descent(world, evaluations[0].q, np.random.default_rng(0), 0.3,
                                      ik)

    calm, reason = descend()
    assert calm is not None, reason
    # One C call that keeps the GIL until it returns, about 10 ms long here.
    began = time.perf_counter()
    sum(range(100_000))
    count = int(100_000 * 0.01 / max(time.perf_counter() - began, 1e-6))
    stop = threading.Event()
    stalls = []

    def hog() -> None:
        while not stop.is_set():
            began = time.perf_counter()
            sum(range(count))
            stalls.append(time.perf_counter() - began)

    thread = threading.Thread(target=hog, daemon=True)
    thread.start()
    try:
        results = [descend() for _ in range(8)]
    finally:
        stop.set()
        thread.join()
    # It did stall the descents, longer than the IK's own limit, far shorter than a descent's.
    assert len(stalls) >= 8 and ik.time_limit < np.median(stalls) < DESCENT_IK_TIME / 10
    for path, reason in results:
        assert path is not None, reason
        np.testing.assert_array_equal(path, calm)
