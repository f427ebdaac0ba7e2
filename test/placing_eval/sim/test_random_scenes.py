# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The randomized scene source: seeded, split, varied, with truth."""

from __future__ import annotations

import numpy as np
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.errors import SceneBuildError
from placing_eval.sim.noise import CALIBRATED
from placing_eval.sim.random_scenes import (CAMERA_HEIGHTS, MUST_NOT_KINDS, random_scene,
                                            render_sequence, SPLIT_SEEDS, SPLIT_SIZE)
from placing_eval.sim.scenes import SCENE_NAMES
import pytest


def test_same_index_gives_the_same_scene_and_splits_differ():
    a, b = random_scene('dev', 3), random_scene('dev', 3)
    assert a.seed == b.seed and a.name == b.name
    assert [o.pose.position.tolist() for o in a.model.objects] == \
        [o.pose.position.tolist() for o in b.model.objects]
    assert random_scene('test', 3).seed != a.seed
    dev = set(range(SPLIT_SEEDS['dev'], SPLIT_SEEDS['dev'] + SPLIT_SIZE))
    test = set(range(SPLIT_SEEDS['test'], SPLIT_SEEDS['test'] + SPLIT_SIZE))
    assert not dev & test and SPLIT_SIZE >= 50
    assert a.name not in SCENE_NAMES


def test_a_split_covers_the_kinds_and_camera_ranges():
    scenes = [random_scene('dev', i) for i in range(SPLIT_SIZE)]
    kinds = {o.kind for s in scenes for o in s.model.objects}
    assert {'carton_box', 'cylinder', 'pet_food_bag'} | set(MUST_NOT_KINDS) <= kinds
    assert {s.kind for s in scenes} == {'container', 'table'}
    heights = [s.camera_pose.position[2] for s in scenes]
    assert 0.5 <= min(heights) and max(heights) <= 1.2
    stacked = [o for s in scenes for o in s.model.objects
               if o.kind == 'carton_box' and o.rests_on != 'container']
    assert stacked
    for scene in scenes:
        tops = [o.z_range()[1] for o in scene.model.objects[1:]]
        assert max(tops, default=0.0) <= scene.camera_pose.position[2] - 0.3 + 1e-9
        must_not = {o.name for o in scene.model.objects if o.kind in MUST_NOT_KINDS}
        assert set(scene.must_not) == must_not


def test_another_camera_height_range_keeps_the_seed_and_the_clearance():
    def poses(scene):
        return [o.pose.position.tolist() for o in scene.model.objects]

    assert CAMERA_HEIGHTS == (0.5, 1.2)
    for index in range(5):
        assert poses(random_scene('dev', index, (0.5, 1.2))) == poses(random_scene('dev', index))
    low = [random_scene('dev', i, (0.4, 0.56)) for i in range(SPLIT_SIZE)]
    heights = [s.camera_pose.position[2] for s in low]
    assert 0.4 <= min(heights) and max(heights) <= 0.56
    for scene in low:
        tops = [o.z_range()[1] for o in scene.model.objects[1:]]
        assert tops and max(tops) <= scene.camera_pose.position[2] - 0.3 + 1e-9
    assert [s.seed for s in low[:3]] == [random_scene('dev', i).seed for i in range(3)]
    for bad in ((0.2, 0.5), (0.6, 0.5), (0.5, 4.0), (0.5,), 'high'):
        with pytest.raises(SceneBuildError, match='camera_heights'):
            random_scene('dev', 0, bad)


def test_render_gives_frames_and_visible_truth():
    scene = random_scene('dev', 1)
    truth, frames = render_sequence(scene, CameraModel(424, 240), CALIBRATED, 2)
    assert len(frames) == 2 and frames[0].valid.mean() > 0.2
    assert not np.array_equal(frames[0].xyz, frames[1].xyz)
    floor = truth.surface('container/floor')
    assert 0.0 < floor.visible_fraction <= 1.0
    tops = [s for s in truth.surfaces if s.owner != 'container']
    assert tops and all(s.tolerance < 0.01 for s in tops if s.kind == 'solid')
    with pytest.raises(Exception):
        random_scene('train', 0)
