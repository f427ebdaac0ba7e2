# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The obstacle stage's compiled shortcuts give its numpy reference's caps and boxes exactly."""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np
from placing_eval.perception.bench import load_frames
from placing_eval.perception.evaluate import REPO_ROOT, SCENES, truth_cell
from placing_eval.sim.ground_truth import load
from placing_perception import obstacles, pipeline
from placing_perception.obstacles.boxes import _merge_runs, _runs_to_boxes
from placing_perception.obstacles.caps import region_caps_and_noise_numpy
from placing_perception.obstacles.cells import _median_reach
from placing_perception.obstacles.reference import estimate_obstacles_numpy
from placing_perception.pipeline import PerceptionPipeline
import pytest


def _stage_inputs(name: str, monkeypatch) -> tuple:
    """Return the obstacle stage's arguments on the first frame of a committed bag."""
    seen = {}

    def caps(*args, **kwargs):
        seen['caps'] = args
        return obstacles.region_caps_and_noise(*args, **kwargs)

    def boxes(*args, **kwargs):
        seen['boxes'] = args
        return obstacles.estimate_obstacles(*args, **kwargs)

    monkeypatch.setattr(pipeline, 'region_caps_and_noise', caps)
    monkeypatch.setattr(pipeline, 'estimate_obstacles', boxes)
    bag = pathlib.Path(REPO_ROOT) / 'bags' / name
    frames, _ = load_frames(bag, 1)
    PerceptionPipeline(cell=truth_cell(load(bag))).process(*frames[0])
    monkeypatch.undo()
    return seen['caps'], seen['boxes']


_VARIANTS = [{}, {'observed_share': 0.25}, {'face_sigmas': 0.0}, {'own_points': False},
             {'absorb_pixels': 2, 'shadow_margin': 0.03}, {'ray_slack': False}]


@pytest.mark.parametrize('name', SCENES)
def test_obstacle_stage_equals_numpy_on_thesis_bags(name, monkeypatch):
    """Caps, noise ratio, plane levels and every box, bit for bit, on real frames."""
    (planes, mask, found, depth, noise, config), arguments = _stage_inputs(name, monkeypatch)
    container, viewpoint = arguments[2], arguments[9]
    assert found and noise is not None
    for change in _VARIANTS:
        varied = dataclasses.replace(config, **change)
        cap, ratio, plane = obstacles.region_caps_and_noise(planes, mask, found, depth, noise,
                                                            varied)
        want = region_caps_and_noise_numpy(planes, mask, found, depth, noise, varied)
        np.testing.assert_array_equal(cap, want[0])
        assert ratio == want[1]
        np.testing.assert_array_equal(plane, want[2])
        assert np.isfinite(cap).sum() > mask.sum() / 4
        got = obstacles.estimate_obstacles(planes, mask, container, varied, cap, depth, noise,
                                           ratio, plane, viewpoint)
        reference = estimate_obstacles_numpy(planes, mask, container, varied, cap,
                                             depth, noise, ratio, plane, viewpoint)
        assert got.merged_count == reference.merged_count > 0
        assert got.block_count == reference.block_count
        np.testing.assert_array_equal(got.centers, reference.centers)
        np.testing.assert_array_equal(got.sizes, reference.sizes)


def test_median_reach_equals_numpy_median():
    rng = np.random.default_rng(46)
    constants = np.zeros(17, np.float32)
    constants[7], constants[15] = 1e-5, 0.01
    for trial in range(60):
        shape = tuple(rng.integers(1, 70, 2))
        mask = rng.random(shape) < rng.uniform(0.05, 1.0)
        depth = [rng.uniform(0.3, 1.5, shape), rng.choice([0.5, 0.7], shape),
                 rng.uniform(0.3, 1e4, shape), rng.normal(0.5, 1.0, shape)][trial % 4]
        depth = depth.astype(np.float32)
        constants[13] = rng.uniform(0.001, 0.01)
        reach = constants[13] * depth[mask] + constants[7]
        want = np.median(reach) if reach.size else constants[15]
        assert _median_reach(mask, depth, constants) == np.float32(want)


def test_merged_runs_equal_numpy_runs():
    rng = np.random.default_rng(47)
    for trial in range(200):
        shape = tuple(rng.integers(1, 40, 2))
        levels = rng.integers(0, rng.integers(1, 6), shape).astype(np.int32)
        if trial % 2:  # blocks of equal levels: runs stack over rows
            small = levels[:max(1, shape[0] // 4), :max(1, shape[1] // 4)]
            levels = np.repeat(np.repeat(small, 4, axis=0), 4, axis=1)
        for got, want in zip(_merge_runs(levels), _runs_to_boxes(levels)):
            np.testing.assert_array_equal(got, want)
    block = np.zeros((8, 9), np.int32)
    block[2:6, 1:4] = 3
    assert len(_merge_runs(block)[0]) == 1
