# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The seven scenes: objects fit, surfaces are measured, the thesis's outcomes hold in truth."""

from __future__ import annotations

import numpy as np
from placing_common.cell import load_cell
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.errors import SceneBuildError
from placing_eval.sim.objects import carton_box, toolbox
from placing_eval.sim.render import SceneRenderer
from placing_eval.sim.scenes import build_scene, convex_overlap, SCENE_NAMES, SceneAssembler
from placing_eval.sim.truth_builder import compute_ground_truth
import pytest
from scipy.ndimage import binary_closing
from scipy.signal import fftconvolve


CELL = load_cell()
CAMERA = CameraModel(212, 120)
_TRUTHS = {}
_CELL_M = 0.005  # raster cell for the fit test [m]


def truth_of(name):
    """Return the scene's ground truth (cached; rendered at a small resolution)."""
    if name not in _TRUTHS:
        model = build_scene(name, CELL.container, np.random.default_rng(0))
        renderer = SceneRenderer(model, CAMERA, CELL.camera_pose)
        _TRUTHS[name] = compute_ground_truth(model, renderer, CELL, {})
    return _TRUTHS[name]


def _support_rasters(truth, tolerance=0.005):
    """Yield (height, (Ny, Nx) bool) rasters of exposed support at about one height."""
    sx, sy = truth.container.inner_size
    xs = np.arange(-sx / 2 + _CELL_M / 2, sx / 2, _CELL_M)
    ys = np.arange(-sy / 2 + _CELL_M / 2, sy / 2, _CELL_M)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    heights = sorted({round(s.height / tolerance) * tolerance for s in truth.surfaces})
    for height in heights:
        mask = np.zeros(len(grid), dtype=bool)
        for surface in truth.surfaces:
            if abs(surface.height - height) <= tolerance:
                mask |= surface.exposed(grid)
        yield height, binary_closing(mask.reshape(len(ys), len(xs)), np.ones((3, 3)))


def _footprint(size, yaw):
    half = np.array(size) / 2
    r = int(np.ceil(np.linalg.norm(half) / _CELL_M))
    offsets = np.arange(-r, r + 1) * _CELL_M
    gx, gy = np.meshgrid(offsets, offsets)
    c, s = np.cos(yaw), np.sin(yaw)
    u, v = c * gx + s * gy, -s * gx + c * gy
    return (np.abs(u) <= half[0]) & (np.abs(v) <= half[1])


def fits(truth, size, yaws=12):
    """Return the heights at which a box of size (x, y) [m] finds enough flat support."""
    found = []
    for height, raster in _support_rasters(truth):
        for yaw in np.arange(yaws) * np.pi / yaws:
            footprint = _footprint(size, yaw).astype(float)
            r = footprint.shape[0] // 2
            unsupported = np.pad(~raster, r, constant_values=True).astype(float)
            # Count of unsupported cells under the footprint at each centre; 0 means it fits.
            if np.any(fftconvolve(unsupported, footprint, mode='valid') < 0.5):
                found.append(height)
                break
    return found


@pytest.mark.parametrize('name', SCENE_NAMES)
def test_every_scene_builds_and_is_measured(name):
    truth = truth_of(name)
    assert truth.objects[0].name == 'container'
    for surface in truth.surfaces:
        assert surface.area >= 0.0 and 0.0 <= surface.visible_fraction <= 1.0
        if surface.kind == 'solid':
            assert surface.tolerance < 1e-4  # rigid flat faces
    owners = {s.owner for s in truth.surfaces}
    assert 'ball' not in owners and 'car' not in owners  # no flat tops


def fits_on(scene, size, surface):
    """Return whether a box of size fits at the height of the named surface."""
    truth = truth_of(scene)
    height = truth.surface(surface).height
    return any(abs(h - height) <= 0.005 for h in fits(truth, size))


def test_thesis_outcomes_single_surfaces():
    assert fits_on('toolbox', (0.08, 0.19), 'toolbox/top')
    assert fits_on('cans', (0.26, 0.205), 'cans/film')
    assert not fits_on('pet_food', (0.26, 0.205), 'bag/top')
    assert fits_on('pet_food', (0.26, 0.16), 'bag/top')
    assert 0.006 > truth_of('pet_food').surface('bag/top').tolerance > 0.0015  # bumpy
    assert fits_on('water_bottles', (0.26, 0.205), 'bottles_0/film')


def test_thesis_outcomes_in_containers():
    assert fits_on('boxes', (0.40, 0.27), 'lower_0/top')
    assert fits_on('boxes', (0.40, 0.27), 'upper_0/top')
    semi = truth_of('semi_filled')
    assert fits(semi, (0.40, 0.27)) == []  # no placement for the cans package
    assert fits(semi, (0.26, 0.205)) and fits(semi, (0.18, 0.24))
    tall, low = semi.surface('cans_a1/film').height, semi.surface('cans_b0/film').height
    assert tall - low > 0.1  # a box across the two stacks cannot rest level
    assert fits_on('clutter', (0.26, 0.205), 'box/top')


def test_surfaces_under_objects_have_holes():
    truth = truth_of('toolbox')
    floor = truth.surface('container/floor')
    assert floor.area < 0.01  # the box layer covers the floor
    layer = [s for s in truth.surfaces if s.owner.startswith('layer_')]
    assert all(len(s.holes) == 1 for s in layer)  # the toolbox stands on every box
    assert sum(s.area for s in layer) == pytest.approx(
        4 * 0.296 * 0.396 - 0.19 * 0.44, abs=0.003)


def test_assembler_refuses_overlaps_and_misfits():
    scene = SceneAssembler('t', 't', CELL.container)
    scene.add('a', carton_box((0.3, 0.3, 0.2)), -0.1, 0.0)
    with pytest.raises(SceneBuildError, match='overlaps'):
        scene.add('b', carton_box((0.3, 0.3, 0.2)), 0.1, 0.0)
    with pytest.raises(SceneBuildError, match='fit'):
        scene.add('c', carton_box((0.3, 0.3, 0.2)), 0.2, 0.3)
    with pytest.raises(SceneBuildError, match='walls'):
        scene.add('d', toolbox(height=0.3), 0.0, 0.0, on='a')
    with pytest.raises(SceneBuildError, match='unknown scene'):
        build_scene('nothing', CELL.container, np.random.default_rng(0))


def test_convex_overlap():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert convex_overlap(square, square + 0.5)
    assert not convex_overlap(square, square + [1.0, 0.0])  # touching
    assert not convex_overlap(square, square + [1.5, 1.5])
