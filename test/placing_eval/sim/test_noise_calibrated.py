# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The D435 model calibrated to the real captures, measured like the captures."""

from __future__ import annotations

import numpy as np
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.noise import (CALIBRATED, calibrated_config, D435NoiseConfig, depth_rms,
                                    DETREND_RETAINED, detrended_residual, MEASURED_D435,
                                    MEASURED_LAGS, row_correlation, smooth_field)
from placing_eval.sim.render import D435Simulator, SceneRenderer
import pytest

CAMERA = CameraModel(1280, 720)


def test_amplitude_matches_every_capture_within_15_percent():
    for _, f_px, depth, rms, _ in MEASURED_D435:
        model = float(depth_rms(depth, f_px, CALIBRATED)) * DETREND_RETAINED
        assert model == pytest.approx(rms, rel=0.15)
    # about three times Intel's formula at the captures' depths
    ratio = depth_rms(0.48, 631.55, CALIBRATED) / depth_rms(0.48, 631.55, D435NoiseConfig())
    assert 2.5 < ratio < 4.0


def test_noise_scale_scales_the_rms():
    assert depth_rms(1.0, 600.0, calibrated_config(2.0)) == pytest.approx(
        2.0 * depth_rms(1.0, 600.0, CALIBRATED))


def test_rendered_floor_measured_like_the_captures(floor_scene, down_pose, rng):
    depth = 0.474
    renderer = SceneRenderer(floor_scene(depth), CAMERA, down_pose,
                             calibrated_config(stereo_shadow=False))
    frame = D435Simulator(renderer, rng).next_frame()
    error = np.where(frame.valid, frame.xyz[..., 2] - depth, np.nan)
    residual = detrended_residual(error, frame.valid)
    rms = float(np.sqrt(np.nanmean(residual ** 2)))
    expected = float(depth_rms(depth, CAMERA.fx, CALIBRATED)) * DETREND_RETAINED
    assert rms == pytest.approx(expected, rel=0.15)
    measured = np.mean([row[4] for row in MEASURED_D435], axis=0)
    model = row_correlation(residual, MEASURED_LAGS)
    assert np.all(np.abs(model - measured) < 0.25)
    assert model[2] > 0.5 and model[-1] < 0.3  # correlated over a few pixels, not over 16


def test_detrend_retained_share(rng):
    shape = (720, 1280)
    config = CALIBRATED
    field = (np.sqrt(config.white_share) * rng.standard_normal(shape) + np.sqrt(
        1 - config.white_share) * (np.sqrt(config.static_share) * smooth_field(
            rng, shape, config.static_sigma_px) + np.sqrt(1 - config.static_share)
        * smooth_field(rng, shape, config.dynamic_sigma_px)))
    kept = float(np.nanstd(detrended_residual(field, np.ones(shape, bool))))
    assert kept == pytest.approx(DETREND_RETAINED, abs=0.04)
