# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""HoPE region growing on synthetic height fields seen from above."""

from __future__ import annotations

import numpy as np
from placing_perception.errors import ConfigError
from placing_perception.hope import grow_regions, HopeConfig
from placing_perception.normals import estimate_normals
import pytest

SPACING = 0.005  # [m] grid step, like a D435 at 1280 px decimated by 4 at 0.85 m
CAMERA_HEIGHT = 0.85


def height_field(z: np.ndarray):
    """Planes, mask and optical depth of a height field z (H, W) on a regular xy grid."""
    rows, cols = z.shape
    x, y = np.meshgrid(np.arange(rows) * SPACING, np.arange(cols) * SPACING, indexing='ij')
    planes = np.stack([x, y, z]).astype(np.float32)
    depth = (CAMERA_HEIGHT - z).astype(np.float32)
    return planes, np.ones(z.shape, bool), depth


def segment(z: np.ndarray, config: HopeConfig | None = None):
    planes, mask, depth = height_field(z)
    viewpoint = [planes[0].mean(), planes[1].mean(), CAMERA_HEIGHT]
    normals = estimate_normals(planes, mask, depth, viewpoint)
    return grow_regions(planes, normals, config), normals


@pytest.mark.parametrize('step, joined', [(0.003, True), (0.006, False), (0.03, False)])
def test_steps_join_or_split(step, joined):
    z = np.zeros((60, 80))
    z[:, 40:] = step
    result, _ = segment(z)
    left, right = result.labels[30, 10], result.labels[30, 70]
    assert left > 0 and right > 0
    assert (left == right) == joined
    assert result.count == (1 if joined else 2)


def test_every_region_is_a_connected_component():
    """Three plateaus and a ramp steeper than theta_max: plateaus apart, the ramp no region."""
    z = np.zeros((60, 120))
    z[:, 40:80] = np.arange(40)[None, :] * SPACING * np.tan(0.7)
    z[:, 80:] = z[0, 79] + 0.05
    z[20:40, 5:25] = 0.1
    result, normals = segment(z)
    labels = result.labels
    assert labels[30, 10] != labels[5, 10] and labels[5, 10] == labels[55, 30]
    assert not labels[:, 50:70].any()
    assert labels[30, 100] > 0 and labels[30, 100] not in (labels[30, 10], labels[5, 10])
    assert result.count == 3
    for k in range(1, result.count + 1):
        assert result.sizes[k] == np.count_nonzero(labels == k) >= HopeConfig().min_points


def test_normal_gate_and_small_regions():
    z = np.zeros((40, 40))
    z[18:21, 18:21] = 0.05
    result, normals = segment(z, HopeConfig(min_points=20))
    assert result.count == 1 and result.labels[18:21, 18:21].max() == 0
    tilted, _ = segment(np.arange(40)[None, :].repeat(40, 0) * SPACING * np.tan(0.6))
    assert tilted.count == 0 and not tilted.horizontal.any()
    gentle, _ = segment(np.arange(40)[None, :].repeat(40, 0) * SPACING * np.tan(0.2))
    assert gentle.count == 1
    ramp = np.arange(40)[None, :].repeat(40, 0) * SPACING * np.tan(0.4)
    assert segment(ramp)[0].count == 0  # above the default theta_max of 0.28 rad
    assert segment(ramp, HopeConfig(theta_max=0.531))[0].count == 1


def test_eight_connectivity_joins_diagonals():
    z = np.zeros((60, 60))
    z[:, 30:] = 0.05
    z[:30, :30] = 0.0
    base, _ = segment(z, HopeConfig(connectivity=4))
    eight, _ = segment(z, HopeConfig(connectivity=8))
    assert base.count == eight.count == 2
    assert np.array_equal(base.labels > 0, eight.labels > 0)
    # a chain of diagonal neighbours only: 41 regions with 4-, one with 8-connectivity
    planes, mask, depth = height_field(np.zeros((41, 41)))
    normals = estimate_normals(planes, mask, depth, [0.1, 0.1, CAMERA_HEIGHT])
    normals.valid[...] = np.eye(41, dtype=bool)
    normals.normals[2][...] = 1.0
    four = grow_regions(planes, normals, HopeConfig(min_points=1, connectivity=4))
    eight = grow_regions(planes, normals, HopeConfig(min_points=1, connectivity=8))
    assert four.count == 41 and eight.count == 1


def test_config_validation():
    with pytest.raises(ConfigError):
        HopeConfig(connectivity=6)
    with pytest.raises(ConfigError):
        HopeConfig(dz_max=0)
    with pytest.raises(ConfigError):
        HopeConfig(theta_max=2.0)
