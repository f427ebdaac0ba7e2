# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Support check on hand-built clouds: full support, overhangs, the centre of mass."""

import numpy as np
from placing_planner.support import _disk_mask, edge_points, LevelRaster, SupportChecker, \
    SupportConfig, SupportMask
import pytest
from scipy.signal import convolve2d
from scipy.spatial import cKDTree


def grid(x0, x1, y0, y1, z, step=0.006):
    xs, ys = np.meshgrid(np.arange(x0, x1 + 1e-9, step), np.arange(y0, y1 + 1e-9, step))
    return np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, z)])


def footprint(cx, cy, sx, sy, z):
    """Return a box's bottom face (4, 3), counter-clockwise."""
    return np.array([[cx - sx / 2, cy - sy / 2, z], [cx + sx / 2, cy - sy / 2, z],
                     [cx + sx / 2, cy + sy / 2, z], [cx - sx / 2, cy + sy / 2, z]])


@pytest.fixture
def plate():
    """Return a 0.4 x 0.3 m support at z = 0.1 m, x in [0, 0.4], y in [0, 0.3]."""
    return SupportChecker(grid(0.0, 0.4, 0.0, 0.3, 0.1).astype(np.float32))


def test_a_box_inside_the_plate_is_stable(plate):
    result = plate.check(footprint(0.2, 0.15, 0.2, 0.1, 0.102), [0.2, 0.15, 0.15], 0.1)
    assert result.stable, result.reason
    assert np.all(result.vertex_counts >= 3)
    assert result.com_distance > 0.04


def test_points_without_a_finite_position_are_left_out():
    points = grid(0.0, 0.4, 0.0, 0.3, 0.1)
    broken = points.copy()
    broken[::7, 2] = np.nan
    broken[3::11, 0] = np.inf
    checker = SupportChecker(broken)
    kept = np.all(np.isfinite(broken), axis=1)
    np.testing.assert_array_equal(checker.points, broken[kept])
    assert 0 < len(checker.points) < len(points)
    assert len(SupportChecker(points).points) == len(points)


def test_an_overhang_fails_and_a_small_one_passes(plate):
    # 3 cm past the plate's +x edge: two vertices have no support within 1.5 cm.
    over = plate.check(footprint(0.33, 0.15, 0.2, 0.1, 0.1), [0.33, 0.15, 0.15], 0.1)
    assert not over.stable and 'vertex' in over.reason
    assert (over.vertex_counts == 0).sum() == 2
    # 5 mm past the edge: still within the radius of the edge's points.
    small = plate.check(footprint(0.305, 0.15, 0.2, 0.1, 0.1), [0.305, 0.15, 0.15], 0.1)
    assert small.stable, small.reason


def test_support_at_another_height_does_not_count(plate):
    # The same footprint 3 cm above the plate (e.g. spanning a higher stack): no support.
    result = plate.check(footprint(0.2, 0.15, 0.2, 0.1, 0.13), [0.2, 0.15, 0.2], 0.13)
    assert not result.stable


def test_centre_of_mass_outside_the_support_polygon_fails():
    # Support under the -x half of a 0.2 x 0.1 footprint, plus small pads just outside its +x
    # corners: every vertex has neighbours, but nothing supports the +x half from below.
    half = grid(-0.1, 0.0, -0.05, 0.05, 0.0)
    pads = np.vstack([grid(0.103, 0.112, y - 0.004, y + 0.004, 0.0, 0.003)
                      for y in (-0.05, 0.05)])
    # The vertex test only (edge_spacing 0): the centre-of-mass test is what is checked here.
    checker = SupportChecker(np.vstack([half, pads]), SupportConfig(edge_spacing=0.0))
    face = footprint(0.0, 0.0, 0.2, 0.1, 0.0)
    centred = checker.check(face, [-0.05, 0.0, 0.05], 0.0)
    assert centred.stable, centred.reason
    offset = checker.check(face, [0.06, 0.0, 0.05], 0.0)
    assert np.all(offset.vertex_counts >= 3)
    assert not offset.stable and 'centre of mass' in offset.reason
    assert offset.com_distance < 0


def test_more_points_are_needed_with_a_larger_n(plate):
    strict = SupportChecker(plate.points, SupportConfig(min_points=40))
    assert not strict.check(footprint(0.2, 0.15, 0.2, 0.1, 0.1), [0.2, 0.15, 0.1], 0.1).stable


def test_an_empty_cloud_supports_nothing():
    empty = SupportChecker(np.zeros((0, 3)))
    assert not empty.check(footprint(0, 0, 0.1, 0.1, 0), [0, 0, 0.05], 0.0).stable


def test_an_edge_over_a_gap_fails_although_every_vertex_is_supported():
    # Two pads under the four corners of a 0.2 x 0.1 footprint and nothing between them: the
    # vertex test passes, the edge points in the middle find no support.
    pads = np.vstack([grid(x - 0.02, x + 0.02, -0.06, 0.06, 0.0) for x in (-0.1, 0.1)])
    face = footprint(0.0, 0.0, 0.2, 0.1, 0.0)
    vertices_only = SupportChecker(pads, SupportConfig(edge_spacing=0.0, com_margin=0.0))
    assert vertices_only.check(face, [0.0, 0.0, 0.05], 0.0).stable
    edges = SupportChecker(pads, SupportConfig(com_margin=0.0))
    result = edges.check(face, [0.0, 0.0, 0.05], 0.0)
    assert not result.stable and 'edge point' in result.reason
    assert np.all(result.vertex_counts >= 3) and np.any(result.edge_counts == 0)


def test_edge_points_are_spaced_along_every_edge():
    face = footprint(0.0, 0.0, 0.2, 0.1, 0.0)
    points = edge_points(face, 0.03)
    np.testing.assert_allclose(points[:4], face)
    # 0.2 m edges: 7 parts -> 6 inner points; 0.1 m edges: 4 parts -> 3.
    assert len(points) == 4 + 2 * 6 + 2 * 3
    steps = [np.min(np.linalg.norm(points[np.arange(len(points)) != i] - p, axis=1))
             for i, p in enumerate(points)]
    assert max(steps) <= 0.03 + 1e-9


def test_the_screening_mask_never_refuses_what_the_exact_test_passes():
    rng = np.random.default_rng(0)
    cloud = np.vstack([grid(0.0, 0.2, 0.0, 0.15, 0.1), grid(0.25, 0.3, 0.0, 0.15, 0.1)])
    cloud = cloud[rng.random(len(cloud)) < 0.7]
    checker = SupportChecker(cloud)
    mask = SupportMask(checker, 0.1, np.array([-0.1, -0.1]), np.array([0.4, 0.3]))
    tests = rng.uniform([-0.05, -0.05], [0.35, 0.2], size=(4000, 2))
    exact = checker.counts(np.column_stack([tests, np.full(len(tests), 0.1)]), 0.1) >= 3
    cheap = mask.may_pass(tests[:, None, :])
    assert not np.any(exact & ~cheap)
    assert np.count_nonzero(~cheap) > 500      # it does refuse the clearly unsupported ones


def test_the_release_rests_on_a_level_min_points_carry_not_on_a_lone_pixel():
    # A flat plate at 0.1 m with two flying pixels 8 mm above it under the footprint: too few
    # within r to carry a face (n = 3), so the face is released on the plate.
    points = grid(0.0, 0.4, 0.0, 0.3, 0.1)
    pixels = np.array([[0.15, 0.12, 0.108], [0.25, 0.18, 0.107]])
    face = footprint(0.2, 0.15, 0.2, 0.1, 0.1)[:, :2]
    lone = SupportChecker(np.vstack([points, pixels]))
    assert lone.release_height(face, 0.1, 0.02) == pytest.approx(0.1)
    # Three points within r at 6 mm: a bump the face rests on, however small.
    bump = np.array([[0.20, 0.15, 0.106], [0.205, 0.15, 0.107], [0.20, 0.156, 0.108]])
    raised = SupportChecker(np.vstack([points, bump]))
    assert raised.release_height(face, 0.1, 0.02) == pytest.approx(0.106)
    # A bump outside the footprint does not count; one above the reach is an obstacle.
    assert raised.release_height(footprint(0.1, 0.1, 0.05, 0.05, 0.1)[:, :2], 0.1,
                                 0.02) == pytest.approx(0.1)
    assert raised.release_height(face, 0.1, 0.005) == pytest.approx(0.1)


def test_the_level_raster_never_bounds_the_release_above_it():
    # A bumpy noisy plate: under every footprint the cells wholly inside it bound the release
    # from below, and on a bump the bound rises above the plate.
    rng = np.random.default_rng(5)
    points = grid(0.0, 0.4, 0.0, 0.3, 0.1, step=0.005)
    points[:, 2] += 0.012 * np.exp(-((points[:, 0] - 0.2) ** 2 + (points[:, 1] - 0.15) ** 2)
                                   / 0.03 ** 2) + rng.normal(0.0, 0.0015, len(points))
    checker = SupportChecker(points)
    raster = LevelRaster(checker, 0.1, 0.02, np.array([-0.05, -0.05]), np.array([0.45, 0.35]))
    rose = 0
    for cx, cy in rng.uniform([0.1, 0.08], [0.3, 0.22], (40, 2)):
        face = footprint(cx, cy, 0.12, 0.08, 0.1)[:, :2]
        xs, ys = np.meshgrid(np.linspace(cx - 0.06 + 0.015, cx + 0.06 - 0.015, 9),
                             np.linspace(cy - 0.04 + 0.015, cy + 0.04 - 0.015, 5))
        inner = np.column_stack([xs.ravel(), ys.ravel()])
        bound = float(raster.lower_bound(inner[None])[0])
        release = checker.release_height(face, 0.1, 0.02)
        assert bound <= release + 1e-12
        rose += bound > 0.106
    assert rose > 0


def disk_sums(bins, reach, radius, step):
    """Return the sums of bins over the disk about each inner cell, by a convolution."""
    offsets = np.arange(-reach, reach + 1)
    disk = (np.hypot(*np.meshgrid(offsets, offsets, indexing='ij')) * step
            <= radius).astype(np.int64)
    return convolve2d(bins, disk, mode='same')[reach:-reach, reach:-reach]


@pytest.mark.parametrize('reach, radius, step', [(5, 0.015 + 2 ** 0.5 * 0.005, 0.005),
                                                 (3, 0.012, 0.004), (1, 0.1, 0.01)])
@pytest.mark.parametrize('need', [1, 3, 7])
def test_the_disk_mask_equals_a_convolution_with_the_disk(reach, radius, step, need):
    rng = np.random.default_rng(reach)
    bins = rng.poisson(0.7, (40 + 2 * reach, 31 + 2 * reach))
    bins[:12] = 0                                    # empty squares and sparse rims too
    bins[12:20:3, ::4] = 1
    expected = disk_sums(bins, reach, radius, step) >= need
    assert 0 < expected.sum() < expected.size
    np.testing.assert_array_equal(_disk_mask(bins, reach, radius, step, need), expected)


def test_the_mask_counts_the_band_as_numpy_does():
    rng = np.random.default_rng(12)
    points = np.column_stack([rng.uniform(-0.3, 0.3, (900, 2)), rng.normal(0.1, 0.02, 900)])
    checker = SupportChecker(points)
    config = checker.config
    low, high, height, rise = np.array([-0.2, -0.25]), np.array([0.25, 0.2]), 0.1, 0.004
    mask = SupportMask(checker, height, low, high, rise)
    band = config.vertex_band or config.radius
    near = points[(points[:, 2] >= height - band) & (points[:, 2] <= height + rise + band)]
    step = config.mask_step
    reach = int(np.ceil((config.radius + np.sqrt(2.0) * step) / step))
    padded = (mask.shape[0] + 2 * reach, mask.shape[1] + 2 * reach)
    index = np.rint((near[:, :2] - low) / step).astype(np.int64) + reach
    keep = np.all((index >= 0) & (index < np.array(padded)), axis=1)
    bins = np.bincount(index[keep, 0] * padded[1] + index[keep, 1],
                       minlength=padded[0] * padded[1]).reshape(padded)
    counts = disk_sums(bins, reach, config.radius + np.sqrt(2.0) * step + 1e-12, step)
    expected = counts >= config.min_points - 0.5
    assert 0 < expected.sum() < expected.size          # both kinds of cell
    np.testing.assert_array_equal(mask.mask, expected)


@pytest.mark.parametrize('min_points', [1, 3, 5])
def test_the_level_raster_picks_each_cells_rank_th_highest_point(min_points):
    rng = np.random.default_rng(min_points)
    xy = rng.uniform(-0.1, 0.5, (9000, 2))
    z = np.round(rng.normal(0.1, 0.01, 9000), 3)        # many ties
    points = np.column_stack([xy, z])
    checker = SupportChecker(points, SupportConfig(min_points=min_points))
    low, high, height, reach = np.array([-0.05, -0.05]), np.array([0.45, 0.35]), 0.1, 0.015
    raster = LevelRaster(checker, height, reach, low, high)
    expected = np.full(raster.shape, -np.inf)
    band = points[np.abs(points[:, 2] - height) <= reach]
    cells = np.floor((band[:, :2] - low) / raster.cell).astype(np.int64)
    inside = np.all((cells >= 0) & (cells < np.array(raster.shape)), axis=1)
    for (i, j) in {tuple(c) for c in cells[inside]}:
        here = np.sort(band[inside][np.all(cells[inside] == (i, j), axis=1), 2])[::-1]
        if len(here) >= min_points:
            expected[i, j] = here[min_points - 1]
    assert np.isfinite(expected).sum() > 20 and np.isinf(expected).sum() > 20
    np.testing.assert_array_equal(raster.level, expected)


def _under_by_ball(checker, face_xy, surface_z, band):
    """Return the points under a face found with the KD-tree: a ball, the band, the polygon."""
    centre = face_xy.mean(axis=0)
    radius = float(np.max(np.linalg.norm(face_xy - centre, axis=1)))
    ids = cKDTree(checker.points).query_ball_point([centre[0], centre[1], surface_z],
                                                   float(np.hypot(radius, band)))
    near = checker.points[ids]
    near = near[np.abs(near[:, 2] - surface_z) <= band]
    edges = np.roll(face_xy, -1, axis=0) - face_xy
    relative = near[:, None, :2] - face_xy[None, :, :]
    cross = edges[None, :, 0] * relative[..., 1] - edges[None, :, 1] * relative[..., 0]
    return near[np.all(cross >= -1e-12, axis=1) | np.all(cross <= 1e-12, axis=1)]


def test_the_points_under_a_face_are_those_a_ball_query_finds():
    rng = np.random.default_rng(3)
    points = grid(0.0, 0.4, 0.0, 0.3, 0.1)
    points[:, 2] += rng.normal(0.0, 0.002, len(points))
    points[rng.random(len(points)) < 0.1, 2] += 0.03
    checker = SupportChecker(points)
    sizes = []
    for _ in range(200):
        centre = rng.uniform([-0.05, -0.05], [0.45, 0.35])
        size = rng.uniform(0.02, 0.3, 2)
        yaw = rng.uniform(0.0, np.pi)
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * size / 2
        turn = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        face = corners @ turn.T + centre
        if rng.random() < 0.5:
            face = face[::-1]
        band = rng.choice([0.004, 0.015, 0.05])
        found = checker.batch.under(face, 0.1, band)
        expected = _under_by_ball(checker, face, 0.1, band)
        order = np.lexsort(found.T)
        np.testing.assert_array_equal(found[order], expected[np.lexsort(expected.T)])
        sizes.append(len(found))
    assert min(sizes) == 0 and max(sizes) > 500


@pytest.mark.parametrize('band', [0.0, 0.004])
def test_the_counts_are_those_of_a_ball_query(band):
    rng = np.random.default_rng(11)
    points = grid(0.0, 0.4, 0.0, 0.3, 0.1)
    points = points + rng.normal(0.0, 0.002, points.shape)
    checker = SupportChecker(points, SupportConfig(vertex_band=band))
    tests = np.column_stack([rng.uniform(-0.05, 0.45, 3000), rng.uniform(-0.05, 0.35, 3000),
                             np.full(3000, 0.1)])
    tree = cKDTree(checker.points)
    radius = checker.config.radius
    if band:
        expected = []
        for test, ids in zip(tests, tree.query_ball_point(tests, float(np.hypot(radius, band)))):
            near = checker.points[ids]
            expected.append(np.count_nonzero(
                (np.hypot(near[:, 0] - test[0], near[:, 1] - test[1]) <= radius)
                & (np.abs(near[:, 2] - 0.1) <= band)))
    else:
        expected = tree.query_ball_point(tests, radius, return_length=True)
    counts = checker.counts(tests, 0.1)
    np.testing.assert_array_equal(counts, expected)
    assert counts.min() == 0 and counts.max() >= 10


def _carried_by_tree(points, need, radius):
    """Return the highest z of a point with need points as high within radius, or -inf."""
    if len(points) < need:
        return -np.inf
    tree = cKDTree(points[:, :2])
    for index in np.argsort(-points[:, 2], kind='stable'):
        ids = tree.query_ball_point(points[index, :2], radius)
        if np.count_nonzero(points[ids, 2] >= points[index, 2]) >= need:
            return float(points[index, 2])
    return -np.inf


def test_the_release_level_is_the_one_a_ball_query_finds():
    rng = np.random.default_rng(2)
    points = grid(0.0, 0.4, 0.0, 0.3, 0.1)
    points[:, 2] += rng.normal(0.0, 0.002, len(points))
    bumps = rng.random(len(points)) < 0.02
    points[bumps, 2] += rng.uniform(0.002, 0.015, np.count_nonzero(bumps))
    checker = SupportChecker(points)
    raised = 0
    for _ in range(200):
        centre = rng.uniform([0.0, 0.0], [0.4, 0.3])
        size = rng.uniform(0.01, 0.25, 2)
        face = footprint(centre[0], centre[1], size[0], size[1], 0.1)[:, :2]
        under = _under_by_ball(checker, face, 0.1, 0.02)
        expected = max(0.1, _carried_by_tree(under, checker.config.min_points,
                                             checker.config.radius))
        assert checker.release_height(face, 0.1, 0.02) == expected
        raised += expected > 0.1
    assert raised > 50


def _lying_cylinder(radius, length, rng, step=0.006, noise=0.0015):
    """Return points on the upper half of a cylinder lying along x on the floor, plus floor."""
    arc = np.arange(-np.pi / 2, np.pi / 2 + 1e-9, step / radius)
    xs = np.arange(-length / 2, length / 2 + 1e-9, step)
    x, angle = (a.ravel() for a in np.meshgrid(xs, arc))
    shell = np.column_stack([x, radius * np.sin(angle), radius + radius * np.cos(angle)])
    floor = grid(-0.2, 0.2, -0.2, 0.2, 0.0)
    floor = floor[np.abs(floor[:, 1]) > radius]
    points = np.vstack([shell, floor])
    return points + rng.normal(0.0, noise, points.shape)


@pytest.mark.parametrize('radius', [0.03, 0.05])
def test_nothing_rests_on_the_crest_of_a_lying_can(radius):
    # The randomized scenes' lying cans (radius 3-5 cm) can come out as a region along their
    # crest; the smallest catalogued object (8 x 19 cm) must find no support on one anywhere,
    # while the same search over a flat top at that height finds it.
    rng = np.random.default_rng(7)
    crest = 2 * radius
    flat = np.vstack([grid(-0.11, 0.11, -0.05, 0.05, crest), grid(-0.2, 0.2, 0.06, 0.2, 0.0)])
    for points, expect in ((_lying_cylinder(radius, 0.22, rng), False),
                           (flat + rng.normal(0.0, 0.0015, flat.shape), True)):
        checker = SupportChecker(points.astype(np.float32))
        passed = 0
        for cx in np.arange(-0.05, 0.0501, 0.01):
            for cy in np.arange(-0.02, 0.0201, 0.005):
                for yaw in np.linspace(0.0, np.pi, 8, endpoint=False):
                    c, s = np.cos(yaw), np.sin(yaw)
                    corners = footprint(0.0, 0.0, 0.19, 0.08, crest)[:, :2] @ [[c, s], [-s, c]]
                    face = np.column_stack([corners + [cx, cy], np.full(4, crest)])
                    passed += checker.check(face, [cx, cy, crest + 0.025], crest).stable
        assert (passed > 0) is expect, passed
