# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The D435 noise model on a plain floor: RMS, correlation, quantisation, range."""

from __future__ import annotations

import numpy as np
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.errors import SimConfigError
from placing_eval.sim.noise import D435NoiseConfig, depth_rms, min_depth, smooth_field
from placing_eval.sim.render import D435Simulator, SceneRenderer
import pytest


CAMERA = CameraModel()


def _errors(floor_scene, down_pose, rng, distance, frames=2, config=D435NoiseConfig()):
    renderer = SceneRenderer(floor_scene(distance), CAMERA, down_pose, config)
    simulator = D435Simulator(renderer, rng)
    out = []
    for _ in range(frames):
        frame = simulator.next_frame()
        error = np.where(frame.valid, frame.xyz[..., 2] - distance, np.nan)
        out.append(error)
    return np.array(out)


@pytest.mark.parametrize('distance', [1.0, 1.5])
def test_rms_on_a_flat_floor_matches_intels_formula(floor_scene, down_pose, rng, distance):
    errors = _errors(floor_scene, down_pose, rng, distance)
    model = float(depth_rms(distance, CAMERA.fx, D435NoiseConfig()))
    for error in errors:
        valid = np.isfinite(error)
        assert valid.mean() > 0.9
        measured = float(np.sqrt(np.mean(error[valid] ** 2)))
        assert measured == pytest.approx(model, rel=0.2)
        assert abs(float(np.mean(error[valid]))) < 0.3 * model  # no bias


def test_model_figures():
    # About 3.8 mm at 1 m and 15 mm at 2 m at 848 px (DESIGN.md).
    config = D435NoiseConfig()
    assert depth_rms(1.0, CAMERA.fx, config) == pytest.approx(0.0036, abs=0.0003)
    assert depth_rms(2.0, CAMERA.fx, config) == pytest.approx(0.0143, abs=0.001)
    assert min_depth(CameraModel(1280, 720).fx, config) == pytest.approx(0.267, abs=0.005)


def test_a_set_min_z_replaces_the_focal_lengths():
    aligned = CameraModel(1280, 720, hfov_deg=69.0)
    assert min_depth(aligned.fx, D435NoiseConfig()) == pytest.approx(0.37, abs=0.01)
    assert min_depth(aligned.fx, D435NoiseConfig(min_z=0.267)) == 0.267
    for bad in (-0.1, 10.0):
        with pytest.raises(SimConfigError, match='min_z'):
            D435NoiseConfig(min_z=bad)


def test_noise_is_correlated_in_space_and_partly_static_in_time(floor_scene, down_pose, rng):
    errors = _errors(floor_scene, down_pose, rng, 1.2, frames=2)
    a, b = errors
    both = np.isfinite(a[:, :-1]) & np.isfinite(a[:, 1:])
    neighbour = np.corrcoef(a[:, :-1][both], a[:, 1:][both])[0, 1]
    assert neighbour > 0.8  # smooth bumps, not white noise
    far = np.isfinite(a[:, :-40]) & np.isfinite(a[:, 40:])
    assert abs(np.corrcoef(a[:, :-40][far], a[:, 40:][far])[0, 1]) < 0.2
    same = np.isfinite(a) & np.isfinite(b)
    temporal = np.corrcoef(a[same], b[same])[0, 1]
    assert temporal == pytest.approx(D435NoiseConfig().static_share, abs=0.1)


def test_depth_is_quantised_along_the_ray(floor_scene, down_pose, rng):
    renderer = SceneRenderer(floor_scene(0.8), CAMERA, down_pose)
    frame = D435Simulator(renderer, rng).next_frame()
    z = frame.xyz[..., 2][frame.valid]
    np.testing.assert_allclose(z * 1000.0, np.rint(z * 1000.0), atol=1e-3)
    a, b = CAMERA.ray_factors()
    np.testing.assert_array_equal(frame.xyz[..., 0], frame.xyz[..., 2] * a[None, :])
    np.testing.assert_array_equal(frame.xyz[..., 1], frame.xyz[..., 2] * b[:, None])
    assert np.all(frame.xyz[~frame.valid] == 0.0)
    assert np.all(frame.rgb[~frame.valid] == 0)


def test_nothing_nearer_than_min_z(floor_scene, down_pose, rng):
    renderer = SceneRenderer(floor_scene(0.12), CAMERA, down_pose)
    frame = D435Simulator(renderer, rng).next_frame()
    assert not frame.valid.any()


def test_smooth_field_has_unit_variance(rng):
    field = smooth_field(rng, (480, 848), 4.0)
    assert field.std() == pytest.approx(1.0, rel=0.1)
    assert abs(field.mean()) < 0.1


@pytest.mark.parametrize('change', [{'baseline': 0.0}, {'subpixel': -1.0},
                                    {'static_share': 1.5}, {'edge_dropout': -0.1},
                                    {'max_disparity': 0}, {'hole_sigma_px': 80.0}])
def test_config_is_validated(change):
    with pytest.raises(SimConfigError):
        D435NoiseConfig(**change)
