# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""PlacementPlanner end to end: request validation, statuses, candidates, trajectories."""

from dataclasses import replace
import math
import time

import numpy as np
from placing_common.geometry import Pose
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner.synthetic import (box_scene, four_box_scene, platform_scene, SceneBox,
                                            two_box_scene)
from placing_planner.errors import ConfigError
from placing_planner.object_model import top_grasp
from placing_planner.placement import PlacementProblem
from placing_planner.planner import load_planner_config, PlannerConfig
from placing_planner.wrist_turns import allowed_turns, object_half_turn_symmetric
import pytest


def request_for(planner, name='box_26x20', **kwargs):
    grasp = top_grasp(planner.catalog[name])
    values = {'object_name': name, 'grasp': grasp, 'time_budget': 1.0}
    values.update(kwargs)
    return PlaceRequest(**values)


@pytest.mark.parametrize('changes, words', [
    ({'object_name': '', 'object_size': [0.0, 0.1, 0.1]}, 'object_size'),
    ({'object_name': '', 'object_size': [np.nan, 0.1, 0.1]}, 'object_size'),
    ({'object_name': '', 'object_size': [np.inf, 0.1, 0.1]}, 'object_size'),
    ({'object_name': '', 'object_size': [2.5, 0.1, 0.1]}, 'not plausible'),
    ({'object_name': '', 'object_size': [0.1, 0.1]}, 'object_size'),
    ({'object_name': 'piano'}, 'unknown object'),
    ({'time_budget': 0.0}, 'time_budget'),
    ({'time_budget': -1.0}, 'time_budget'),
    ({'time_budget': 601.0}, 'time_budget'),
    ({'time_budget': math.nan}, 'time_budget'),
    ({'max_candidates': 101}, 'max_candidates'),
    ({'grasp': Pose()}, 'through the gripper'),
    ({'grasp': Pose([0, 0, 0.06], [0.3826834, 0, 0, 0.9238795])}, 'tilted'),
])
def test_invalid_requests_get_a_reason(planner, changes, words):
    result = planner.plan(two_box_scene(), request_for(planner, **changes),
                          np.random.default_rng(0))
    assert result.status is PlaceStatus.INVALID_REQUEST
    assert words in result.reason
    assert not result.candidates and result.trajectory.duration == 0.0


def test_a_box_by_size_is_placed_lowest_first(planner):
    scene = two_box_scene()
    size = [0.26, 0.205, 0.12]
    grasp = Pose([0, 0, 0.06], [1.0, 0, 0, 0])
    result = planner.plan(scene, PlaceRequest(object_size=size, grasp=grasp, time_budget=2.0,
                                              max_candidates=4), np.random.default_rng(1))
    assert result.status is PlaceStatus.SUCCESS, result.reason
    best = result.candidates[0]
    # The floor (z = 0) is free and reachable: the lowest possible placement.
    floor = min(r.height for r in scene.regions)
    assert abs(best.objective - (-(floor + 0.002))) < 1e-6
    assert abs(best.pose.position[2] - (0.002 + 0.06)) < 1e-6    # box centre above its bottom
    # Candidates: ranked, distinct.
    objectives = [c.objective for c in result.candidates]
    assert objectives == sorted(objectives, reverse=True)
    for i, a in enumerate(result.candidates):
        for b in result.candidates[i + 1:]:
            assert a.region_id != b.region_id or np.linalg.norm(
                a.pose.position[:2] - b.pose.position[:2]) > 0.02
    # The arm configuration holds the object at the placement.
    robot = planner.robot
    world_T_object = robot.tool_pose(best.joint_positions) @ grasp.matrix()
    np.testing.assert_allclose(world_T_object, best.pose.matrix(), atol=5e-4)
    # The trajectory goes from the pre-place configuration to it.
    trajectory = result.trajectory
    np.testing.assert_allclose(trajectory.positions[0], robot.preplace)
    np.testing.assert_allclose(trajectory.positions[-1], best.joint_positions, atol=1e-9)
    stats = result.statistics
    assert 0 <= stats.time_to_first_feasible <= stats.time_to_best <= stats.search_time
    assert stats.total_time <= 2.0 + 0.1
    assert stats.rollouts > 0 and stats.ik_calls > 0 and stats.collision_checks > 0
    assert stats.feasible_placements >= len(result.candidates)


def test_no_region_fits_the_can_package(default_planner):
    # The default cell's UR10 carries the 8.4 kg package (the Panda's 3 kg payload refuses it).
    planner = default_planner
    # Narrow platforms at different heights cover the floor: no 40 x 27 cm surface anywhere.
    scene = platform_scene((0.10, 0.22, 0.14, 0.26))
    # Rollout mode: the proof does not depend on how loaded the machine is.
    proving = planner.with_config(rollout_budget=1_000_000)
    result = proving.plan(scene, request_for(planner, 'can_package', time_budget=0.6),
                          np.random.default_rng(2))
    assert result.status is PlaceStatus.NO_PLACEMENT, result.reason
    assert 'no feasible placement' in result.reason and 'every cell' in result.reason
    assert '100.0 % of' in result.reason
    # Too short a budget to conclude anything: TIMEOUT.
    short = planner.plan(scene, request_for(planner, 'can_package', time_budget=0.02),
                         np.random.default_rng(2))
    assert short.status is PlaceStatus.TIMEOUT and 'budget ran out' in short.reason


def test_a_blocked_start_gives_no_motion(planner):
    tool = planner.robot.tool_pose(planner.robot.preplace)[:3, 3]
    scene = box_scene([SceneBox(0.0, -0.1, (0.4, 0.4, 0.1))])
    blocked = box_scene([SceneBox(0.0, -0.1, (0.4, 0.4, 0.1)),
                         SceneBox(tool[0], tool[1] + 0.12, (0.05, 0.05, 0.1), tool[2])])
    assert planner.plan(scene, request_for(planner, 'small_box', time_budget=0.5),
                        np.random.default_rng(3)).status is PlaceStatus.SUCCESS
    result = planner.plan(blocked, request_for(planner, 'small_box', time_budget=0.5),
                          np.random.default_rng(3))
    assert result.status is PlaceStatus.NO_MOTION and 'pre-place' in result.reason


def test_an_empty_scene_has_no_placement(planner):
    result = planner.plan(box_scene([], min_region_points=10 ** 9),
                          request_for(planner), np.random.default_rng(0))
    assert result.status is PlaceStatus.NO_PLACEMENT and 'no horizontal regions' in result.reason


def test_planner_yaml_loads_and_refuses_typos(tmp_path):
    config = load_planner_config()
    # Beside the robot (the UR10 cell's; the code defaults are the Panda cell's, see
    # test_robot_ur10.py) and its acceleration limits, the shipped file holds the defaults.
    default = PlannerConfig()
    timing = replace(config.motion.timing,
                     acceleration_limits=default.motion.timing.acceleration_limits)
    assert replace(config, robot=default.robot,
                   motion=replace(config.motion, timing=timing)) == default, (
        'config/planner.yaml and the dataclass defaults differ')
    bad = tmp_path / 'planner.yaml'
    bad.write_text('planner:\n  mcts:\n    exploraton: 0.5\n')
    with pytest.raises(ConfigError):
        load_planner_config(bad)
    baseline = tmp_path / 'baseline.yaml'
    baseline.write_text('planner:\n  method: random\n')
    with pytest.raises(ConfigError, match='method'):
        load_planner_config(baseline)


def test_rollout_mode_gives_the_same_answer_every_time(planner):
    # Rollout mode never looks at the clock while searching: the same seed, scene and request
    # give the same status and placements, even with other work on the machine.
    fixed = planner.with_config(rollout_budget=150)
    scene = four_box_scene()
    request = request_for(fixed, 'box_26x16', time_budget=1.0, max_candidates=3)
    answers = [fixed.plan(scene, request, np.random.default_rng(7)) for _ in range(20)]
    first = answers[0]
    assert first.status is PlaceStatus.SUCCESS, first.reason
    for other in answers[1:]:
        assert other.status is first.status
        assert len(other.candidates) == len(first.candidates)
        for a, b in zip(first.candidates, other.candidates):
            np.testing.assert_array_equal(a.pose.matrix(), b.pose.matrix())
            np.testing.assert_array_equal(a.joint_positions, b.joint_positions)
        assert other.statistics.rollouts == first.statistics.rollouts
        # OMPL is seeded from the seed too: the same trajectory.
        np.testing.assert_array_equal(other.trajectory.positions, first.trajectory.positions)
        np.testing.assert_array_equal(other.trajectory.time_from_start,
                                      first.trajectory.time_from_start)
    # Another seed may find another answer, but it is reproducible too.
    again = [fixed.plan(scene, request, np.random.default_rng(8)) for _ in range(2)]
    np.testing.assert_array_equal(again[0].candidates[0].pose.matrix(),
                                  again[1].candidates[0].pose.matrix())


def test_internal_errors_and_frame_mismatches_get_their_own_status(planner):
    scene = two_box_scene()
    other_frame = replace(scene, frame_id='camera_depth_optical_frame')
    result = planner.plan(other_frame, request_for(planner), np.random.default_rng(0))
    assert result.status is PlaceStatus.INTERNAL_ERROR
    assert 'frame mismatch' in result.reason and 'camera_depth_optical_frame' in result.reason
    # A fault inside the search (a searcher that fails: no real input makes the planner raise)
    # is answered, not raised, and not blamed on the request.

    def broken_search(scene, evaluator, deadline, rng, wanted, started):
        raise IndexError('index 7 is out of bounds')

    faulty = planner.with_searcher(broken_search)
    result = faulty.plan(scene, request_for(faulty), np.random.default_rng(0))
    assert result.status is PlaceStatus.INTERNAL_ERROR, result.reason
    assert result.reason == 'internal error: IndexError: index 7 is out of bounds'


def test_placements_as_low_as_the_best_are_tried_quickest_move_first(planner):
    scene = four_box_scene()
    model = planner.catalog['box_26x16']
    problem = PlacementProblem(model, top_grasp(model), planner.config.placement)
    # Rollout mode: IK is bounded by its iterations, so the placements found do not depend on
    # the machine's load.
    wide = planner.with_config(rollout_budget=400, mcts=planner.config.mcts.__class__(
        stop_at_bound=False, max_rollouts=400, prune_regions=False, sweep_chunk=0))
    outcome, _ = wide.search(scene, problem, np.random.default_rng(5), time.perf_counter() + 10)
    turns = allowed_turns(True, object_half_turn_symmetric(model.hull, problem.tool_T_object))
    by_objective = planner.with_config(motion_tie=0.0).rank(outcome.feasible, problem)
    objectives = [f.evaluation.objective for f in by_objective]
    assert objectives == sorted(objectives, reverse=True) and len(objectives) >= 6
    tie = 0.003
    ranked = planner.with_config(motion_tie=tie).rank(outcome.feasible, problem)
    assert {id(f) for f in ranked} == {id(f) for f in by_objective}
    tied = [f for f in ranked if f.evaluation.objective >= objectives[0] - tie]
    assert ranked[:len(tied)] == tied                  # the tied ones first, then the rest
    bounds = [planner._move_bound(f, turns) for f in tied]
    assert bounds == sorted(bounds) and len(tied) >= 2
    rest = [f.evaluation.objective for f in ranked[len(tied):]]
    assert rest == sorted(rest, reverse=True)
    # A quicker placement just below the best one comes first; 2 ties lower, it does not.
    quick = min(by_objective[1:], key=lambda f: planner._move_bound(f, turns))
    assert planner._move_bound(quick, turns) < planner._move_bound(by_objective[0], turns)
    for below, first in ((tie / 2, True), (2 * tie, False)):
        moved = replace(quick, evaluation=replace(
            quick.evaluation, objective=objectives[0] - below))
        others = [f for f in outcome.feasible if f is not quick]
        order = planner.with_config(motion_tie=tie).rank(others + [moved], problem)
        assert (order[0] is moved) == first
