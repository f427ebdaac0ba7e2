# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The planner's compiled kernels are all compiled when the planner is built, none later."""

import time

import numba
import numpy as np
from placing_eval.planner.synthetic import four_box_scene, two_box_scene
from placing_planner import collision, placement, search_tree, support, support_batch, surface
from placing_planner.object_model import top_grasp
from placing_planner.placement import PlacementProblem


def _signatures() -> dict:
    found = {}
    for module in (collision, placement, search_tree, support, support_batch, surface):
        for name, value in vars(module).items():
            if isinstance(value, numba.core.registry.CPUDispatcher):
                found[f'{module.__name__}.{name}'] = len(value.signatures)
    return found


def test_a_search_compiles_no_kernel_the_planner_did_not_load(planner):
    loaded = _signatures()
    assert sum(count >= 1 for count in loaded.values()) >= 8, loaded
    for scene, name in ((two_box_scene(), 'box_26x20'), (four_box_scene(), 'small_box')):
        model = planner.catalog[name]
        problem = PlacementProblem(model, top_grasp(model), planner.config.placement)
        outcome, _ = planner.search(scene, problem, np.random.default_rng(0),
                                    time.perf_counter() + 0.3)
        assert outcome.first is not None
    assert _signatures() == loaded
