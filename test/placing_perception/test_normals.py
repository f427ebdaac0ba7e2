# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Normals on analytic planes and spheres under random rotations; no smoothing across edges."""

from __future__ import annotations

import numpy as np
from placing_perception.errors import ConfigError
from placing_perception.normals import estimate_normals, NoiseEstimate, NormalConfig
import pytest
from scipy.spatial.transform import Rotation

H, W = 90, 120
FOCAL = 170.0  # about a D435 at 1280 px decimated by 4


def camera_rays() -> np.ndarray:
    u = (np.arange(W) + 0.5 - W / 2) / FOCAL
    v = (np.arange(H) + 0.5 - H / 2) / FOCAL
    rays = np.ones((H, W, 3))
    rays[..., 0] = u[None, :]
    rays[..., 1] = v[:, None]
    return rays


def as_planes(points: np.ndarray, rotation: Rotation):
    """Rotate an optical-frame (H, W, 3) cloud into some world frame; return planes, depth."""
    depth = points[..., 2].astype(np.float32)
    world = rotation.apply(points.reshape(-1, 3)).reshape(H, W, 3)
    return np.ascontiguousarray(world.transpose(2, 0, 1), dtype=np.float32), depth


def angle_to(normals: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """Angle [rad] between (3, N) normals and (3, N) expected unit vectors."""
    normals = normals.astype(np.float64)
    expected = np.broadcast_to(expected, normals.shape)
    sine = np.linalg.norm(np.cross(normals, expected, axis=0), axis=0)
    return np.arctan2(sine, np.sum(normals * expected, axis=0))


@pytest.mark.parametrize('seed', range(4))
def test_plane_under_random_rotation(seed):
    """A plane seen at up to 40 degrees from the optical axis, in a randomly rotated frame."""
    rng = np.random.default_rng(seed)
    rotation = Rotation.random(random_state=seed)
    tilt, azimuth = rng.uniform(0.0, np.radians(40)), rng.uniform(-np.pi, np.pi)
    normal = np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth),
                       -np.cos(tilt)])
    point = np.array([0.0, 0.0, rng.uniform(0.5, 1.2)])
    rays = camera_rays()
    t = (normal @ point) / (rays @ normal)
    planes, depth = as_planes(rays * t[..., None], rotation)
    mask = (t > 0.2) & (t < 3.0)
    field = estimate_normals(planes, mask, np.where(mask, depth, 0), rotation.apply([0, 0, 0]))
    assert field.valid.mean() > 0.85
    expected = rotation.apply(normal)
    error = angle_to(field.normals[:, field.valid], expected[:, None])
    assert error.max() < 1e-3


@pytest.mark.parametrize('seed', range(3))
def test_sphere_normals_are_radial(seed):
    rotation = Rotation.random(random_state=100 + seed)
    center = np.array([0.02, -0.03, 0.9])
    radius = 0.35
    rays = camera_rays()
    a = np.sum(rays * rays, axis=-1)
    b = -2 * rays @ center
    c = center @ center - radius ** 2
    disc = b * b - 4 * a * c
    hit = disc > 0
    t = np.where(hit, (-b - np.sqrt(np.where(hit, disc, 0))) / (2 * a), 0)
    points = rays * t[..., None]
    planes, depth = as_planes(points, rotation)
    field = estimate_normals(planes, hit, np.where(hit, depth, 0), rotation.apply([0, 0, 0]),
                             NormalConfig(window_radius=2, depth_dependent=False))
    radial = (points - center) / radius
    expected = rotation.apply(radial.reshape(-1, 3)).reshape(H, W, 3).transpose(2, 0, 1)
    view = -points / np.maximum(np.linalg.norm(points, axis=-1, keepdims=True), 1e-9)
    facing = hit & (np.sum(radial * view, axis=-1) > np.cos(np.radians(40)))
    assert field.valid[facing].mean() > 0.9
    error = angle_to(field.normals[:, field.valid], expected[:, field.valid])
    # a window of radius 2 on a curved surface: a small bias, largest towards the silhouette
    assert np.median(error) < 0.01 and np.percentile(error, 95) < 0.03


def test_no_smoothing_across_a_depth_edge():
    """A horizontal floor with a 5 cm step: every normal stays exactly vertical."""
    rays = camera_rays()
    depth = np.full((H, W), 0.9)
    depth[:, W // 2:] = 0.85
    points = rays * depth[..., None]
    planes = np.ascontiguousarray(points.transpose(2, 0, 1), dtype=np.float32)
    mask = np.ones((H, W), bool)
    config = NormalConfig(window_radius=4, depth_dependent=False, max_radius=4)
    field = estimate_normals(planes, mask, depth.astype(np.float32), np.zeros(3), config)
    expected = np.array([0.0, 0.0, -1.0])[:, None]
    error = angle_to(field.normals[:, field.valid], expected)
    assert error.max() < 1e-4
    # the window shrinks next to the edge (radius 1 two pixels away), the edge pixels have none
    assert not field.valid[10:-10, W // 2 - 1:W // 2 + 1].any()
    assert field.radius[20, W // 2 - 3] == 1 and field.radius[20, W // 2 - 7] == 4
    # the same step without edge detection (huge threshold) does tilt the nearby normals
    blind = estimate_normals(planes, mask, depth.astype(np.float32), np.zeros(3),
                             NormalConfig(window_radius=4, depth_dependent=False,
                                          depth_change_factor=100.0, min_depth_change=1.0))
    assert angle_to(blind.normals[:, blind.valid], expected).max() > 0.1


def test_depth_dependent_radius_and_holes():
    rays = camera_rays()
    depth = np.full((H, W), 0.4)
    depth[:, W // 2:] = 1.5
    points = rays * depth[..., None]
    planes = np.ascontiguousarray(points.transpose(2, 0, 1), dtype=np.float32)
    mask = np.ones((H, W), bool)
    mask[40:44, 80:84] = False
    field = estimate_normals(planes, mask, np.where(mask, depth, 0).astype(np.float32),
                             np.zeros(3), NormalConfig(window_radius=3, max_radius=4,
                                                       fill_holes=False))
    # r = 3 * z / 1 m: 1.2 -> 1 at 0.4 m, 4.5 -> 4 (max_radius) at 1.5 m
    assert field.radius[20, 20] == 1 and field.radius[20, 100] == 4
    # next to the hole: its neighbours are edge pixels; the window must not reach them
    assert [int(r) for r in field.radius[42, 74:79]] == [4, 3, 2, 1, 0]
    assert not field.valid[39:45, 78:86].any() and not field.valid[0].any()
    assert np.all(field.normals[:, ~field.valid] == 0)


def test_isolated_dropouts_are_filled_for_the_windows_only():
    rays = camera_rays()
    depth = np.full((H, W), 1.0)
    points = rays * depth[..., None]
    planes = np.ascontiguousarray(points.transpose(2, 0, 1), dtype=np.float32)
    mask = np.ones((H, W), bool)
    mask[20:70:6, 20:100:6] = False  # a lattice of single-pixel dropouts
    args = (planes, mask, np.where(mask, depth, 0).astype(np.float32), np.zeros(3))
    plain = estimate_normals(*args, NormalConfig(fill_holes=False))
    filled = estimate_normals(*args, NormalConfig())
    inside = np.zeros((H, W), bool)
    inside[20:70, 20:100] = True
    assert filled.valid[inside & mask].mean() > 0.99 > 0.5 > plain.valid[inside & mask].mean()
    assert not filled.valid[~mask].any()  # a dropout gets no normal itself
    assert np.allclose(np.abs(filled.normals[2][inside & mask]), 1.0, atol=1e-3)
    # a step next to a dropout is not bridged: pixels across it keep no normal
    step = depth.copy()
    step[:, W // 2:] = 1.2
    points = rays * step[..., None]
    planes = np.ascontiguousarray(points.transpose(2, 0, 1), dtype=np.float32)
    mask = np.ones((H, W), bool)
    mask[50, W // 2] = False
    field = estimate_normals(planes, mask, np.where(mask, step, 0).astype(np.float32),
                             np.zeros(3), NormalConfig())
    assert not field.valid[50, W // 2 - 1:W // 2 + 2].any()


SPARSE = NormalConfig(sparse_min_points=6)


def level_plane(depth: float = 0.45):
    """Return a plane facing the camera at depth [m]: (3, H, W) planes, (H, W) depth."""
    points = camera_rays() * depth
    return np.ascontiguousarray(points.transpose(2, 0, 1), dtype=np.float32), \
        points[..., 2].astype(np.float32)


def test_a_lace_of_points_gets_normals():
    """40 % of a noisy plane seen, a fifth of that through to 0.3 m behind, the rest no depth."""
    rng = np.random.default_rng(7)
    rays = camera_rays()
    seen = rng.random((H, W)) < 0.4
    through = seen & (rng.random((H, W)) < 0.2)
    depth = np.where(through, 0.75, 0.45) + rng.normal(0.0, 0.0005, (H, W))
    points = rays * depth[..., None]
    planes = np.ascontiguousarray(points.transpose(2, 0, 1), dtype=np.float32)
    depth = np.where(seen, depth, 0).astype(np.float32)
    # the plane's own noise (estimate_noise would also count the pairs across the lace)
    noise = NoiseEstimate(0.0005 * np.sqrt(2) / 0.45 ** 2, 1000, np.pi / 4 / FOCAL)
    on_plane = seen & ~through
    on_plane[:4], on_plane[-4:], on_plane[:, :4], on_plane[:, -4:] = False, False, False, False
    lace = estimate_normals(planes, seen, depth, np.zeros(3), SPARSE, noise)
    blind = estimate_normals(planes, seen, depth, np.zeros(3), NormalConfig(), noise)
    assert blind.valid[on_plane].mean() < 0.1
    assert lace.valid[on_plane].mean() > 0.5
    facing = angle_to(lace.normals[:, lace.valid & on_plane], np.array([0.0, 0.0, -1.0])[:, None])
    assert np.percentile(facing, 95) < 0.3
    # its radius is the sparse window's: R = max(rint(2.5 * 0.45), sparse_radius 2)
    assert np.all(lace.radius[lace.valid & ~blind.valid] == 2)


def test_sparse_normals_never_mix_two_heights():
    """A 5 cm step with dropouts: more normals, every one exactly its own side's."""
    rng = np.random.default_rng(3)
    rays = camera_rays()
    depth = np.where(np.arange(W)[None, :] < W // 2, 0.9, 0.85) * np.ones((H, 1))
    points = rays * depth[..., None]
    planes = np.ascontiguousarray(points.transpose(2, 0, 1), dtype=np.float32)
    mask = rng.random((H, W)) > 0.1
    depth = np.where(mask, depth, 0).astype(np.float32)
    noise = NoiseEstimate(0.003, 1000, 1.0 / FOCAL)
    field = estimate_normals(planes, mask, depth, np.zeros(3), SPARSE, noise)
    blind = estimate_normals(planes, mask, depth, np.zeros(3), NormalConfig(), noise)
    assert field.valid.sum() > blind.valid.sum() + 100
    assert np.array_equal(field.normals[:, blind.valid], blind.normals[:, blind.valid])
    error = angle_to(field.normals[:, field.valid], np.array([0.0, 0.0, -1.0])[:, None])
    assert error.max() < 1e-3


def test_a_strip_narrower_than_a_window_gets_no_sparse_normal():
    """Corridors of a plane 3 and 9 pixels wide between dropouts (R = 2 at 0.45 m)."""
    planes, depth = level_plane()
    mask = np.zeros((H, W), bool)
    mask[10:80, 20:23] = True
    mask[10:80, 60:69] = True
    noise = NoiseEstimate(0.003, 1000, 1.0 / FOCAL)
    field = estimate_normals(planes, mask, np.where(mask, depth, 0), np.zeros(3), SPARSE, noise)
    assert not field.valid[:, 20:23].any()
    assert field.valid[12:78, 62:67].all()


def test_empty_and_config_errors():
    planes = np.zeros((3, 5, 5), np.float32)
    field = estimate_normals(planes, np.zeros((5, 5), bool), np.zeros((5, 5)), np.zeros(3))
    assert not field.valid.any()
    with pytest.raises(ConfigError):
        NormalConfig(window_radius=0)
    with pytest.raises(ConfigError):
        NormalConfig(depth_change_factor=0)
    with pytest.raises(ConfigError):
        NormalConfig(sparse_min_points=3)
