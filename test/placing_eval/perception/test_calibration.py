# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""theta_max from the sensor model: the tilt distribution behaves as the noise model says."""

from __future__ import annotations

import numpy as np
from placing_eval.perception.calibration import normal_tilt_distribution, TiltCalibrationConfig
from placing_eval.sim.synthetic import CameraModel, correlated_noise
from placing_perception.errors import ConfigError
import pytest

SMALL = CameraModel(width=640, height=360)


def tilt(rng_seed: int = 0, **kwargs):
    config = TiltCalibrationConfig(camera=kwargs.pop('camera', SMALL), **kwargs)
    return normal_tilt_distribution(config, np.random.default_rng(rng_seed))


def test_percentiles_follow_the_noise():
    base = tilt()
    values = [base.percentiles[p] for p in (90.0, 95.0, 99.0)]
    assert 0 < values[0] < values[1] < values[2] < 0.531
    assert base.theta_max == values[2] and base.valid_fraction > 0.5
    noisier = tilt(camera=CameraModel(width=640, height=360, subpixel=0.16))
    assert noisier.percentiles[90.0] > 1.5 * base.percentiles[90.0]
    averaged = tilt(frames=6)
    assert averaged.percentiles[90.0] < 0.8 * base.percentiles[90.0]
    exact = tilt(camera=CameraModel(width=640, height=360, subpixel=0.0, depth_unit=0.0))
    assert exact.percentiles[99.0] < 1e-3
    # the x and y components of the normals are centred (figure 3.10b)
    assert np.all(np.abs(base.components.mean(axis=0)) < 0.01)


def test_correlated_noise_is_unit_and_correlated():
    rng = np.random.default_rng(5)
    field = correlated_noise((256, 256), 3.0, rng)
    assert field.std() == pytest.approx(1.0) and abs(field.mean()) < 0.1
    neighbour = np.corrcoef(field[:, 1:].ravel(), field[:, :-1].ravel())[0, 1]
    assert neighbour > 0.9
    white = correlated_noise((256, 256), 0.0, rng)
    assert abs(np.corrcoef(white[:, 1:].ravel(), white[:, :-1].ravel())[0, 1]) < 0.05


def test_config_validation():
    with pytest.raises(ConfigError):
        TiltCalibrationConfig(frames=0)
