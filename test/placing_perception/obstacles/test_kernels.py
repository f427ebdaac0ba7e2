# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The obstacle map's compiled kernels equal their numpy twins."""

from __future__ import annotations

import numpy as np
from placing_common.cell import Container
from placing_perception import obstacles
from placing_perception.normals import NoiseEstimate
from placing_perception.obstacles.caps import (_absorb_near, _absorb_numpy, _owned_residuals,
                                               _plane_fits, _window_means as cap_window_means,
                                               _window_offsets, owned_residuals_numpy,
                                               plane_fits_numpy, plane_heights_numpy)
from placing_perception.obstacles.reference import estimate_obstacles_numpy
import pytest
from scipy.ndimage import uniform_filter


def test_absorb_kernel_joins_as_numpy(random_planes_and_labels):
    rng = np.random.default_rng(7)
    planes, labels = random_planes_and_labels(7, 5)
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
    _absorb_near(compiled, mask, x, y, z, coefs, spread, _window_offsets(config.absorb_pixels),
                 config.absorb_sigmas)
    assert 0 < np.count_nonzero(reference != owner) < np.count_nonzero((owner == 0) & mask.ravel())
    np.testing.assert_array_equal(compiled, reference)


@pytest.mark.parametrize('size', [1, 3, 5, 6])
def test_window_means_kernel_equals_uniform_filter(size, random_planes_and_labels):
    planes, labels = random_planes_and_labels(16, 4)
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


def test_plane_fits_kernel_equals_numpy(random_planes_and_labels):
    planes, labels = random_planes_and_labels(10, 9)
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


def test_residual_kernel_equals_numpy(random_planes_and_labels):
    planes, labels = random_planes_and_labels(12, 7)
    planes[2, 5, 5] = np.nan  # an invalid point outside every region
    labels[5, 5] = 0
    x, y, z = (planes[i].ravel() for i in range(3))
    owner = labels.ravel().astype(np.int64)
    coefs = plane_fits_numpy(owner, x, y, z, 7)
    compiled = _owned_residuals(owner, x, y, z, coefs)
    for a, b in zip(compiled, owned_residuals_numpy(owner, x, y, z, coefs)):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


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
