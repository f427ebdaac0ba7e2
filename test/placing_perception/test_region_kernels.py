# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The compiled kernels of the region refinement and the obstacle map equal their numpy code."""

import dataclasses
import pathlib

import numpy as np
from placing_common.cell import Container
from placing_eval.perception.bench import load_frames
from placing_eval.perception.evaluate import REPO_ROOT, SCENES, truth_cell
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.ground_truth import load
from placing_eval.sim.noise import calibrated_config
from placing_eval.sim.random_scenes import random_scene, render_sequence, scene_cell
from placing_perception import obstacles
from placing_perception.normals import NoiseEstimate
from placing_perception.obstacles import switch as obstacle_switch
from placing_perception.obstacles.caps import (_absorb_near, _absorb_numpy, _owned_residuals,
                                               _plane_fits, _window_offsets,
                                               owned_residuals_numpy, plane_fits_numpy,
                                               plane_heights_numpy)
from placing_perception.obstacles.caps import _window_means as cap_window_means
from placing_perception.obstacles.reference import estimate_obstacles_numpy
from placing_perception.pipeline import PerceptionPipeline
from placing_perception.regions import switch as region_switch
from placing_perception.regions.config import RegionFilterConfig
from placing_perception.regions.describe import _convex_hull, _polygon_area
from placing_perception.regions.labels import (_boundary, _drop_small, _label_planes,
                                               _near_pair_gaps, _near_pairs, _near_pairs_within,
                                               _PAIR_TABLE, _relabel, _sort_by_label,
                                               _sum_by_label, drop_small_numpy,
                                               label_planes_numpy, near_pairs_numpy, relabel_numpy)
from placing_perception.regions.merge import (_band_counts, _band_sides, _held_shares,
                                              _plane_offset_medians, band_counts_numpy,
                                              band_sides_numpy, held_shares_numpy,
                                              plane_offset_medians_numpy)
from placing_perception.regions.shape import _bending_sums, bending_sums_numpy
from placing_perception.regions.trim import (_group_median_deviation, _level_seed,
                                             _median_by_owner, _trim_cut, _trim_members,
                                             _window_means, group_median_deviation_numpy,
                                             group_median_numpy, trim_cut_numpy,
                                             trim_members_numpy, window_means_numpy)
import pytest
from scipy.ndimage import uniform_filter
from scipy.spatial import ConvexHull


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


def test_group_median_kernel_equals_numpy():
    rng = np.random.default_rng(4)
    values = rng.normal(size=5000)
    owner = rng.integers(0, 37, size=5000)
    np.testing.assert_allclose(_median_by_owner(values, owner, 40),
                               group_median_numpy(values, owner, 40))


def test_near_pairs_kernel_equals_numpy():
    rng = np.random.default_rng(5)
    labels = rng.integers(0, 6, size=(40, 50)).astype(np.int32)
    labels[rng.random(labels.shape) < 0.5] = 0
    for gap in (1, 3):
        np.testing.assert_array_equal(_near_pairs(labels, gap),
                                      near_pairs_numpy(labels, gap))


def test_absorb_kernel_joins_as_numpy():
    rng = np.random.default_rng(7)
    planes, labels = _random_planes_and_labels(7, 5)
    labels[rng.random(labels.shape) < 0.6] = 0
    mask = rng.random(labels.shape) < 0.9
    labels[~mask] = 0
    x, y, z = (planes[i].ravel() for i in range(3))
    owner = labels.ravel().astype(np.int64)
    coefs = plane_fits_numpy(owner, x, y, z, 5)
    config = obstacles.ObstacleConfig(absorb_sigmas=0.8)
    reference = owner.copy()
    spread = _absorb_numpy(reference, mask, x, y, z, coefs, config)
    compiled = owner.copy()
    _absorb_near(compiled, mask, x, y, z, coefs, spread, _window_offsets(2),
                 config.absorb_sigmas)
    assert 0 < np.count_nonzero(reference != owner) < np.count_nonzero((owner == 0) & mask.ravel())
    np.testing.assert_array_equal(compiled, reference)


@pytest.mark.parametrize('size', [1, 3, 5, 6])
def test_window_means_kernel_equals_uniform_filter(size):
    planes, labels = _random_planes_and_labels(16, 4)
    labels[:, 30:] = 0
    x, y, z = (planes[i].ravel() for i in range(3))
    owner = labels.ravel().astype(np.int64)
    coefs = plane_fits_numpy(owner, x, y, z, 4)
    plane, residual = plane_heights_numpy(owner, x, y, z, coefs)
    total = uniform_filter(residual.reshape(labels.shape), size, mode='constant').ravel()
    count = uniform_filter((owner > 0).astype(np.float64).reshape(labels.shape), size,
                           mode='constant').ravel()
    pixel, heights, local, window = cap_window_means(owner.reshape(labels.shape), x, y, z,
                                                     coefs, size)
    np.testing.assert_array_equal(pixel, np.flatnonzero(owner))
    np.testing.assert_array_equal(heights, plane[pixel])
    np.testing.assert_array_equal(window, count[pixel])
    np.testing.assert_array_equal(local, total[pixel] / np.maximum(count[pixel], 1e-12))


def _random_planes_and_labels(seed: int, count: int):
    rng = np.random.default_rng(seed)
    planes = (rng.normal(size=(3, 60, 80)) * 0.05 + np.array([0.3, -0.2, 0.8])[:, None, None])
    labels = rng.integers(0, count + 1, size=(60, 80)).astype(np.int32)
    labels[labels == count] = 0  # the last label has no pixel
    return planes.astype(np.float32), labels


def test_label_planes_kernel_equals_numpy():
    planes, labels = _random_planes_and_labels(9, 12)
    compiled = _label_planes(planes, labels, 12)
    reference = label_planes_numpy(planes, labels, 12)
    np.testing.assert_array_equal(compiled[0], reference[0])
    for a, b in zip(compiled[1:], reference[1:]):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_plane_offset_medians_kernel_equals_numpy():
    planes, labels = _random_planes_and_labels(17, 12)
    coords = planes.reshape(3, -1)
    flat = labels.ravel().astype(np.int64)
    _, mean, normal = _label_planes(planes, labels, 12)
    slope_x, slope_y = -normal[:, 0] / normal[:, 2], -normal[:, 1] / normal[:, 2]
    compiled = _plane_offset_medians(flat, coords, mean, slope_x, slope_y, 12)
    reference = plane_offset_medians_numpy(flat, coords, mean, slope_x, slope_y, 12)
    assert compiled[-1] == 0.0 and compiled[:-1].min() > 0
    np.testing.assert_array_equal(compiled, reference)


def test_trim_kernels_equal_numpy():
    planes, labels = _random_planes_and_labels(18, 10)
    rng = np.random.default_rng(18)
    depth = rng.uniform(0.5, 1.5, labels.size).astype(np.float32)
    coords = planes.reshape(3, -1)
    diff, root = np.float32(0.004), np.float32(np.sqrt(2.0))
    compiled = _trim_members(labels.ravel(), depth, coords, diff, root)
    reference = trim_members_numpy(labels.ravel(), depth, coords, diff, root)
    for a, b in zip(compiled, reference):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
    members, owner, sigma, _ = reference
    seed = rng.random(len(members)) < 0.7
    _, mean, normal = _label_planes(planes, labels, 10)
    arguments = (members, owner, seed, coords, normal, mean, sigma, 10, 0.004, 3.0, labels.size)
    compiled = _trim_cut(*arguments)
    reference = trim_cut_numpy(*arguments)
    assert 0 < reference[2].sum() < len(members)
    for a, b in zip(compiled, reference):
        np.testing.assert_array_equal(a, b)


def test_sort_by_label_kernel_equals_stable_argsort(monkeypatch):
    rng = np.random.default_rng(19)
    labels = rng.integers(0, 14, size=3000)  # 0 and 13 lie outside 1..12
    labels[labels == 5] = 4  # a label without positions
    positions = rng.permutation(10 * len(labels))[:len(labels)]
    compiled = _sort_by_label(positions, labels, 12)
    monkeypatch.setattr(region_switch, 'NUMPY_ONLY', True)
    reference = _sort_by_label(positions, labels, 12)
    for a, b in zip(compiled, reference):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)


def test_boundary_kernel_equals_numpy(monkeypatch):
    _, labels = _random_planes_and_labels(20, 4)
    labels[10:30, 20:50] = 2  # a region with an inside
    compiled = _boundary(labels)
    monkeypatch.setattr(region_switch, 'NUMPY_ONLY', True)
    reference = _boundary(labels)
    assert 0 < reference.sum() < (labels > 0).sum()
    np.testing.assert_array_equal(compiled, reference)


def test_level_seed_kernel_equals_numpy(monkeypatch):
    rng = np.random.default_rng(21)
    owner = rng.integers(0, 6, 4000).astype(np.int32)
    z = (0.1 * owner + rng.standard_t(2, 4000) * 0.003).astype(np.float32)
    sigma = rng.uniform(0.0005, 0.002, 4000).astype(np.float32)
    config = RegionFilterConfig()
    compiled = _level_seed(z, owner, 7, sigma, config)
    monkeypatch.setattr(region_switch, 'NUMPY_ONLY', True)
    reference = _level_seed(z, owner, 7, sigma, config)
    assert 0 < reference.sum() < len(z)
    np.testing.assert_array_equal(compiled, reference)


def test_plane_fits_kernel_equals_numpy():
    planes, labels = _random_planes_and_labels(10, 9)
    labels[:2] = 0  # the first owned point is not the first pixel
    x, y, z = (planes[i].ravel().astype(np.float64) for i in range(3))
    owner = labels.ravel().astype(np.int64)
    owner[owner == 3] = np.where(np.arange(np.sum(owner == 3)) < 2, 3, 0)  # a 2-point owner
    reference = plane_fits_numpy(owner, x, y, z, 9)
    np.testing.assert_allclose(_plane_fits(owner, x, y, z, 9), reference,
                               rtol=0, atol=1e-12)
    # float32 coordinates (the pipeline's) give the float64 ones' planes
    x, y, z = (planes[i].ravel() for i in range(3))
    np.testing.assert_allclose(_plane_fits(owner, x, y, z, 9), reference,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(plane_fits_numpy(owner, x, y, z, 9), reference,
                               rtol=0, atol=1e-12)


def test_residual_kernel_equals_numpy():
    planes, labels = _random_planes_and_labels(12, 7)
    planes[2, 5, 5] = np.nan  # an invalid point outside every region
    labels[5, 5] = 0
    x, y, z = (planes[i].ravel() for i in range(3))
    owner = labels.ravel().astype(np.int64)
    coefs = plane_fits_numpy(owner, x, y, z, 7)
    compiled = _owned_residuals(owner, x, y, z, coefs)
    for a, b in zip(compiled, owned_residuals_numpy(owner, x, y, z, coefs)):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_sum_by_label_kernel_equals_bincount():
    planes, labels = _random_planes_and_labels(13, 8)
    weights = planes[2]
    np.testing.assert_array_equal(
        _sum_by_label(labels.ravel(), weights, 8),
        np.bincount(labels.ravel(), weights=weights.ravel().astype(np.float64),
                    minlength=9)[1:])


def test_bending_sums_kernel_equals_numpy():
    rng = np.random.default_rng(14)
    sizes = np.array([40, 0, 7, 300])
    bounds = np.concatenate([[0], np.cumsum(sizes)])
    coords = rng.normal(size=(3, bounds[-1])) * 0.05 + 0.5
    mean = np.array([coords[:, a:b].mean(axis=1) if b > a else np.zeros(3)
                     for a, b in zip(bounds[:-1], bounds[1:])])
    reference = bending_sums_numpy(coords, mean, bounds, sizes.astype(np.float64))
    # the numpy sums are pairwise, the kernel's sequential: equal to rounding
    np.testing.assert_allclose(_bending_sums(coords, mean, bounds), reference,
                               rtol=1e-9, atol=1e-15)


def test_drop_small_kernel_equals_numpy():
    rng = np.random.default_rng(15)
    labels = rng.integers(0, 30, size=(40, 50)).astype(np.int32)
    labels[labels > 20] = rng.integers(21, 400, size=int(np.sum(labels > 20)))
    compiled, reference = labels.copy(), labels.copy()
    _drop_small(compiled, 60)
    drop_small_numpy(reference, 60)
    assert 0 < np.count_nonzero(reference) < np.count_nonzero(labels)
    np.testing.assert_array_equal(compiled, reference)


def _obstacle_scene(seed: int):
    """Return a (3, 48, 64) world grid: a floor, two boxes, holes, a shadow run by a box."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.linspace(-0.32, 0.32, 64), np.linspace(-0.24, 0.24, 48))
    u, v = u + rng.normal(0.0, 0.002, u.shape), v + rng.normal(0.0, 0.002, u.shape)
    z = rng.normal(0.0, 0.002, u.shape) + np.where(np.abs(u - 0.1) < 0.06, 0.12, 0.0)
    z += np.where((np.abs(u + 0.15) < 0.05) & (np.abs(v) < 0.1), 0.05, 0.0)
    mask = rng.random(u.shape) < 0.93
    mask[20:26, 30:37] = False  # no depth left of the tall box
    planes = np.stack([u, v, z]).astype(np.float32)
    cap = np.where(z < 0.01, np.float32(0.006), np.float32(np.inf)).astype(np.float32)
    plane = np.where(np.isfinite(cap), np.float32(0.0), np.float32(-np.inf)).astype(np.float32)
    depth = (rng.uniform(0.6, 1.4, u.shape) - z).astype(np.float32)
    return planes, mask, cap, plane, depth


@pytest.mark.parametrize('options', [
    {}, {'quad_block': 1}, {'quad_block': 3, 'shadow_margin': 0.0}, {'own_points': False},
    {'fill_unobserved_only': False, 'shadow_run': 0}, {'own_slack': 0.0, 'edge_step': 0.01}])
def test_compiled_obstacles_equal_numpy(options):
    config = obstacles.ObstacleConfig(**options)
    noise = NoiseEstimate(0.002, 1000, 0.006)
    container = Container(inner_size=(0.56, 0.44))
    viewpoint = np.array([0.05, -0.03, 1.0])  # the points near the walls' faces lie on them
    for seed in range(3):
        planes, mask, cap, plane, depth = _obstacle_scene(seed)
        for arguments in ((container, config, cap, depth, noise, 1.3, plane),
                          (container, config, cap, depth, noise, 1.3, plane, viewpoint),
                          (container, config, None, depth, noise),
                          (None, config, cap, None, None, 1.0, plane), (container, config)):
            compiled = obstacles.estimate_obstacles(planes, mask, *arguments)
            reference = estimate_obstacles_numpy(planes, mask, *arguments)
            assert reference.merged_count > 0
            assert compiled.block_count == reference.block_count
            assert compiled.merged_count == reference.merged_count
            np.testing.assert_array_equal(compiled.centers, reference.centers)
            np.testing.assert_array_equal(compiled.sizes, reference.sizes)


def test_window_means_kernel_equals_numpy():
    rng = np.random.default_rng(11)
    labels = rng.integers(0, 4, size=(30, 45)).astype(np.int32)
    members = np.flatnonzero(labels.ravel()).astype(np.int64)
    residual = rng.normal(size=len(members))
    for radius in (1, 2):
        compiled = _window_means(labels, members, residual, radius)
        reference = window_means_numpy(labels, members, residual, radius)
        for a, b in zip(compiled, reference):
            np.testing.assert_array_equal(a, b)
    assert compiled[1].max() > 1.0 and compiled[1].min() >= 1.0


def test_held_shares_kernel_equals_numpy():
    rng = np.random.default_rng(12)
    count, points = 6, 3000
    owner = np.sort(rng.integers(0, count, points))
    members = rng.permutation(points)
    bounds = np.searchsorted(owner, np.arange(count + 1))
    coords = rng.normal(0.0, 0.01, (3, points)).astype(np.float32)
    mean = rng.normal(0.0, 0.01, (count, 3))
    slope_x, slope_y = rng.normal(0.0, 0.05, count), rng.normal(0.0, 0.05, count)
    gate = np.full(count, 0.01)
    small, large = np.array([0, 1, 2, 4]), np.array([3, 5, 4, 1])
    arguments = (members, bounds, coords, mean, slope_x, slope_y, gate, small, large)
    compiled = _held_shares(*arguments)
    np.testing.assert_array_equal(compiled, held_shares_numpy(*arguments))
    assert 0.0 < compiled.min() and compiled.max() < 1.0


def test_group_median_deviation_kernel_equals_numpy():
    rng = np.random.default_rng(14)
    values = rng.normal(size=3000)
    owner = rng.integers(0, 20, size=3000)
    compiled = _group_median_deviation(values, owner, 23)
    reference = group_median_deviation_numpy(values, owner, 23)
    for a, b in zip(compiled, reference):
        np.testing.assert_array_equal(a, b)
    assert compiled[1][:20].min() > 0.3


def test_band_counts_kernel_equals_numpy():
    rng = np.random.default_rng(15)
    labels = np.zeros((40, 50), np.int32)
    labels[:, :20], labels[:, 24:40], labels[5:15, 42:] = 1, 2, 3
    labels[rng.random(labels.shape) < 0.1] = 0
    mask = rng.random(labels.shape) > 0.2
    coords = rng.normal(0.0, 0.01, (3, labels.size)).astype(np.float32)
    mean = rng.normal(0.0, 0.01, (3, 3))
    slope_x, slope_y = rng.normal(0.0, 0.05, 3), rng.normal(0.0, 0.05, 3)
    gate = np.array([0.01, 0.02, 0.015])
    first, second = np.array([1, 1, 2]), np.array([2, 3, 3])
    for gap in (1, 4):
        arguments = (labels, mask, coords, mean, slope_x, slope_y, gate, first, second, gap)
        compiled = _band_counts(*arguments)
        np.testing.assert_array_equal(compiled, band_counts_numpy(*arguments))
        assert (compiled[0].min() > 0) == (gap == 4)


@pytest.mark.parametrize('labels_count', [6, _PAIR_TABLE + 50])
def test_near_pairs_within_kernels_equal_numpy(labels_count):
    rng = np.random.default_rng(16)
    labels = rng.integers(0, labels_count, size=(60, 80)).astype(np.int32)
    labels[rng.random(labels.shape) < 0.6] = 0
    labels[0, 0] = labels_count  # the table or the list, whichever the count takes
    pairs, close = _near_pairs_within(labels, 4, 1)
    np.testing.assert_array_equal(pairs, near_pairs_numpy(labels, 4))
    near = near_pairs_numpy(labels, 1)
    np.testing.assert_array_equal(pairs[close], near)
    assert 0 < len(near) < len(pairs)


def test_near_pair_gaps_of_blobs_equal_numpy():
    # runs of many pixels (the run against run comparison), diagonal and same-row neighbours
    rng = np.random.default_rng(21)
    rows, cols = np.mgrid[:90, :120]
    labels = np.zeros((90, 120), np.int32)
    for label in range(1, 31):
        r, c, radius = rng.integers(0, 90), rng.integers(0, 120), rng.integers(2, 12)
        labels[(rows - r) ** 2 + (cols - c) ** 2 <= radius ** 2] = label
    labels[rng.random(labels.shape) < 0.05] = 0
    for gap in (1, 2, 4, 7):
        pairs, distances = _near_pair_gaps(labels, gap, int(labels.max()))
        np.testing.assert_array_equal(pairs, near_pairs_numpy(labels, gap))
        for distance in range(1, gap + 1):
            np.testing.assert_array_equal(pairs[distances <= distance],
                                          near_pairs_numpy(labels, distance))
        assert distances.min() >= 1


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_relabel_runs_equal_numpy(seed):
    # pieces that touch only diagonally, touch another old label, or wind around holes
    rng = np.random.default_rng(seed)
    labels = rng.integers(1, 4, size=(50, 70)).repeat(3, axis=1)[:, :70].astype(np.int32)
    labels[rng.random(labels.shape) < 0.05] = 0
    keep = rng.random(labels.shape) < 0.7
    keep[labels == 0] = False
    relabelled = _relabel(keep, labels)
    np.testing.assert_array_equal(relabelled, relabel_numpy(keep, labels))
    assert relabelled.max() > labels.max()


def test_band_sides_kernel_equals_numpy():
    rng = np.random.default_rng(17)
    labels = np.zeros((40, 50), np.int32)
    labels[:, :18], labels[:, 30:], labels[5:15, 20:26] = 1, 2, 3
    labels[rng.random(labels.shape) < 0.1] = 0
    mask = rng.random(labels.shape) > 0.2
    coords = rng.normal(0.0, 0.02, (3, labels.size)).astype(np.float32)
    mean = rng.normal(0.0, 0.01, (3, 3))
    slope_x, slope_y = rng.normal(0.0, 0.05, 3), rng.normal(0.0, 0.05, 3)
    side = np.array([1.0, -1.0, 1.0])
    first, second = np.array([1, 1, 2]), np.array([2, 3, 3])
    gate = np.array([0.01, 0.02, 0.015])
    for gap in (2, 8):
        arguments = (labels, mask, coords, mean, slope_x, slope_y, gate, side, first, second,
                     gap)
        compiled = _band_sides(*arguments)
        np.testing.assert_array_equal(compiled, band_sides_numpy(*arguments))
        # twelve columns part regions 1 and 2: a band only within 6 or more pixels of both
        assert (compiled[0].sum() > 0) == (gap == 8)
        assert compiled[0, :3].min() > 0 or gap == 2


@pytest.mark.parametrize('seed', range(6))
def test_convex_hull_matches_qhull(seed):
    rng = np.random.default_rng(seed)
    count = int(rng.integers(3, 400))
    points = rng.uniform(-0.2, 0.2, (count, 2))
    points[::7] = np.round(points[::7], 2)  # some on a grid: ties in x, collinear triples
    points = np.vstack([points, points[:5]])  # and duplicates
    rows = _convex_hull(np.ascontiguousarray(points))
    oracle = ConvexHull(points)
    assert _polygon_area(points[rows]) == pytest.approx(oracle.volume, rel=1e-12)
    assert {tuple(p) for p in points[rows]} == {tuple(p) for p in points[oracle.vertices]}
    ring = np.vstack([points[rows], points[rows[:2]]])
    a, b = ring[1:-1] - ring[:-2], ring[2:] - ring[1:-1]
    turns = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    assert np.all(turns > 0)  # counter-clockwise, no point on an edge


def test_convex_hull_without_area_is_empty():
    line = np.column_stack([np.linspace(0, 1, 9), np.linspace(0, 2, 9)])
    assert len(_convex_hull(line)) == 0
    assert len(_convex_hull(np.ascontiguousarray(line[:2]))) == 0
