# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The compiled perception stages give the results of their numpy reference.

Every stage is fed the reference's output of the stage before, on three consecutive frames
(the temporal filter's history) of each of the seven thesis bags and of randomized dev scenes
(two resolutions, a table cell among them), so that each comparison tests one stage. Labels,
masks, radii and the noise estimate are compared for equality. Floats are equal too, except
camera -> world: numpy multiplies the 3 x 3 rotation with the planes through BLAS (its own
summation order, fused multiply-adds on some machines), the kernel sums the three products in
order, so world coordinates may differ by a few float32 ulps (1e-6 m) and a point within that
of a crop limit may fall on the other side. The obstacle stage (region caps and boxes, with the
frame's noise and without) runs on the regions the pipeline describes from the reference's
HoPE labels.
"""

from __future__ import annotations

from dataclasses import replace
import pathlib

import numpy as np
from placing_eval.perception import numpy_reference as reference
from placing_eval.perception.bench import compare_reference, load_frames
from placing_eval.perception.evaluate import REPO_ROOT, SCENES, truth_cell
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.ground_truth import load
from placing_eval.sim.noise import CALIBRATED
from placing_eval.sim.random_scenes import random_scene, render_sequence, scene_cell
from placing_perception import hope, normals, obstacles, transform
from placing_perception.decimation import decimate_to_planes
from placing_perception.pipeline import PerceptionConfig
from placing_perception.regions import describe_regions, refine_labels
from placing_perception.temporal_filter import TemporalFilter
import pytest

FRAMES = 3
WORLD_ATOL = 1e-6  # [m], see the module docstring
DEV_SCENES = ((0, (848, 480)), (1, (1280, 720)), (2, (640, 360)), (5, (848, 480)))


def _thesis(name: str):
    bag = pathlib.Path(REPO_ROOT) / 'bags' / name
    frames, _ = load_frames(bag, FRAMES)
    return frames, truth_cell(load(bag))


def _dev(index: int, size: tuple):
    scene = random_scene('dev', index)
    _, frames = render_sequence(scene, CameraModel(*size), CALIBRATED, FRAMES, seed=index)
    return [(f.xyz, f.valid) for f in frames], scene_cell(scene)


def _limit_distance(planes, pose, container, volume) -> np.ndarray:
    """Return each pixel's distance [m] to the nearest crop limit (float64 arithmetic)."""
    matrix = pose.matrix()
    points = planes.reshape(3, -1).astype(np.float64)
    world = matrix[:3, :3] @ points + matrix[:3, 3:4]
    half = np.array(container.inner_size) / 2 + volume.margin
    gaps = [np.abs(np.abs(world[0]) - half[0]), np.abs(np.abs(world[1]) - half[1]),
            np.abs(world[2] + volume.floor_tolerance), np.abs(points[2] - volume.min_depth),
            np.abs(points[2] - volume.max_depth)]
    return np.min(gaps, axis=0).reshape(planes.shape[1:])


def _check_world(planes, valid, cell, config):
    want = reference.to_world(planes, valid, cell.camera_pose, cell.container, config.volume)
    got = transform.to_world(planes, valid, cell.camera_pose, cell.container, config.volume)
    differ = want.mask != got.mask
    if differ.any():
        near = _limit_distance(planes, cell.camera_pose, cell.container, config.volume)
        assert near[differ].max() <= WORLD_ATOL
    same = want.mask & got.mask
    np.testing.assert_allclose(got.planes[:, same], want.planes[:, same], rtol=0,
                               atol=WORLD_ATOL)
    np.testing.assert_array_equal(got.depth[same], want.depth[same])
    window = want.window(*reference.bounding_window(want))
    windowed = transform.to_world_window(planes, valid, cell.camera_pose, cell.container,
                                         config.volume)
    if not differ.any():
        np.testing.assert_array_equal(windowed.mask, window.mask)
        np.testing.assert_allclose(windowed.planes, window.planes, rtol=0, atol=WORLD_ATOL)
        np.testing.assert_array_equal(windowed.depth, window.depth)
    return window


def _check_frame(xyz, valid, cell, config, filters):
    want_planes, want_valid = reference.decimate_to_planes(xyz, valid, config.decimation)
    got_planes, got_valid = decimate_to_planes(xyz, valid, config.decimation)
    np.testing.assert_array_equal(got_planes, want_planes)
    np.testing.assert_array_equal(got_valid, want_valid)

    ours, theirs = filters
    want_planes, want_valid = theirs.apply_planes(want_planes, want_valid)
    got_planes, got_valid = ours.apply_planes(got_planes, got_valid)
    np.testing.assert_array_equal(got_valid, want_valid)
    np.testing.assert_array_equal(got_planes, want_planes)

    cloud = _check_world(want_planes, want_valid, cell, config)
    if cloud.count == 0:
        return 0
    noise = reference.estimate_noise(cloud.planes, cloud.depth, cloud.mask)
    assert normals.estimate_noise(cloud.planes, cloud.depth, cloud.mask) == noise

    want = reference.estimate_normals(cloud.planes, cloud.mask, cloud.depth, cloud.viewpoint,
                                      config.normals, noise)
    got = normals.estimate_normals(cloud.planes, cloud.mask, cloud.depth, cloud.viewpoint,
                                   config.normals, noise)
    np.testing.assert_array_equal(got.valid, want.valid)
    np.testing.assert_array_equal(got.radius, want.radius)
    np.testing.assert_array_equal(got.normals, want.normals)

    for gates in (noise, None):
        regions = reference.grow_regions(cloud.planes, want, config.hope, gates, cloud.depth,
                                         cloud.mask)
        grown = hope.grow_regions(cloud.planes, want, config.hope, gates, cloud.depth,
                                  cloud.mask)
        np.testing.assert_array_equal(grown.horizontal, regions.horizontal)
        np.testing.assert_array_equal(grown.labels, regions.labels)
        np.testing.assert_array_equal(grown.sizes, regions.sizes)
    described = _check_obstacles(cloud, want, noise, cell, config)
    return regions.count if described else 0


def _check_obstacles(cloud, field, noise, cell, config) -> int:
    """Check the obstacle stage on the regions described from the reference's HoPE labels."""
    labels = reference.grow_regions(cloud.planes, field, config.hope, noise, cloud.depth,
                                    cloud.mask).labels
    labels = refine_labels(cloud.planes, labels, cloud.depth, noise, config.regions,
                           config.hope.min_points, cloud.mask)
    point_index = (np.cumsum(cloud.mask.ravel()) - 1).reshape(cloud.mask.shape)
    inner = np.asarray(cell.container.inner_size, np.float64) / 2
    found, _ = describe_regions(cloud.planes, labels, point_index, config.regions, noise,
                                cloud.depth, inner)
    capped = (None, 1.0, None)
    if found:
        arguments = (cloud.planes, cloud.mask, found, cloud.depth, noise, config.obstacles)
        capped = reference.region_caps_and_noise(*arguments)
        got = obstacles.region_caps_and_noise(*arguments)
        np.testing.assert_array_equal(got[0], capped[0])
        assert got[1] == capped[1]
        np.testing.assert_array_equal(got[2], capped[2])
    for arguments in ((cell.container, config.obstacles, capped[0], cloud.depth, noise,
                       capped[1], capped[2]), (cell.container, config.obstacles)):
        want = reference.estimate_obstacles(cloud.planes, cloud.mask, *arguments)
        got = obstacles.estimate_obstacles(cloud.planes, cloud.mask, *arguments)
        assert want.merged_count > 0
        assert (got.block_count, got.merged_count) == (want.block_count, want.merged_count)
        np.testing.assert_array_equal(got.centers, want.centers)
        np.testing.assert_array_equal(got.sizes, want.sizes)
    return len(found)


def _check_sequence(frames, cell, config=None):
    config = config if config is not None else PerceptionConfig()
    filters = (TemporalFilter(config.temporal), reference.TemporalFilter(config.temporal))
    return sum(_check_frame(xyz, valid, cell, config, filters) for xyz, valid in frames)


@pytest.mark.parametrize('name', SCENES)
def test_thesis_bags(name):
    frames, cell = _thesis(name)
    assert _check_sequence(frames, cell) > 0


@pytest.mark.parametrize('index, size', DEV_SCENES)
def test_randomized_dev_scenes(index, size):
    frames, cell = _dev(index, size)
    assert _check_sequence(frames, cell) > 0


def test_other_settings():
    """8-connectivity, no hole filling, fixed and wider sparse windows, decimation 2 and more."""
    frames, cell = _thesis('clutter')
    default = PerceptionConfig()
    config = replace(default, decimation=replace(default.decimation, factor=2),
                     temporal=replace(default.temporal, quantize=False, persistence=8),
                     normals=replace(default.normals, fill_holes=False, depth_dependent=False,
                                     sparse_min_points=5, sparse_radius=3, sparse_spread=0.4),
                     hope=replace(default.hope, connectivity=8))
    assert _check_sequence(frames, cell, config) > 0


def test_sparse_normals_on_the_bottle_packs():
    """The plane fits of normals.sparse_min_points on the packs' lace of points."""
    frames, cell = _thesis('water_bottles')
    default = PerceptionConfig()
    config = replace(default, normals=replace(default.normals, sparse_min_points=6))
    assert _check_sequence(frames, cell, config) > 0


def test_components_4():
    """The labelling the region filter uses (placing_perception.regions) numbers as ndimage."""
    rng = np.random.default_rng(7)
    for density in (0.3, 0.6, 0.9):
        points = rng.random((60, 80)) < density
        join_u = points[:, :-1] & points[:, 1:] & (rng.random((60, 79)) < density)
        join_v = points[:-1] & points[1:] & (rng.random((59, 80)) < density)
        want = reference._components_4(points, join_u, join_v)
        got = hope._components_4(points, join_u, join_v)
        assert want.max() > 1
        np.testing.assert_array_equal(got, want)


def test_bench_times_every_kernel_beside_its_reference():
    rows = compare_reference(pathlib.Path(REPO_ROOT) / 'bags', ['boxes'], 2, 1)
    assert set(rows) == {'decimate', 'temporal', 'transform', 'noise', 'normals',
                         'grow_regions', 'obstacles'}
    for row in rows.values():
        assert row['kernel_ms'] > 0 and row['numpy_ms'] > 0
        assert row['ratio'] == pytest.approx(row['numpy_ms'] / row['kernel_ms'])
