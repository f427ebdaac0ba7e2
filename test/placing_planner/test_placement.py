# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Staged placement checks: the cheap tests refuse only what the exact checks refuse."""

import math

import numpy as np
from placing_eval.planner.synthetic import four_box_scene, two_box_scene
from placing_planner.object_model import top_grasp
from placing_planner.objective import make_objective
from placing_planner.placement import PlacementEvaluator, PlacementProblem
import pytest


def test_batched_geometry_matches_the_single_pose(planner):
    rng = np.random.default_rng(0)
    for name in ('can_package', 'small_box', 'water_bottles'):
        model = planner.catalog[name]
        problem = PlacementProblem(model, top_grasp(model))
        x, y, yaw = rng.uniform(-0.3, 0.3, 6), rng.uniform(-0.3, 0.3, 6), rng.uniform(-3, 3, 6)
        faces, tools = problem.batch_geometry(x, y, 0.12, yaw)
        for i in range(6):
            pose = problem.object_pose(x[i], y[i], 0.12, yaw[i])
            np.testing.assert_allclose(faces[i], problem.footprint(pose), atol=1e-12)
            np.testing.assert_allclose(tools[i], problem.tool_pose(pose)[:3, 3], atol=1e-12)


@pytest.mark.parametrize('scene_maker, name', [(two_box_scene, 'box_26x20'),
                                               (four_box_scene, 'can_package'),
                                               (four_box_scene, 'small_box')])
def test_the_cheap_tests_never_refuse_a_feasible_placement(planner, scene_maker, name):
    scene = scene_maker()
    data = planner.scene_data(scene)
    model = planner.catalog[name]
    problem = PlacementProblem(model, top_grasp(model), planner.config.placement)
    objective = make_objective(planner.config.objective, data.world.obstacle_centers,
                               data.world.obstacle_sizes, planner.cell.container)
    evaluator = PlacementEvaluator(planner.robot, data.world, data.support, problem, objective,
                                   scene.regions, planner.config.ik)
    rng = np.random.default_rng(3)
    refused = feasible = 0
    for region_index, region in enumerate(scene.regions):
        ids = np.asarray(region.point_indices)
        if not len(ids):
            continue
        picks = scene.support_points[rng.choice(ids, 120)].astype(float)
        x = picks[:, 0] + rng.uniform(-0.02, 0.02, len(picks))
        y = picks[:, 1] + rng.uniform(-0.02, 0.02, len(picks))
        yaw = rng.uniform(-math.pi, math.pi, len(picks))
        codes = evaluator.screen(region_index, x, y, yaw)
        for i in range(len(picks)):
            exact = evaluator.evaluate(region_index, x[i], y[i], yaw[i], rng, screen=False)
            feasible += exact.feasible
            if codes[i]:
                refused += 1
                what = evaluator.SCREEN_REASONS[codes[i] - 1]
                assert not exact.feasible, (what, x[i], y[i], yaw[i])
                if what == 'no support':
                    assert not exact.stable, exact.reason
                elif what == 'obstacle':
                    assert not exact.object_free or not exact.reachable, exact.reason
                else:
                    assert not exact.reachable, exact.reason
    assert refused > 0
