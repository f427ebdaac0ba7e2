# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""TemporalFilter against librealsense's rs.temporal_filter (exact oracle) and its own rules."""

from __future__ import annotations

import numpy as np
from placing_perception.errors import ConfigError
from placing_perception.temporal_filter import (persistence_table, TemporalFilter,
                                                TemporalFilterConfig)
import pytest

H, W = 24, 32


def synthetic_sequence(rng: np.random.Generator, frames: int) -> list[np.ndarray]:
    """Z16 frames [depth units]: noisy steps, a moving object (jumps) and flickering holes."""
    base = np.full((H, W), 850.0)
    base[:, W // 2:] = 600.0
    sequence = []
    for t in range(frames):
        image = base + rng.normal(0.0, 6.0, (H, W))
        image[4:10, (2 * t) % W:(2 * t) % W + 5] = 400.0 + rng.normal(0.0, 3.0)
        holes = rng.random((H, W)) < (0.15 + 0.35 * (t % 3 == 1))
        holes[18:, :4] = t % 2 == 0
        holes[:, 0] = t > frames // 2
        image[holes] = 0
        sequence.append(np.clip(np.rint(image), 0, 65535).astype(np.uint16))
    return sequence


SETTINGS = [(0.4, 20, 3), (0.1, 5, 1), (0.7, 50, 8), (0.25, 12, 0), (1.0, 20, 2),
            (0.5, 30, 4), (0.3, 20, 5), (0.6, 15, 6), (0.4, 25, 7)]


@pytest.mark.parametrize('alpha, delta, persistence', SETTINGS)
def test_matches_librealsense(software_depth_camera, alpha, delta, persistence):
    rs = pytest.importorskip('pyrealsense2')
    camera = software_depth_camera(W, H)
    oracle = rs.temporal_filter()
    oracle.set_option(rs.option.filter_smooth_alpha, alpha)
    oracle.set_option(rs.option.filter_smooth_delta, delta)
    oracle.set_option(rs.option.holes_fill, persistence)
    ours = TemporalFilter(TemporalFilterConfig(alpha=alpha, delta=delta, persistence=persistence))
    rng = np.random.default_rng(persistence)
    filled = 0
    for t, image in enumerate(synthetic_sequence(rng, 20)):
        expected = np.asanyarray(oracle.process(camera.push(image)).get_data()).astype(np.int64)
        got = ours.apply_depth(image.astype(np.float32) * np.float32(0.001))
        got_units = np.rint(got / 0.001).astype(np.int64)
        assert np.array_equal(got_units > 0, expected > 0), f'validity differs at frame {t}'
        assert np.abs(got_units - expected).max() <= 1, f'depth differs at frame {t}'
        filled += int(((image == 0) & (expected > 0)).sum())
    if persistence == 0:
        assert filled == 0
    else:
        assert filled > 0


def test_xyz_scales_along_the_ray_and_fills_holes():
    rng = np.random.default_rng(1)
    ray = np.stack(np.meshgrid(np.linspace(-0.5, 0.5, W), np.linspace(-0.3, 0.3, H)), axis=-1)
    tf_xyz = TemporalFilter()
    tf_depth = TemporalFilter()
    for t in range(8):
        depth = (0.8 + rng.normal(0.0, 0.003, (H, W))).astype(np.float32)
        depth[rng.random((H, W)) < 0.3] = 0
        xyz = np.concatenate([ray * depth[..., None], depth[..., None]], axis=-1)
        out, valid = tf_xyz.apply_xyz(xyz.astype(np.float32), depth > 0)
        expected_depth = tf_depth.apply_depth(depth)
        assert np.array_equal(valid, expected_depth > 0)
        assert np.allclose(out[..., 2], expected_depth, atol=1e-6)
        on_ray = out[valid][:, :2] / out[valid][:, 2:]
        assert np.allclose(on_ray, ray[valid], atol=1e-5)
        assert np.all(out[~valid] == 0)


def test_resolution_change_and_reset_start_over():
    tf = TemporalFilter()
    first = np.full((H, W), 0.8, np.float32)
    tf.apply_depth(first)
    second = np.full((H, W), 0.81, np.float32)
    smoothed = tf.apply_depth(second)
    assert np.allclose(smoothed, 0.804, atol=1e-6)
    other = np.full((H // 2, W), 0.81, np.float32)
    assert np.allclose(tf.apply_depth(other), 0.81)
    tf.reset()
    assert np.allclose(tf.apply_depth(second), 0.81)


def test_persistence_table_rules():
    table = persistence_table(3)
    assert table[0b0011] and table[0b1001] and not table[0b0001] and not table[0b10000]
    assert persistence_table(1)[255] and not persistence_table(1)[254]
    assert not persistence_table(0).any() and persistence_table(8).all()


@pytest.mark.parametrize('kwargs', [{'alpha': 1.5}, {'delta': 0}, {'persistence': 9},
                                    {'depth_unit': 0}, {'alpha': float('nan')}])
def test_config_rejects_bad_values(kwargs):
    with pytest.raises(ConfigError):
        TemporalFilterConfig(**kwargs)
