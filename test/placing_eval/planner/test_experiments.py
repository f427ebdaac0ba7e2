# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The chapter-4 experiment table against the catalog, the bags and their ground truth."""

import math
import subprocess
import sys

import numpy as np
from placing_eval.planner import experiments as ex
from placing_perception.pipeline import PerceptionConfig
from placing_planner.catalog import load_catalog
from placing_planner.planner import PlannerConfig
import pytest


@pytest.fixture(scope='module')
def truths():
    return {scene: ex.load_truth(scene) for scene in {e.scene for e in ex.EXPERIMENTS}}


def test_table_names_catalog_objects_and_committed_bags():
    catalog = load_catalog()
    names = [e.name for e in ex.EXPERIMENTS]
    assert len(set(names)) == len(names)
    for entry in ex.EXPERIMENTS:
        assert entry.object_name in catalog, entry.name
        bag = ex.bag_path(entry.scene)
        assert (bag / 'metadata.yaml').is_file() and list(bag.glob('*.mcap')), bag
        assert ex.experiment(entry.name) is entry
    # The five thesis objects all appear.
    assert {e.object_name for e in ex.EXPERIMENTS} == set(catalog)
    with pytest.raises(KeyError):
        ex.experiment('toolbox/piano')
    with pytest.raises(ValueError):
        ex.Experiment('4.1.1', 'toolbox', 'small_box', 'maybe')


def test_thesis_outcomes_are_recorded():
    expected = {e.name: e.expected for e in ex.EXPERIMENTS}
    assert expected['pet_food/box_26x20'] == ex.NONE
    assert expected['semi_filled/can_package'] == ex.NONE
    for name in ('toolbox/small_box', 'cans/box_26x20', 'pet_food/box_26x16',
                 'water_bottles/box_26x20', 'boxes/water_bottles', 'boxes/box_26x20',
                 'boxes/can_package', 'semi_filled/water_bottles', 'semi_filled/box_26x20'):
        assert expected[name] == ex.FOUND, name
    single = {e.scene for e in ex.EXPERIMENTS if e.single_surface}
    assert single == {'toolbox', 'cans', 'pet_food', 'water_bottles'}
    assert all(e.section.startswith('4.1') == e.single_surface for e in ex.EXPERIMENTS)


def test_min_height_keeps_the_supporting_object_and_drops_the_layer(truths):
    for entry in ex.EXPERIMENTS:
        truth = truths[entry.scene]
        limit = ex.min_height(entry, truth)
        if not entry.single_surface:
            assert limit == -math.inf
            continue
        layer = {o.name for o in truth.objects if o.rests_on == 'container'}
        assert abs(limit - (ex.layer_top(truth) + ex.LAYER_CLEARANCE)) < 1e-12
        for surface in truth.surfaces:
            if surface.owner in layer or surface.owner == 'container':
                assert surface.height < limit, surface.name
            else:
                assert surface.height > limit, surface.name
        config = ex.perception_config(entry, PerceptionConfig(), truth)
        assert config.regions.min_height == limit
        assert config.hope == PerceptionConfig().hope


def test_importing_the_table_needs_neither_ros_nor_robot_nor_physics():
    # Its imports sit at the top of the module (the perception and the bag reader come with
    # it); the ROS graph, the robot model and the physics engine do not.
    code = ('import sys, placing_eval.planner.experiments as e; '
            'print(len(e.EXPERIMENTS), sorted(m for m in ("mujoco", "pinocchio", "rclpy", '
            '"ompl", "fcl") if m in sys.modules))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60, check=True).stdout.split()
    assert out == [str(len(ex.EXPERIMENTS)), '[]']


def test_footprints_and_stacks(truths):
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert abs(ex.polygon_overlap(square, square + [0.5, 0.0]) - 0.5) < 1e-12
    assert ex.polygon_overlap(square, square + [2.0, 0.0]) == 0.0
    assert abs(ex.polygon_overlap(square[::-1], square + [0.5, 0.5]) - 0.25) < 1e-12
    pose = np.eye(4)
    pose[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    pose[:3, 3] = [0.1, 0.2, 0.3]
    corners = ex.box_footprint([0.26, 0.16, 0.1], pose)
    assert np.allclose(np.ptp(corners, axis=0), [0.16, 0.26])
    stacks = ex.stack_footprints(truths['semi_filled'])
    assert sorted(stacks) == ['cans_a0', 'cans_b0']
    # Between the two stacks (they meet near y = -0.2): a footprint across both.
    low = min(h[:, 1].max() for h in stacks.values())
    high = max(h[:, 1].min() for h in stacks.values())
    across = np.eye(4)
    across[:3, 3] = [-0.166, (low + high) / 2, 0.3]
    assert ex.spans_stacks(ex.box_footprint([0.26, 0.205, 0.12], across), stacks)
    on_box = np.eye(4)
    on_box[:3, 3] = [0.17, -0.215, 0.34]
    assert not ex.spans_stacks(ex.box_footprint([0.26, 0.205, 0.12], on_box), stacks)


def test_proposed_changes_apply_to_both_configs():
    perception = ex.proposed_perception()
    planner = ex.proposed_planner(PlannerConfig())
    for key, value in ex.PROPOSED.items():
        owner, section, name = key.split('.')
        config = perception if owner == 'perception' else planner
        assert getattr(getattr(config, section), name) == pytest.approx(value)
    assert perception.hope == PerceptionConfig().hope
    assert planner.mcts == PlannerConfig().mcts
