# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The randomized split rendered at run time: the geometry a cell asks for."""

from __future__ import annotations

from placing_eval.perception.evaluate import main
from placing_eval.perception.random_split import (COLOUR_HFOV, DEPTH_HFOV, evaluate_random,
                                                  render_setup, SceneGeometry)
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.errors import SceneBuildError, SimConfigError
from placing_eval.sim.noise import CALIBRATED, min_depth
from placing_perception.pipeline import PerceptionConfig
import pytest


def test_the_default_geometry_is_the_splits_own():
    geometry = SceneGeometry()
    assert geometry.default and geometry.label() == ''
    assert geometry.camera_heights == (0.5, 1.2) and geometry.hfov_deg == DEPTH_HFOV
    assert geometry.noise(848, 480, 2.0) == type(CALIBRATED)(**{**CALIBRATED.as_dict(),
                                                                'noise_scale': 2.0})


def test_an_aligned_stream_keeps_the_imagers_min_z():
    geometry = SceneGeometry((0.4, 0.56), COLOUR_HFOV)
    assert not geometry.default and geometry.label() == 'camera 0.40-0.56 m, 69 deg'
    scene, renderer, truth = render_setup('dev', 2, 424, 240, 1, 0, geometry)
    aligned = CameraModel(424, 240, COLOUR_HFOV)
    assert renderer.camera.fx == pytest.approx(aligned.fx)
    imagers = min_depth(CameraModel(424, 240).fx, CALIBRATED)
    assert renderer.config.min_z == pytest.approx(imagers)
    assert imagers < min_depth(aligned.fx, CALIBRATED)
    assert 0.4 <= scene.camera_pose.position[2] <= 0.56
    assert truth.camera.hfov_deg == pytest.approx(COLOUR_HFOV)


def test_geometry_is_checked():
    with pytest.raises(SimConfigError, match='hfov_deg'):
        SceneGeometry(hfov_deg=10.0)
    with pytest.raises(SceneBuildError, match='camera_heights'):
        SceneGeometry(camera_heights=(0.3, 0.5))


def test_evaluation_of_a_low_camera_with_an_aligned_stream():
    geometry = SceneGeometry((0.4, 0.56), COLOUR_HFOV)
    results = evaluate_random(PerceptionConfig(), 'dev', 1, 424, 240, (1.0,), frames=1,
                              geometry=geometry)
    pooled, [item] = results[1.0]
    assert pooled['scenes'] == 1 and item['expected'] >= 1 and item['free_cells'] > 0
    assert 0 <= item['strict'] <= item['regions']


@pytest.mark.parametrize('argv, message', [
    (['--hfov', '10'], 'hfov_deg'), (['--camera-heights', '0.6', '0.5'], 'camera_heights')])
def test_the_evaluation_refuses_a_bad_geometry(argv, message, capsys):
    assert main(argv + ['--no-random', '--scenes', 'toolbox']) == 2
    assert message in capsys.readouterr().err
