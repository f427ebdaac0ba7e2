# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The least overhang of a box over every pose on a truth scene."""

import math

import numpy as np
from placing_common.geometry import Pose
from placing_eval.planner import bound_cache
from placing_eval.planner.overhang_bound import least_overhang
from placing_eval.planner.physics import DropTester, summary, truth_shapes
from placing_eval.sim.meshes import box_mesh
from placing_eval.sim.model import Part, SceneObject
import pytest

pytest.importorskip('mujoco')

TOP = 0.20  # [m] the tables' tops
SIZE = np.array([0.30, 0.10, 0.06])


def tables(*centres_and_sizes) -> DropTester:
    """Return a drop tester over boxes (x, y, sx, sy) with their tops at TOP."""
    objects = []
    for index, (x, y, sx, sy) in enumerate(centres_and_sizes):
        size = (sx, sy, TOP)
        vertices, triangles = box_mesh(size)
        part = Part('box', 'cardboard', vertices, triangles,
                    {'type': 'box', 'center': [0.0, 0.0, TOP / 2], 'size': list(size)})
        objects.append(SceneObject(f'table_{index}', 'carton_box', Pose.from_xyz_yaw(
            [x, y, 0.0], 0.0), (part,), 'container'))
    return DropTester(truth_shapes(objects), SIZE, 0.5)


def test_a_box_that_fits_on_a_table_has_no_overhang():
    bound = least_overhang(tables((0.0, 0.0, 0.4, 0.3)), SIZE, (-0.1, -0.1), (0.1, 0.1),
                           0.1, cell=0.005, yaw_step=math.radians(15))
    assert bound.overhang == 0.0 and bound.lower_bound == 0.0
    assert abs(bound.level - TOP) < 0.002


def test_a_box_too_long_for_either_table_bridges_the_gap_with_half_of_it_unsupported():
    # Two 0.2 x 0.2 m tables 4 cm apart: on one the 0.3 m box overhangs at least 5 cm; across
    # the gap the middle of each long edge lies 2 cm from the nearest support.
    tester = tables((-0.12, 0.0, 0.2, 0.2), (0.12, 0.0, 0.2, 0.2))
    bound = least_overhang(tester, SIZE, (-0.15, -0.1), (0.15, 0.1), 0.1, cell=0.004,
                           yaw_step=math.radians(3))
    reported = 0.02 - tester.config.overhang_step / 2  # support_of's convention
    assert abs(bound.overhang - reported) <= 0.004 + 1e-9, bound
    # along x across the gap, neither end more than 2 cm past its table
    assert abs(bound.pose[0]) <= 0.09 and min(bound.pose[2], math.pi - bound.pose[2]) < 0.2
    assert 0.0 < bound.lower_bound < bound.overhang
    # The drop test's own measure at that pose agrees.
    x, y, yaw = bound.pose
    measure = tester.support_of(Pose.from_xyz_yaw([x, y, TOP + SIZE[2] / 2], yaw).matrix(),
                                SIZE)
    assert abs(measure.max_overhang - bound.overhang) <= 0.006


def test_a_stored_bound_is_found_only_for_the_same_model_and_steps(tmp_path, monkeypatch):
    monkeypatch.setattr(bound_cache, 'CACHE_DIR', tmp_path)
    key = ('scene/object', '<mujoco model="a"/>', SIZE, 0.1, 0.002, 0.01)
    assert bound_cache.read(*key) is None
    path = bound_cache.write(*key, {'lower_bound_mm': 16.8})
    assert path.parent == tmp_path and path.name.startswith('scene__object_')
    assert bound_cache.read(*key) == {'lower_bound_mm': 16.8}
    assert bound_cache.read('scene/object', '<mujoco model="b"/>', *key[2:]) is None
    assert bound_cache.read(*key[:5], 0.02) is None


def _pair(runs: int, best_ok: int, bound) -> dict:
    return {'expected': 'found', 'runs': runs, 'found': best_ok, 'best_ok': best_ok,
            'spans_stacks': 0, 'best_z': [], 'overhang_bound': bound}


def test_the_runs_of_pairs_the_truth_allows_within_the_overhang_target_are_counted_apart():
    within, beyond = {'lower_bound_mm': 14.9}, {'lower_bound_mm': 15.3}
    out = {'pairs': {'a/x': _pair(3, 3, within), 'b/y': _pair(3, 0, beyond)},
           'placements': [], 'support_radius': 0.015}
    figures = summary(out)
    assert (figures['solved'], figures['solvable']) == (3, 6)
    assert (figures['solved_within_overhang'], figures['solvable_within_overhang']) == (3, 3)
    # one bound unknown: no such count
    out['pairs']['b/y']['overhang_bound'] = None
    assert summary(out)['solvable_within_overhang'] is None
