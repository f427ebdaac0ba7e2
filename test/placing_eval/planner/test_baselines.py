# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The baselines search with the planner's own checks, handed to it as searchers."""

import numpy as np
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner.baselines import grid_searcher, GridConfig, random_searcher
from placing_eval.planner.synthetic import platform_scene
from placing_planner.object_model import top_grasp
import pytest


@pytest.mark.parametrize('name, searcher', [
    ('random', random_searcher()),
    ('grid', grid_searcher(GridConfig(step=0.08, yaw_steps=4))),
])
def test_baselines_find_placements_with_the_same_checks(planner, name, searcher):
    scene = platform_scene((0.25, 0.12))
    model = planner.catalog['box_26x16']
    request = PlaceRequest(object_name='box_26x16', grasp=top_grasp(model), time_budget=1.5)
    result = planner.with_searcher(searcher).plan(scene, request, np.random.default_rng(5))
    assert result.status is PlaceStatus.SUCCESS, (name, result.reason)
    assert name in result.reason
    assert abs(result.candidates[0].objective + 0.122) < 1e-6


def test_the_runtime_planner_keeps_the_tree_search(planner):
    assert planner.searcher is None
    assert planner.with_searcher(random_searcher()).searcher is not None
    assert planner.searcher is None
