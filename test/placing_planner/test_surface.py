# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The support check sees each region's smoothed surface, not its noise."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from placing_planner.errors import ConfigError
from placing_planner.planner import DEFAULT_PLANNER_FILE, load_planner_config
from placing_planner.support import SupportChecker, SupportConfig
from placing_planner.surface import region_planes, surface_points, surface_points_numpy
import pytest


def _floor(rng, step=0.007, noise=0.004, slope=(0.02, -0.03), size=(0.4, 0.3), height=0.0):
    """Return (P, 3) points of a noisy tilted plane and their noise-free heights."""
    xs, ys = np.meshgrid(np.arange(0.0, size[0], step), np.arange(0.0, size[1], step))
    x, y = xs.ravel(), ys.ravel()
    truth = height + slope[0] * x + slope[1] * y
    return np.column_stack([x, y, truth + rng.normal(0.0, noise, x.size)]), truth


def _region(indices):
    return SimpleNamespace(point_indices=np.asarray(indices, np.uint32))


def test_kernel_equals_brute_force():
    rng = np.random.default_rng(5)
    points = rng.uniform([0.0, 0.0, 0.0], [0.3, 0.2, 0.05], size=(900, 3))
    points[::97] = np.nan
    order = rng.permutation(len(points))
    regions = (_region(order[:300]), _region(order[300:310]), _region(order[310:312]),
               _region(order[312:700]))
    for radius in (0.01, 0.03):
        np.testing.assert_allclose(surface_points(points, regions, radius),
                                   surface_points_numpy(points, regions, radius),
                                   rtol=0, atol=1e-12)


def test_noise_falls_and_the_plane_stays():
    rng = np.random.default_rng(7)
    points, truth = _floor(rng)
    smoothed = surface_points(points, (_region(np.arange(len(points))),), 0.015)
    measured_error, smoothed_error = points[:, 2] - truth, smoothed[:, 2] - truth
    assert np.std(smoothed_error) < 0.4 * np.std(measured_error)
    # unbiased on a tilted plane, at its rims too, where the disk is one-sided
    rim = ((points[:, 0] < 0.01) | (points[:, 0] > 0.38) | (points[:, 1] < 0.01)
           | (points[:, 1] > 0.28))
    assert abs(np.mean(smoothed_error[rim])) < 0.0005
    np.testing.assert_array_equal(smoothed[:, :2], points[:, :2])


def test_regions_do_not_mix_and_other_points_stay():
    rng = np.random.default_rng(9)
    low, _ = _floor(rng, slope=(0.0, 0.0), size=(0.2, 0.3))
    high, _ = _floor(rng, slope=(0.0, 0.0), size=(0.2, 0.3), height=0.05)
    high[:, 0] += 0.2  # a step at x = 0.2: a box top beside the floor
    loose = rng.uniform([0.0, 0.0, 0.0], [0.4, 0.3, 0.1], size=(50, 3))
    points = np.vstack([low, high, loose])
    regions = (_region(np.arange(len(low))), _region(len(low) + np.arange(len(high))))
    smoothed = surface_points(points, regions, 0.02)
    np.testing.assert_array_equal(smoothed[-50:], points[-50:])
    edge_low = smoothed[:len(low)][low[:, 0] > 0.19]
    edge_high = smoothed[len(low):len(low) + len(high)][high[:, 0] < 0.21]
    assert abs(edge_low[:, 2].mean()) < 0.002 and abs(edge_high[:, 2].mean() - 0.05) < 0.002


def test_region_planes_fit_and_degenerate_regions():
    rng = np.random.default_rng(3)
    points, _ = _floor(rng, noise=0.0)
    owner = np.zeros(len(points), np.int64)
    owner[:2] = 1  # two points: only a mean height
    coefs = region_planes(points, owner, 3)
    np.testing.assert_allclose(coefs[0], [0.0, 0.02, -0.03], atol=1e-9)
    assert coefs[1, 1] == coefs[1, 2] == 0.0
    np.testing.assert_array_equal(coefs[2], [0.0, 0.0, 0.0])


def test_the_release_over_a_noisy_floor_comes_down():
    rng = np.random.default_rng(11)
    points, _ = _floor(rng, slope=(0.0, 0.0), noise=0.005, size=(0.6, 0.5))
    regions = (_region(np.arange(len(points))),)
    face = np.array([[0.1, 0.1], [0.36, 0.1], [0.36, 0.305], [0.1, 0.305]])
    raw = SupportChecker(points).release_height(face, 0.0, 0.03)
    smoothed = SupportChecker(surface_points(points, regions, 0.015)).release_height(
        face, 0.0, 0.03)
    assert raw > 0.005  # more than a noise RMS above the floor
    assert smoothed < 0.5 * raw


def test_smoothing_setting():
    assert SupportConfig().smoothing == pytest.approx(0.015)
    assert load_planner_config(DEFAULT_PLANNER_FILE).support.smoothing == pytest.approx(0.015)
    with pytest.raises(ConfigError, match='smoothing'):
        SupportConfig(smoothing=-0.01)
    points = np.zeros((4, 3))
    np.testing.assert_array_equal(surface_points(points, (_region([0, 1]),), 0.0), points)
    np.testing.assert_array_equal(surface_points(points, (), 0.02), points)
