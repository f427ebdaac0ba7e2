# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Decimation: the thesis's subsampling, and the block median/mean against rs.decimation_filter."""

from __future__ import annotations

import numpy as np
from placing_perception.decimation import decimate_depth, decimate_xyz, DecimationConfig
from placing_perception.errors import ConfigError
import pytest

H, W = 48, 64


def noisy_depth_units(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    image = rng.normal(900.0, 40.0, (height, width))
    image[:, : width // 3] = rng.normal(500.0, 5.0, (height, width // 3))
    image[rng.random((height, width)) < 0.35] = 0
    image[:8, :8] = 0
    return np.clip(np.rint(image), 0, 65535).astype(np.uint16)


@pytest.mark.parametrize('factor', [2, 3, 4, 5, 8])
def test_block_filter_matches_librealsense(software_depth_camera, factor):
    rs = pytest.importorskip('pyrealsense2')
    width, height = 80, 60
    camera = software_depth_camera(width, height)
    oracle = rs.decimation_filter()
    oracle.set_option(rs.option.filter_magnitude, factor)
    config = DecimationConfig(factor=factor, method='librealsense')
    rng = np.random.default_rng(factor)
    for _ in range(3):
        image = noisy_depth_units(rng, height, width)
        frame = oracle.process(camera.push(image))
        expected = np.asanyarray(frame.get_data()).astype(np.int64)
        got = decimate_depth(image.astype(np.float32) * np.float32(0.001), config)
        h, w = got.shape
        assert (h, w) == (height // factor, width // factor)
        assert expected.shape[0] >= h and expected.shape[1] >= w
        assert np.all(expected[h:] == 0) and np.all(expected[:, w:] == 0)
        got_units = got / 0.001
        assert np.array_equal(got_units > 0, expected[:h, :w] > 0)
        assert np.abs(got_units - expected[:h, :w]).max() <= 1.0


def test_subsampling_keeps_every_dth_pixel_and_is_a_view():
    rng = np.random.default_rng(0)
    xyz = rng.random((H + 2, W + 1, 3)).astype(np.float32)
    valid = rng.random((H + 2, W + 1)) > 0.2
    out, out_valid = decimate_xyz(xyz, valid, DecimationConfig(factor=4))
    assert out.shape == (13, 17, 3) and out_valid.shape == (13, 17)
    assert np.shares_memory(out, xyz)
    assert np.array_equal(out[3, 5], xyz[12, 20]) and out_valid[3, 5] == valid[12, 20]


def test_cloud_median_picks_a_measured_point_and_mean_averages():
    rng = np.random.default_rng(2)
    xyz = rng.random((H, W, 3)).astype(np.float32) + 0.5
    valid = rng.random((H, W)) > 0.3
    median, median_valid = decimate_xyz(xyz, valid, DecimationConfig(2, 'librealsense'))
    block = xyz[:2, :2].reshape(4, 3)[valid[:2, :2].reshape(4)]
    if len(block):
        assert any(np.array_equal(median[0, 0], p) for p in block)
    mean, mean_valid = decimate_xyz(xyz, valid, DecimationConfig(4, 'librealsense'))
    block = xyz[4:8, 8:12].reshape(16, 3)[valid[4:8, 8:12].reshape(16)]
    assert np.allclose(mean[1, 2], block.mean(axis=0), atol=1e-6)
    depth = np.where(valid, xyz[..., 2], 0)
    assert np.allclose(decimate_depth(depth, DecimationConfig(4, 'librealsense')),
                       np.where(mean_valid, mean[..., 2], 0), atol=1e-6)


def test_config_validation():
    with pytest.raises(ConfigError):
        DecimationConfig(factor=0)
    with pytest.raises(ConfigError):
        DecimationConfig(method='voxel')
