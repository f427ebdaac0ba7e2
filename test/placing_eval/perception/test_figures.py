# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Tests of the figure commands: the four-panel and obstacle figures and the calibration."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
from placing_eval.perception.figures import main, tilt_calibration
import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def assert_png(path: pathlib.Path, min_bytes: int = 20000) -> None:
    assert path.is_file(), path
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > min_bytes, f'{path} holds only {len(data)} bytes'


def test_bag_figures_are_written(tmp_path, capsys):
    assert main(['--bag', str(REPO / 'bags' / 'semi_filled'), '--frame', '2',
                 '--out', str(tmp_path)]) == 0
    assert_png(tmp_path / 'semi_filled_frame2_extraction.png')
    assert_png(tmp_path / 'semi_filled_frame2_obstacles.png')
    assert 'wrote' in capsys.readouterr().out


def test_a_frame_beyond_the_bag_is_refused(tmp_path):
    with pytest.raises(ValueError):
        main(['--bag', str(REPO / 'bags' / 'semi_filled'), '--frame', '99',
              '--out', str(tmp_path)])


def test_calibration_command(tmp_path, capsys):
    assert main(['--calibration', '--resolutions', '424x240', '--depths', '0.85',
                 '--calibration-frames', '2', '--out', str(tmp_path)]) == 0
    assert_png(tmp_path / 'calibration_424x240.png')
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])['calibration']
    assert [row['frames'] for row in summary] == [1, 2]
    for row in summary:
        p = row['percentiles_rad']
        assert 0.0 < p['p90'] <= p['p95'] <= p['p99'] < math.pi / 2


def test_tilt_calibration_on_a_flat_floor():
    result = tilt_calibration(0.85, 424, 240, frames=3, rng=np.random.default_rng(1))
    assert result.resolution == '424x240' and result.frames == 3
    assert len(result.filtered) > 1000 and result.components.shape == (len(result.filtered), 2)
    # the normals of a level floor scatter around +z: mean tilt direction near zero
    assert np.abs(result.components.mean(axis=0)).max() < 0.05
    # noise-free normals would all be vertical: the spread comes from the D435 model
    assert result.percentiles['filtered'][99.0] > 0.01
    assert result.percentiles['filtered'][99.0] == pytest.approx(
        float(np.percentile(result.filtered, 99.0)))
    # the single frame has no temporal smoothing: its normals scatter at least as much
    assert result.percentiles['single'][99.0] >= 0.9 * result.percentiles['filtered'][99.0]


def test_noise_model_figure_matches_the_captures(tmp_path):
    from placing_eval.perception.figures import noise_comparison, plot_noise

    comparisons = noise_comparison()
    assert len(comparisons) == 4
    for item in comparisons:
        assert item.model_rms == pytest.approx(item.measured_rms, rel=0.15)
        assert item.model_rms > 2.0 * item.intel_rms
        assert abs(item.model_correlation[2] - item.measured_correlation[2]) < 0.25
    path = tmp_path / 'noise.png'
    plot_noise(comparisons, path)
    assert path.stat().st_size > 10000
