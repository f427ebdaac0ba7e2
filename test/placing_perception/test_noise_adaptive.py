# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The frame's own noise estimate, the adaptive gates and the region refinement it drives."""

from __future__ import annotations

import numpy as np
from placing_perception.hope import adaptive_gates, HopeConfig
from placing_perception.normals import estimate_noise, NoiseEstimate
from placing_perception.regions import describe_regions, refine_labels, RegionFilterConfig, switch
from placing_perception.regions.shape import _on_tilted_neighbour, _RegionStats
import pytest

SPACING = 0.006


def level_grid(rows, cols, sigma, rng, depth=1.0):
    """Return (3, R, C) planes of a level floor with white height noise, and its depth."""
    x, y = np.meshgrid(np.arange(cols) * SPACING, np.arange(rows) * SPACING)
    z = rng.normal(0.0, sigma, (rows, cols))
    planes = np.stack([x, y, z]).astype(np.float32)
    return planes, np.full((rows, cols), depth, np.float32)


@pytest.mark.parametrize('sigma', [0.001, 0.004, 0.012])
def test_noise_estimate_follows_the_noise_not_a_step(sigma):
    rng = np.random.default_rng(1)
    planes, depth = level_grid(80, 120, sigma, rng)
    planes[2][:, 60:] += 0.2  # a box edge: one column of large differences
    estimate = estimate_noise(planes, depth, np.ones(depth.shape, bool))
    # neighbour differences of white noise: sqrt(2) sigma
    assert estimate.diff_per_z2 == pytest.approx(np.sqrt(2.0) * sigma, rel=0.15)
    assert estimate.pitch == pytest.approx(SPACING, rel=0.3)
    assert estimate.diff_rms(2.0) == pytest.approx(4.0 * estimate.diff_per_z2)


def test_quantised_depth_still_gives_a_noise_figure():
    rng = np.random.default_rng(2)
    planes, depth = level_grid(60, 80, 0.002, rng)
    planes[2] = np.round(planes[2] / 0.004) * 0.004  # coarse steps: most differences are 0
    assert estimate_noise(planes, depth, np.ones(depth.shape, bool)).diff_per_z2 > 0.0


def test_gates_grow_with_the_noise_between_their_bounds():
    config = HopeConfig()
    depth = np.full((4, 4), 1.0, np.float32)
    radius = np.full((4, 4), 2, np.uint8)
    quiet = adaptive_gates(depth, radius, NoiseEstimate(0.0005, 1000, 0.006), config)
    loud = adaptive_gates(depth, radius, NoiseEstimate(0.01, 1000, 0.006), config)
    wild = adaptive_gates(depth, radius, NoiseEstimate(1.0, 1000, 0.006), config)
    assert np.allclose(quiet[0], np.cos(config.theta_max))
    assert np.allclose(quiet[1], config.dz_max)
    assert np.all(loud[0] < quiet[0]) and np.all(loud[1] > quiet[1])
    assert np.allclose(wild[0], np.cos(config.theta_cap)) and np.allclose(wild[1], config.dz_cap)


def test_fragments_of_one_plane_merge_and_a_step_does_not():
    rng = np.random.default_rng(3)
    planes, depth = level_grid(40, 90, 0.003, rng)
    planes[2][:, 60:] += 0.03  # a 3 cm step from column 60
    labels = np.zeros(depth.shape, np.int32)
    labels[:, :30] = 1
    labels[:, 30:60] = 2  # touches 1, same plane
    labels[:, 60:] = 3  # touches 2, 3 cm higher
    noise = estimate_noise(planes, depth, np.ones(depth.shape, bool))
    refined = refine_labels(planes, labels, depth, noise, RegionFilterConfig(), 20)
    left = refined[:, :60][refined[:, :60] > 0]
    right = refined[:, 60:][refined[:, 60:] > 0]
    assert len(np.unique(left)) == 1 and len(left) > 0.95 * 40 * 60
    assert len(np.unique(right)) == 1 and right[0] != left[0]


def test_a_cap_is_rejected_as_bent_and_a_noisy_plane_is_not():
    rng = np.random.default_rng(4)
    rows, cols = 40, 40
    planes, depth = level_grid(rows, cols, 0.002, rng)
    x, y = planes[0] - planes[0].mean(), planes[1] - planes[1].mean()
    radius = 0.08  # a ball of 8 cm: the cap within 12 cm
    cap = planes.copy()
    cap[2] = cap[2] + np.sqrt(np.maximum(radius ** 2 - x ** 2 - y ** 2, 0.0)) - radius
    inside = x ** 2 + y ** 2 < (0.6 * radius) ** 2
    labels = inside.astype(np.int32)
    noise = estimate_noise(planes, depth, np.ones(depth.shape, bool))
    index = np.arange(rows * cols).reshape(rows, cols)
    config = RegionFilterConfig(max_tilt=0.2, max_curvature=0.3)  # only the bending test
    flat, _ = describe_regions(planes, labels, index, config, noise, depth)
    bent, candidates = describe_regions(cap, labels, index, config, noise, depth)
    assert len(flat) == 1 and not bent
    assert candidates[0].reason == 'bent' and candidates[0].bend > 1.0 / radius * 0.5


def test_a_level_floor_joined_to_a_ramp_keeps_its_level_and_loses_the_ramp():
    rng = np.random.default_rng(5)
    planes, depth = level_grid(50, 100, 0.002, rng)
    ramp = planes[0] >= planes[0][0, 65]
    # a plank of 0.2 rad lying with its low edge on the floor, joined to it by HoPE
    rise = np.where(ramp, np.tan(0.2) * (planes[0] - planes[0][0, 65]), 0.0)
    planes[2] += rise.astype(np.float32)
    labels = np.ones(depth.shape, np.int32)
    noise = estimate_noise(planes, depth, np.ones(depth.shape, bool))
    refined = refine_labels(planes, labels, depth, noise, RegionFilterConfig(), 20)
    floor = refined[:, :60]
    assert len(np.unique(floor[floor > 0])) == 1 and np.count_nonzero(floor) > 0.95 * floor.size
    # the ramp's points more than 1 cm above the floor are not the floor's
    high = rise > 0.01
    assert not np.any(refined[high] == floor[floor > 0][0])
    index = np.arange(depth.size).reshape(depth.shape)
    found, _ = describe_regions(planes, refined, index, RegionFilterConfig(), noise, depth)
    assert any(region.tilt < 0.02 and region.area > 0.9 * 0.006 ** 2 * 50 * 60
               for region in found)


@pytest.mark.parametrize('lift, on_ramp', [(0.0, True), (0.03, False)])
def test_a_level_piece_on_a_tilted_neighbours_plane_is_part_of_the_ramp(lift, on_ramp):
    rng = np.random.default_rng(7)
    planes, depth = level_grid(40, 60, 0.003, rng)
    planes[2] += (np.tan(0.2) * planes[1]).astype(np.float32)  # a plank sloping along y
    labels = np.zeros(depth.shape, np.int32)
    labels[:20] = 2  # its large piece, rejected as tilted
    labels[20:26, 20:30] = 1  # a small piece beside it: on its plane, or a box 3 cm above
    planes[2][labels == 1] += lift
    stats = _RegionStats(planes, labels, 2)
    found = _on_tilted_neighbour(labels, stats, ['', 'tilt'], RegionFilterConfig())
    assert found.tolist() == [on_ramp, False]


@pytest.mark.parametrize('crack, merged', [(None, True), (-0.2, False), (0.03, False)])
def test_pieces_of_one_plane_merge_across_a_band_without_depth_not_a_crack(crack, merged):
    rng = np.random.default_rng(8)
    planes, depth = level_grid(40, 90, 0.002, rng)
    mask = np.ones(depth.shape, bool)
    band = np.zeros(depth.shape, bool)
    band[:, 43:46] = True  # three columns between two equal halves
    labels = np.where(planes[0] < planes[0][0, 45], 1, 2).astype(np.int32)
    labels[band] = 0
    if crack is None:
        mask[band] = False  # no depth: dropouts, as on a far and noisy floor
        planes[:, band] = 0.0
    else:
        # the floor 20 cm down between two boxes of one height, or a 3 cm rib on a top
        planes[2][band] += crack
    noise = estimate_noise(planes, depth, mask)
    refined = refine_labels(planes, labels, depth, noise, RegionFilterConfig(), 20, mask)
    left, right = refined[:, :40], refined[:, 50:]
    assert np.count_nonzero(left) > 0.95 * left.size
    assert np.count_nonzero(right) > 0.95 * right.size
    left, right = np.unique(left[left > 0]), np.unique(right[right > 0])
    assert len(left) == len(right) == 1 and (left[0] == right[0]) == merged
    alone = refine_labels(planes, labels, depth, noise, RegionFilterConfig(band_gap=0), 20, mask)
    assert len(np.unique(alone[alone > 0])) == 2


def _halves_across(band_rows, rise, occluder_gap, viewpoint=None, seed=9):
    """Return the refined labels of a level plane's two halves parted by a band of columns."""
    rng = np.random.default_rng(seed)
    planes, depth = level_grid(40, 90, 0.002, rng)
    mask = np.ones(depth.shape, bool)
    band = np.zeros(depth.shape, bool)
    band[:, 40:50] = True  # ten columns: beyond band_gap
    labels = np.where(planes[0] < planes[0][0, 45], 1, 2).astype(np.int32)
    labels[band] = 0
    planes[2][band] += rise
    rows = np.zeros(depth.shape, bool)
    rows[band_rows] = True
    # the band's own edges: no depth on its two outer columns (stereo shadow, mixed pixels)
    mask[rows & band & ((planes[0] < planes[0][0, 41]) | (planes[0] > planes[0][0, 48]))] = False
    noise = estimate_noise(planes, depth, mask)
    config = RegionFilterConfig(occluder_gap=occluder_gap)
    return refine_labels(planes, labels, depth, noise, config, 20, mask, viewpoint)


def _pieces(refined):
    left, right = refined[:, :35], refined[:, 55:]
    assert np.count_nonzero(left) > 0.95 * left.size
    assert np.count_nonzero(right) > 0.95 * right.size
    left, right = np.unique(left[left > 0]), np.unique(right[right > 0])
    assert len(left) == len(right) == 1
    return left[0], right[0]


@pytest.mark.parametrize('numpy_only', [False, True])
@pytest.mark.parametrize('rise', [0.05, 0.3])
def test_a_plane_parted_by_an_object_standing_on_it_is_one_region(rise, numpy_only, monkeypatch):
    # a box 5 cm or 30 cm tall standing on the plane hides it across the whole image height
    monkeypatch.setattr(switch, 'NUMPY_ONLY', numpy_only)
    left, right = _pieces(_halves_across(slice(None), rise, 8))
    assert left == right
    left, right = _pieces(_halves_across(slice(None), rise, 0))
    assert left != right  # off: today's merge keeps the two


@pytest.mark.parametrize('rise', [-0.2, -0.03, -0.012])
def test_a_hole_or_step_down_between_two_pieces_of_one_height_keeps_them_apart(rise):
    # the floor 20 cm down between two boxes of one height, a 3 cm or a 12 mm step down
    left, right = _pieces(_halves_across(slice(None), rise, 8))
    assert left != right


def test_the_side_of_an_occluder_follows_the_viewpoint():
    # seen from below the plane (a shelf board's underside), a band above it is behind it
    above = np.array([0.27, 0.12, 1.0])
    below = np.array([0.27, 0.12, -1.0])
    assert len(set(_pieces(_halves_across(slice(None), 0.05, 8, above)))) == 1
    assert len(set(_pieces(_halves_across(slice(None), 0.05, 8, below)))) == 2
    assert len(set(_pieces(_halves_across(slice(None), -0.05, 8, below)))) == 1


def test_a_narrow_rib_stays_with_the_crack_test():
    # a band within band_gap pixels is judged by the crack test alone, occluders or not
    rng = np.random.default_rng(8)
    planes, depth = level_grid(40, 90, 0.002, rng)
    mask = np.ones(depth.shape, bool)
    band = np.zeros(depth.shape, bool)
    band[:, 43:46] = True
    labels = np.where(planes[0] < planes[0][0, 45], 1, 2).astype(np.int32)
    labels[band] = 0
    planes[2][band] += 0.03
    noise = estimate_noise(planes, depth, mask)
    refined = refine_labels(planes, labels, depth, noise, RegionFilterConfig(occluder_gap=8),
                            20, mask)
    assert len(np.unique(refined[refined > 0])) == 2


def test_a_gently_curved_top_passes_the_bending_test_a_ball_of_the_same_noise_does_not():
    """The bending test rejects what curves like a ball or a can, not a flat top's slight bow."""
    rng = np.random.default_rng(12)
    rows, cols = 40, 40
    planes, depth = level_grid(rows, cols, 0.001, rng)
    x, y = planes[0] - planes[0].mean(), planes[1] - planes[1].mean()
    labels = np.ones(depth.shape, np.int32)
    index = np.arange(rows * cols).reshape(rows, cols)
    noise = estimate_noise(planes, depth, np.ones(depth.shape, bool))
    config = RegionFilterConfig(max_tilt=0.2, max_curvature=0.3)  # only the bending test
    verdicts = {}
    for radius in (0.4, 0.08):  # a bow of 2.5 1/m, a ball of 12.5 1/m
        bowed = planes.copy()
        bowed[2] = bowed[2] - (x ** 2 + y ** 2) / (2 * radius)
        regions, candidates = describe_regions(bowed, labels, index, config, noise, depth)
        assert candidates[0].bend == pytest.approx(1.0 / radius, rel=0.2)
        assert candidates[0].bend > config.bend_sigmas * candidates[0].bend_error  # significant
        verdicts[radius] = candidates[0].reason
    assert verdicts == {0.4: '', 0.08: 'bent'}
