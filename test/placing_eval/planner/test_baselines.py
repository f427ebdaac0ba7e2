# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The baselines search with the planner's own checks, handed to it as searchers."""

import time

import numpy as np
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner.baselines import fastest_possible, grid_searcher, GridConfig, \
    random_searcher, stop_at_every_waypoint
from placing_eval.planner.synthetic import platform_scene
from placing_planner.motion import MotionConfig
from placing_planner.object_model import top_grasp
from placing_planner.placement import PlacementProblem
from placing_planner.timing import TimingConfig
import pytest


@pytest.mark.parametrize('name, searcher', [
    ('random', random_searcher(max_rollouts=300)),
    ('grid', grid_searcher(GridConfig(step=0.08, yaw_steps=4))),
])
def test_baselines_find_placements_with_the_same_checks(planner, name, searcher):
    # Rollout mode: the searchers end by their own bounds (300 samples; the whole grid), not
    # by the clock, so the answer does not depend on the machine's load.
    scene = platform_scene((0.25, 0.12))
    model = planner.catalog['box_26x16']
    request = PlaceRequest(object_name='box_26x16', grasp=top_grasp(model), time_budget=10.0)
    searching = planner.with_config(rollout_budget=1).with_searcher(searcher)
    result = searching.plan(scene, request, np.random.default_rng(5))
    assert result.status is PlaceStatus.SUCCESS, (name, result.reason)
    assert name in result.reason
    assert abs(result.candidates[0].objective + 0.122) < 1e-6


def test_the_runtime_planner_keeps_the_tree_search(planner):
    assert planner.searcher is None
    assert planner.with_searcher(random_searcher()).searcher is not None
    assert planner.searcher is None


def test_the_filing_time_retiming_stops_at_every_waypoint():
    # Two joints at 1 rad/s and 2 rad/s^2, both scaled by 0.5: a 1 rad move of joint 0 on the
    # cubic scaling lasts max(1.5 x 1 / 0.5, sqrt(6 x 1 / 1)) = 3 s; a stop half way makes it
    # two 0.5 rad pieces of max(1.5, sqrt(3)) s each. The descent of 0.05 m of tool travel at
    # 0.1 m/s lasts at least 0.75 s.
    config = MotionConfig(descent_speed=0.1, timing=TimingConfig(
        velocity_scale=0.5, acceleration_scale=0.5, acceleration_limits=(2.0, 2.0)))
    limits = np.array([1.0, 1.0])
    straight = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.01]])
    halted = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.0, 0.01]])
    tools = np.array([[0.0, 0.0, 0.3], [0.0, 0.0, 0.3], [0.0, 0.0, 0.25]])
    descent = 0.75
    assert stop_at_every_waypoint(straight, 1, tools, limits, config) == pytest.approx(
        3.0 + descent)
    assert stop_at_every_waypoint(halted, 2, np.vstack([tools[:1], tools]), limits,
                                  config) == pytest.approx(2 * np.sqrt(3.0) + descent)


def test_no_retiming_beats_the_bound_on_a_path():
    # Joint 0 moves 1 rad at 0.5 rad/s and 1 rad/s^2 (scaled limits), then the tool descends
    # 0.05 m (the approach height) at 0.1 m/s while joint 0 stands still: joint 0 must stop
    # before the descent, 1 / 0.5 + 0.5 / 1 = 2.5 s (it cruises from 0.25 to 0.75 rad), then
    # the descent's 0.5 s; the whole path's rest-to-rest bound alone is 2.5 s.
    config = MotionConfig(descent_speed=0.1, approach_height=0.05, timing=TimingConfig(
        velocity_scale=0.5, acceleration_scale=0.5, acceleration_limits=(2.0, 2.0)))
    limits = np.array([1.0, 1.0])
    straight = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.01]])
    tools = np.array([[0.0, 0.0, 0.3], [0.0, 0.0, 0.3], [0.0, 0.0, 0.25]])
    bound = fastest_possible(straight, 1, tools, limits, config)
    assert bound == pytest.approx(3.0)
    assert stop_at_every_waypoint(straight, 1, tools, limits, config) > bound
    # A short move never reaches the velocity limit: 0.1 rad rest to rest at 1 rad/s^2 is
    # 2 sqrt(0.1) s; the descent is now 0.1 m high and only its last 0.05 m is slow.
    short = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.01], [0.1, 0.02]])
    higher = np.array([[0.0, 0.0, 0.35], [0.0, 0.0, 0.35], [0.0, 0.0, 0.3], [0.0, 0.0, 0.25]])
    assert fastest_possible(short, 1, higher, limits, config) == pytest.approx(
        2 * np.sqrt(0.1) + 0.5)


def test_the_planners_motion_is_near_the_bound_on_its_path(planner):
    # Today's retiming on the path it planned: never below the bound by more than the corner
    # its spline cuts, and within 30 % above it.
    scene = platform_scene((0.25, 0.12))
    model = planner.catalog['box_26x16']
    request = PlaceRequest(object_name='box_26x16', grasp=top_grasp(model), time_budget=10.0)
    motions = []
    original = planner.motion.plan

    def recorded(*args, **kwargs):
        motions.append(original(*args, **kwargs))
        return motions[-1]

    planner.motion.plan = recorded
    try:
        searching = planner.with_config(rollout_budget=300)
        result = searching.plan(scene, request, np.random.default_rng(2))
    finally:
        planner.motion.plan = original
    assert result.status is PlaceStatus.SUCCESS, result.reason
    motion = [m for m in motions if m.success][-1]
    tools = np.array([planner.robot.tool_pose(q)[:3, 3] for q in motion.path])
    bound = fastest_possible(motion.path, motion.descent_index, tools,
                             planner.robot.velocity_limits, planner.config.motion)
    assert 0.95 * bound <= result.trajectory.duration <= 1.3 * bound


def test_a_baselines_times_count_from_the_search_call_like_the_trees(planner):
    # The set-up the searchers share (the scene's data, the evaluator) is charged to each:
    # a baseline's first feasible time is at least the time from the call to its first check.
    scene = platform_scene((0.25, 0.12))
    model = planner.catalog['box_26x16']
    problem = PlacementProblem(model, top_grasp(model), planner.config.placement)
    began = []
    searcher = random_searcher(max_rollouts=200)

    def timed(scene, evaluator, deadline, rng, wanted, started):
        began.append((started, time.perf_counter()))
        time.sleep(0.05)
        return searcher(scene, evaluator, deadline, rng, wanted, started)

    outcome, _ = planner.search(scene, problem, np.random.default_rng(0),
                                time.perf_counter() + 5.0, searcher=timed)
    started, entered = began[0]
    assert started <= entered
    assert outcome.feasible and outcome.feasible[0].time >= 0.05 + (entered - started)
