# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Monte Carlo tree search on hand-built scenes: the known optimum, determinism, rewards."""

import time

import numpy as np
from placing_common.cell import Container
from placing_common.geometry import Pose
from placing_eval.planner.synthetic import box_scene, platform_scene, SceneBox
from placing_planner.errors import ConfigError
from placing_planner.mcts import MctsConfig, relaxation_reward
from placing_planner.object_model import box_object, top_grasp
from placing_planner.placement import Evaluation, PlacementProblem
from placing_planner.planner import PlannerConfig
from placing_planner.robot import IkConfig
import pytest


def search(planner, scene, seed, size=(0.20, 0.12, 0.08), **mcts):
    model = box_object(size)
    problem = PlacementProblem(model, top_grasp(model))
    fast = planner.with_config(mcts=MctsConfig(**mcts),
                               ik=IkConfig(time_limit=1.0, max_iterations=60))
    outcome, _ = fast.search(scene, problem, np.random.default_rng(seed),
                             time.perf_counter() + 20.0)
    return outcome


def test_mcts_finds_the_lowest_of_several_platforms(planner):
    heights = (0.30, 0.18, 0.24)
    scene = platform_scene(heights)
    for seed in range(4):
        outcome = search(planner, scene, seed, max_rollouts=600)
        assert outcome.best is not None
        best = outcome.best.evaluation
        assert abs(best.bottom_z - (min(heights) + 0.002)) < 1e-6     # float32 cloud
        assert abs(scene.regions[best.region_index].height - min(heights)) < 1e-6
        assert outcome.stopped == 'bound'


def test_the_same_seed_gives_the_same_placement(planner):
    scene = platform_scene((0.25, 0.12))
    kwargs = {'size': (0.26, 0.16, 0.10), 'max_rollouts': 60, 'stop_at_bound': False}
    first = search(planner, scene, 42, **kwargs)
    second = search(planner, scene, 42, **kwargs)
    other = search(planner, scene, 43, **kwargs)
    assert first.best is not None
    np.testing.assert_array_equal(first.best.evaluation.world_T_object,
                                  second.best.evaluation.world_T_object)
    assert [f.rollout for f in first.feasible] == [f.rollout for f in second.feasible]
    assert not np.array_equal(first.best.evaluation.world_T_object,
                              other.best.evaluation.world_T_object)


def test_relaxation_reward_follows_the_weights():
    config = MctsConfig()
    pose = Pose().matrix()
    assert relaxation_reward(Evaluation(0, 0.0, pose, False), True, config) == 0.0
    partial = Evaluation(0, 0.0, pose, True, np.zeros(7), arm_free=True, object_free=False,
                         stable=True)
    assert relaxation_reward(partial, True, config) == 0.5
    valid = Evaluation(0, 0.0, pose, True, np.zeros(7), True, True, True)
    assert relaxation_reward(valid, False, config) == 0.75
    assert relaxation_reward(valid, True, config) == 1.0


def test_the_default_config_is_haustein_s():
    config = PlannerConfig()
    assert config.mcts.exploration == 0.5
    assert config.tree.yaw_splits == 4
    assert (config.mcts.arm_weight, config.mcts.object_weight,
            config.mcts.stability_weight, config.mcts.objective_weight) == (0.25,) * 4


def test_a_flag_given_as_text_is_refused():
    assert MctsConfig(area_prior=False).area_prior is False
    with pytest.raises(ConfigError, match="area_prior must be true or false, got 'no'"):
        MctsConfig(area_prior='no')


def test_the_first_sweep_step_passes_over_a_barren_low_region(planner):
    # A 6 cm strip at 0.10 m, too narrow to carry the box, beside a platform at 0.25 m. The
    # sweep takes the lowest region first; its first step screens past the strip's chunk to the
    # platform's and checks a survivor there exactly, so one iteration makes an exact check (one
    # chunk a step would spend it on the strip, and the rollout also opens the strip first:
    # every cheap test fails there). With more iterations the platform's placement is found.
    sx, sy = Container().inner_size
    scene = box_scene((SceneBox(-sx / 2 + 0.03, 0.0, (0.06, sy, 0.10)),
                       SceneBox(0.03, 0.0, (sx - 0.06, sy, 0.25))))
    assert sorted(round(float(r.height), 3) for r in scene.regions) == [0.1, 0.25]
    for seed in range(3):
        assert search(planner, scene, seed, max_rollouts=1).exact >= 1
        outcome = search(planner, scene, seed, max_rollouts=50)
        assert outcome.best is not None
        assert abs(scene.regions[outcome.best.evaluation.region_index].height - 0.25) < 1e-6
