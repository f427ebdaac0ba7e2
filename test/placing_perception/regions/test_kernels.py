# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The region refinement's and descriptors' compiled kernels equal their numpy twins."""

from __future__ import annotations

import numpy as np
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
from scipy.spatial import ConvexHull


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


def test_label_planes_kernel_equals_numpy(random_planes_and_labels):
    planes, labels = random_planes_and_labels(9, 12)
    compiled = _label_planes(planes, labels, 12)
    reference = label_planes_numpy(planes, labels, 12)
    np.testing.assert_array_equal(compiled[0], reference[0])
    for a, b in zip(compiled[1:], reference[1:]):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_plane_offset_medians_kernel_equals_numpy(random_planes_and_labels):
    planes, labels = random_planes_and_labels(17, 12)
    coords = planes.reshape(3, -1)
    flat = labels.ravel().astype(np.int64)
    _, mean, normal = _label_planes(planes, labels, 12)
    slope_x, slope_y = -normal[:, 0] / normal[:, 2], -normal[:, 1] / normal[:, 2]
    compiled = _plane_offset_medians(flat, coords, mean, slope_x, slope_y, 12)
    reference = plane_offset_medians_numpy(flat, coords, mean, slope_x, slope_y, 12)
    assert compiled[-1] == 0.0 and compiled[:-1].min() > 0
    np.testing.assert_array_equal(compiled, reference)


def test_trim_kernels_equal_numpy(random_planes_and_labels):
    planes, labels = random_planes_and_labels(18, 10)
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


def test_boundary_kernel_equals_numpy(monkeypatch, random_planes_and_labels):
    _, labels = random_planes_and_labels(20, 4)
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


def test_sum_by_label_kernel_equals_bincount(random_planes_and_labels):
    planes, labels = random_planes_and_labels(13, 8)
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
