# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The accepted regions' support points carry their surface's height, not their noise."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from placing_perception.errors import ConfigError
from placing_perception.pipeline import _support_cloud, PerceptionConfig
from placing_perception.regions import switch
from placing_perception.regions.config import RegionFilterConfig
from placing_perception.regions.surface import smooth_support_heights
import pytest


def _tilted_plane(rng, shape=(40, 60), pitch=0.006, noise=0.004, slope=(0.03, -0.02)):
    """Return (3, H, W) float32 planes of a tilted noisy plane and its noise-free heights."""
    rows, cols = np.mgrid[:shape[0], :shape[1]].astype(np.float64) * pitch
    truth = 0.2 + slope[0] * cols + slope[1] * rows
    z = truth + rng.normal(0.0, noise, shape)
    return np.stack([cols, rows, z]).astype(np.float32), truth


def _smoothed(planes, labels, accepted, radius):
    mask = np.ones(labels.shape, bool)
    support, index = _support_cloud(planes, mask)
    measured = support.copy()
    return measured, smooth_support_heights(support, planes, labels, index, accepted, radius)


def test_kernel_equals_numpy(monkeypatch):
    rng = np.random.default_rng(3)
    planes, _ = _tilted_plane(rng)
    labels = rng.integers(0, 5, size=planes.shape[1:]).astype(np.int32)
    labels[10:30, 5:40] = 2  # a block of one label among scattered ones
    for radius in (1, 2, 4):
        _, compiled = _smoothed(planes, labels, [1, 2, 4], radius)
        monkeypatch.setattr(switch, 'NUMPY_ONLY', True)
        _, reference = _smoothed(planes, labels, [1, 2, 4], radius)
        monkeypatch.setattr(switch, 'NUMPY_ONLY', False)
        np.testing.assert_array_equal(compiled, reference)


def test_noise_falls_and_the_plane_stays():
    rng = np.random.default_rng(7)
    planes, truth = _tilted_plane(rng)
    labels = np.ones(planes.shape[1:], np.int32)
    measured, smoothed = _smoothed(planes, labels, [1], 2)
    error_measured = measured[:, 2] - truth.ravel()
    error_smoothed = smoothed[:, 2] - truth.ravel()
    # 25 independent samples in the window: a fifth of the noise inside, more at the rims
    assert np.std(error_smoothed) < 0.4 * np.std(error_measured)
    # unbiased on a tilted plane, also at the rims where the window is one-sided
    rims = np.zeros(labels.shape, bool)
    rims[:2], rims[-2:], rims[:, :2], rims[:, -2:] = True, True, True, True
    assert abs(np.mean(error_smoothed[rims.ravel()])) < 0.0005
    # the highest of the points, which the planner's release height follows, comes down
    assert smoothed[:, 2].max() - truth.max() < 0.5 * (measured[:, 2].max() - truth.max())
    np.testing.assert_array_equal(smoothed[:, :2], measured[:, :2])


def test_only_accepted_regions_change_and_labels_do_not_mix():
    rng = np.random.default_rng(11)
    planes, _ = _tilted_plane(rng, slope=(0.0, 0.0))
    planes[2, :, 30:] += 0.05  # a step: the right half is another surface
    labels = np.zeros(planes.shape[1:], np.int32)
    labels[:, 2:29] = 1
    labels[:, 31:58] = 2
    labels[:, 58:] = 3  # a rejected region
    measured, smoothed = _smoothed(planes, labels, [1, 2], 3)
    flat = labels.ravel()
    np.testing.assert_array_equal(smoothed[flat == 0], measured[flat == 0])
    np.testing.assert_array_equal(smoothed[flat == 3], measured[flat == 3])
    # next to the step each region keeps its own level (a window across it would mix 5 cm)
    left = smoothed[(flat == 1), 2].reshape(40, -1)[:, -1]
    right = smoothed[(flat == 2), 2].reshape(40, -1)[:, 0]
    assert abs(np.mean(left) - 0.2) < 0.002 and abs(np.mean(right) - 0.25) < 0.002


def test_off_and_no_regions_leave_the_points():
    rng = np.random.default_rng(2)
    planes, _ = _tilted_plane(rng)
    labels = np.ones(planes.shape[1:], np.int32)
    measured, smoothed = _smoothed(planes, labels, [1], 0)
    np.testing.assert_array_equal(smoothed, measured)
    measured, smoothed = _smoothed(planes, labels, [], 2)
    np.testing.assert_array_equal(smoothed, measured)


def test_setting_is_checked():
    with pytest.raises(ConfigError, match='support_smoothing'):
        RegionFilterConfig(support_smoothing=-1)
    with pytest.raises(ConfigError, match='support_smoothing'):
        RegionFilterConfig(support_smoothing=1.5)
    config = PerceptionConfig()
    assert replace(config.regions, support_smoothing=0).support_smoothing == 0
