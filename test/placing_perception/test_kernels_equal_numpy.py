# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The whole pipeline with its compiled kernels equals the one with their numpy twins."""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np
from placing_eval.perception.bench import load_frames
from placing_eval.perception.evaluate import REPO_ROOT, SCENES, truth_cell
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.ground_truth import load
from placing_eval.sim.noise import calibrated_config
from placing_eval.sim.random_scenes import random_scene, render_sequence, scene_cell
from placing_perception.obstacles import switch as obstacle_switch
from placing_perception.pipeline import PerceptionPipeline
from placing_perception.regions import switch as region_switch
import pytest


def _scene_result(index: int, numpy_only: bool, monkeypatch):
    monkeypatch.setattr(region_switch, 'NUMPY_ONLY', numpy_only)
    monkeypatch.setattr(obstacle_switch, 'NUMPY_ONLY', numpy_only)
    scene = random_scene('test', index)
    _, frames = render_sequence(scene, CameraModel(848, 480), calibrated_config(1.0), 2)
    pipeline = PerceptionPipeline(cell=scene_cell(scene))
    for frame in frames:
        result = pipeline.process(frame.xyz, frame.valid)
    return result


@pytest.mark.parametrize('index', [0, 1, 2])
def test_pipeline_with_kernels_equals_numpy_on_test_scenes(index, monkeypatch):
    compiled = _scene_result(index, False, monkeypatch)
    reference = _scene_result(index, True, monkeypatch)
    assert len(compiled.scene.regions) == len(reference.scene.regions) > 0
    for a, b in zip(compiled.scene.regions, reference.scene.regions):
        np.testing.assert_array_equal(a.point_indices, b.point_indices)
        assert a.height == pytest.approx(b.height, abs=1e-9)
    order_a = np.lexsort(compiled.scene.obstacle_centers.T)
    order_b = np.lexsort(reference.scene.obstacle_centers.T)
    np.testing.assert_allclose(compiled.scene.obstacle_centers[order_a],
                               reference.scene.obstacle_centers[order_b], atol=1e-9)
    np.testing.assert_allclose(compiled.scene.obstacle_sizes[order_a],
                               reference.scene.obstacle_sizes[order_b], atol=1e-9)


def _thesis_results(name: str, numpy_only: bool, monkeypatch) -> list:
    monkeypatch.setattr(region_switch, 'NUMPY_ONLY', numpy_only)
    monkeypatch.setattr(obstacle_switch, 'NUMPY_ONLY', numpy_only)
    bag = pathlib.Path(REPO_ROOT) / 'bags' / name
    frames, _ = load_frames(bag, 3)
    pipeline = PerceptionPipeline(cell=truth_cell(load(bag)))
    return [pipeline.process(xyz, valid) for xyz, valid in frames]


@pytest.mark.parametrize('name', SCENES)
def test_pipeline_scenes_equal_numpy_on_thesis_bags(name, monkeypatch):
    """Every field of the scenes is equal; the candidates' bending to rounding (its sums)."""
    compiled = _thesis_results(name, False, monkeypatch)
    reference = _thesis_results(name, True, monkeypatch)
    assert sum(len(result.scene.regions) for result in reference) > 0
    for got, want in zip(compiled, reference):
        np.testing.assert_array_equal(got.scene.obstacle_centers, want.scene.obstacle_centers)
        np.testing.assert_array_equal(got.scene.obstacle_sizes, want.scene.obstacle_sizes)
        np.testing.assert_array_equal(got.scene.support_points, want.scene.support_points)
        assert len(got.scene.regions) == len(want.scene.regions)
        for a, b in zip(got.scene.regions, want.scene.regions):
            for item in dataclasses.fields(a):
                np.testing.assert_array_equal(getattr(a, item.name), getattr(b, item.name))
        assert len(got.candidates) == len(want.candidates)
        for a, b in zip(got.candidates, want.candidates):
            assert (a.label, a.points, a.tilt, a.curvature, a.accepted, a.reason) == \
                (b.label, b.points, b.tilt, b.curvature, b.accepted, b.reason)
            np.testing.assert_allclose([a.bend, a.bend_error], [b.bend, b.bend_error],
                                       rtol=1e-9)
