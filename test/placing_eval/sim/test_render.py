# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Ray casting and the sensor effects: stereo shadow, dropouts, transparent film."""

from __future__ import annotations

import numpy as np
from placing_common.cell import load_cell
from placing_common.geometry import Pose
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.materials import material_index
from placing_eval.sim.model import SceneObject
from placing_eval.sim.objects import carton_box
from placing_eval.sim.render import D435Simulator, SceneRenderer
from placing_eval.sim.scenes import build_scene
import pytest


CAMERA = CameraModel()


def test_stereo_shadow_is_left_of_a_near_box(floor_scene, down_pose):
    # Floor 1.0 m away, a box top 0.7 m away: band B f (1/0.7 - 1/1.0) = 9.6 px wide.
    box = SceneObject('box', 'carton_box', Pose([0.0, 0.0, -1.0]),
                      carton_box((0.2, 0.2, 0.3)).parts)
    renderer = SceneRenderer(floor_scene(1.0, extra=[box]), CAMERA, down_pose)
    hits = renderer.hits
    row = CAMERA.height // 2
    on_box = np.flatnonzero(np.abs(hits.depth[0, row] - 0.7) < 1e-6)
    left, right = on_box.min(), on_box.max()
    shadow = np.flatnonzero(hits.shadow[0, row])
    expected = 0.05 * CAMERA.fx * (1 / 0.7 - 1 / 1.0)
    assert shadow.size == pytest.approx(expected, abs=1.5)
    assert shadow.max() < left and shadow.min() >= left - expected - 2
    assert not hits.shadow[0, row, right:].any()
    frame = D435Simulator(renderer, np.random.default_rng(0)).next_frame()
    assert not frame.valid[row, shadow].any()


def test_point_cloud_is_in_the_optical_frame(floor_scene, down_pose):
    # Camera at the world origin looking down: optical x = world y, optical y = world x.
    box = SceneObject('box', 'carton_box', Pose([0.15, 0.3, -1.0]),
                      carton_box((0.1, 0.1, 0.3)).parts)
    renderer = SceneRenderer(floor_scene(1.0, extra=[box]), CAMERA, down_pose)
    near = np.abs(renderer.hits.depth[0] - 0.7) < 1e-6
    rows, cols = np.nonzero(near)
    x = (cols.mean() - CAMERA.cx) / CAMERA.fx * 0.7
    y = (rows.mean() - CAMERA.cy) / CAMERA.fy * 0.7
    assert x == pytest.approx(0.3, abs=0.005) and y == pytest.approx(0.15, abs=0.005)


def test_transparent_bottles_lose_most_depth():
    cell = load_cell()
    camera = CameraModel(424, 240)
    model = build_scene('water_bottles', cell.container, np.random.default_rng(0))
    renderer = SceneRenderer(model, camera, cell.camera_pose)
    frame = D435Simulator(renderer, np.random.default_rng(1)).next_frame()
    index = material_index()
    first = renderer.hits.material[0]
    film = np.isin(first, [index['bottle_film'], index['pet']])
    cardboard = first == index['cardboard']
    assert film.mean() > 0.1 and cardboard.mean() > 0.1
    assert frame.valid[film].mean() < 0.5
    assert frame.valid[cardboard].mean() > 0.9
    # The opaque caps show through the film about half of the time, the bottles rarely.
    caps = film & (renderer.hits.material[1] == index['cap'])
    bottles = film & (renderer.hits.material[1] == index['pet'])
    assert caps.sum() > 100 and bottles.sum() > 1000
    assert 0.3 < frame.valid[caps].mean() < 0.8
    assert frame.valid[bottles].mean() < 0.3


def test_dark_tyres_lose_more_depth_than_the_car_body():
    cell = load_cell()
    model = build_scene('clutter', cell.container, np.random.default_rng(0))
    renderer = SceneRenderer(model, CameraModel(), cell.camera_pose)
    simulator = D435Simulator(renderer, np.random.default_rng(2))
    index = material_index()
    first = renderer.hits.material[0]
    valid = np.mean([simulator.next_frame().valid for _ in range(3)], axis=0)
    assert valid[first == index['tyre']].mean() < 0.7
    assert valid[first == index['cardboard']].mean() > 0.9
