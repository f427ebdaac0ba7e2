# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The surround test: a ball's cap and a lying can's top fall away smoothly, a box top steps."""

from __future__ import annotations

import numpy as np
from placing_eval.sim.noise import noisy_top_down
from placing_perception.normals import estimate_noise
from placing_perception.regions import describe_regions, RegionFilterConfig, switch
from placing_perception.regions.shape import _RegionStats, _surround, surround_numpy
import pytest
from scipy.ndimage import distance_transform_cdt

CAMERA_HEIGHT = 0.8  # [m] above the floor, looking straight down
F_PX = 640.0  # [px] focal length of the full 1280 px image
DECIMATION = 4
SPACING = CAMERA_HEIGHT * DECIMATION / F_PX  # [m] grid spacing on the floor
ROWS = COLS = 64
TILT = 0.35  # [rad] the region ends where the surface tilts this much (HoPE's normal gate)
BALL = 0.08  # [m] the ball's radius


def _heights(kind: str, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (R, C) surface heights [m] and the region's pixels for one object on the floor."""
    if kind == 'ball':
        radius = BALL
        r2 = x ** 2 + y ** 2
        z = np.where(r2 < radius ** 2, radius + np.sqrt(np.maximum(radius ** 2 - r2, 0.0)), 0.0)
        return z, r2 < (radius * np.sin(TILT)) ** 2
    if kind == 'cylinder':  # a can of radius 5 cm lying along x
        radius, half = 0.05, 0.08
        along = np.abs(x) < half
        z = np.where(along & (np.abs(y) < radius),
                     radius + np.sqrt(np.maximum(radius ** 2 - y ** 2, 0.0)), 0.0)
        return z, along & (np.abs(x) < half - SPACING) & (np.abs(y) < radius * np.sin(TILT))
    # the box top's region: the ball cap's area, or a large box
    half = BALL * np.sin(TILT) * np.sqrt(np.pi) / 2 if kind == 'box' else 0.08
    top = (np.abs(x) <= half) & (np.abs(y) <= half)
    z = np.where(top, 0.06, 0.0)
    if kind == 'blurred_box':
        beyond = distance_transform_cdt(~top, metric='chessboard')
        z = 0.06 * np.clip(1.0 - beyond / 8.0, 0.0, 1.0)  # down to the floor over 8 pixels
    return z, top & (np.abs(x) < half - SPACING / 2) & (np.abs(y) < half - SPACING / 2)


def _frame(kind: str, noise_scale: float, seed: int):
    """Return planes (3, R, C), labels, point index, depth and the frame's noise estimate."""
    rng = np.random.default_rng(seed)
    y, x = (np.mgrid[:ROWS, :COLS] - (ROWS - 1) / 2.0) * SPACING
    z, region = _heights(kind, x, y)
    z = noisy_top_down(z, CAMERA_HEIGHT, F_PX, DECIMATION, rng, noise_scale)
    planes = np.stack([x, y, z]).astype(np.float32)
    depth = (CAMERA_HEIGHT - planes[2]).astype(np.float32)
    noise = estimate_noise(planes, depth, np.ones(depth.shape, bool))
    index = np.arange(ROWS * COLS).reshape(ROWS, COLS)
    return planes, region.astype(np.int32), index, depth, noise


# only the surround test: the shape bounds opened, the bending and arch tests never
# significant (a single raw frame is noisier than the pipeline's temporally filtered ones)
ONLY_SURROUND = {'max_tilt': 0.4, 'max_tilt_noisy': 0.4, 'max_curvature': 0.3,
                 'bend_sigmas': 100.0, 'arch_sigmas': 100.0}


def _verdict(kind: str, noise_scale: float = 1.0, seed: int = 0, **changes):
    planes, labels, index, depth, noise = _frame(kind, noise_scale, seed)
    config = RegionFilterConfig(**dict(ONLY_SURROUND, **changes))
    _, candidates = describe_regions(planes, labels, index, config, noise, depth)
    return candidates[0]


@pytest.mark.parametrize('seed', [0, 1, 2])
@pytest.mark.parametrize('noise_scale', [1.0])
@pytest.mark.parametrize('kind', ['ball', 'cylinder'])
def test_a_ball_cap_and_a_lying_can_are_rejected_as_rounded(kind, noise_scale, seed):
    candidate = _verdict(kind, noise_scale, seed)
    assert candidate.reason == 'rounded'
    # the tests of the region alone keep it: its bending is within the noise of its points
    assert _verdict(kind, noise_scale, seed, surround_radius=0).accepted


def test_a_large_top_whose_depth_runs_smoothly_over_its_edge_is_kept():
    # a real stereo camera blurs a table's edge down to the floor: its own points show its shape
    planes, labels, index, depth, noise = _frame('blurred_box', 1.0, 5)
    _, candidates = describe_regions(planes, labels, index, RegionFilterConfig(), noise, depth)
    assert candidates[0].accepted, candidates[0].reason
    # were the region too small for its own bending test, its surroundings would reject it
    config = RegionFilterConfig(**ONLY_SURROUND)
    _, candidates = describe_regions(planes, labels, index, config, noise, depth)
    assert candidates[0].reason == 'rounded'


@pytest.mark.parametrize('seed', [0, 1, 2])
@pytest.mark.parametrize('kind, noise_scale', [('box', 1.0), ('big_box', 1.0),
                                               ('big_box', 2.0)])
def test_a_box_top_of_the_same_size_at_the_same_noise_is_kept(kind, noise_scale, seed):
    candidate = _verdict(kind, noise_scale, seed)
    assert candidate.accepted, candidate.reason
    assert candidate.points >= 0.5 * _verdict('ball', noise_scale, seed, surround_radius=0).points


def test_a_level_floor_piece_that_goes_on_along_its_plane_is_kept():
    planes, _, index, depth, noise = _frame('box', 1.0, 3)
    labels = np.zeros(depth.shape, np.int32)
    labels[:, :20] = 1  # a piece of the floor; the floor goes on beyond it
    _, candidates = describe_regions(planes, labels, index, RegionFilterConfig(), noise, depth)
    assert candidates[0].accepted, candidates[0].reason


def test_surround_kernel_equals_numpy(monkeypatch):
    planes, labels, index, depth, noise = _frame('ball', 1.0, 4)
    labels = labels.copy()
    labels[:, :12] = 2  # a second label: a piece of the floor
    labels[depth == 0] = 0
    count = int(labels.max())
    stats = _RegionStats(planes, labels, count)
    nz = stats.normal[:, 2]
    arguments = (labels, depth, planes, stats.members.astype(np.int64),
                 stats.bounds.astype(np.int64), stats.mean, -stats.normal[:, 0] / nz,
                 -stats.normal[:, 1] / nz, np.full(count, 0.004), 1.0, noise.pitch,
                 np.ones(count, bool), 6)
    compiled = _surround(*arguments)
    reference = surround_numpy(*arguments)
    np.testing.assert_array_equal(compiled[:, :3], reference[:, :3])
    np.testing.assert_allclose(compiled[:, 3], reference[:, 3], rtol=1e-9, atol=1e-12)
    assert compiled[0, 1] > 0.8 * compiled[0, 0] > 0
    monkeypatch.setattr(switch, 'NUMPY_ONLY', True)
    assert _verdict('ball').reason == 'rounded'


def _must_not_regions(result, truth, scene) -> tuple[list, list]:
    """Split the scene's regions into those on a must-not object and the others (as scored)."""
    from placing_eval.perception.truth_pieces import _object_hulls, _points_on

    hulls = {entry[0].name: entry for entry in _object_hulls(truth)}
    points = result.scene.support_points.astype(np.float64)
    bad, good = [], []
    for region in result.scene.regions:
        on = [name for name in scene.must_not
              if _points_on(hulls[name], points[region.point_indices]).mean() >= 0.2]
        (bad if on else good).append(region)
    return bad, good


def test_the_pipeline_drops_a_ball_cap_and_a_lying_can_and_keeps_every_other_region():
    from placing_eval.sim.camera import CameraModel
    from placing_eval.sim.noise import calibrated_config
    from placing_eval.sim.random_scenes import random_scene, render_sequence, scene_cell
    from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline

    scene = random_scene('dev', 47)  # a ball and a lying can among boxes, seen at 1280 x 720
    truth, frames = render_sequence(scene, CameraModel(1280, 720), calibrated_config(1.0), 2)
    split, reasons = {}, {}
    # the surround test alone (radius 6 against 0), with the tilt slack's convexity test off;
    # then that test alone (slack_arch_sigmas 1, the default, without the surround test)
    for radius, slack in ((6, 0.0), (0, 0.0), (0, 1.0)):
        config = PerceptionConfig(regions=RegionFilterConfig(surround_radius=radius,
                                                             slack_arch_sigmas=slack))
        pipeline = PerceptionPipeline(config, scene_cell(scene))
        for frame in frames:
            result = pipeline.process(frame.xyz, frame.valid)
        split[radius, slack] = _must_not_regions(result, truth, scene)
        reasons[radius, slack] = [c.reason for c in result.candidates]
    assert len(split[0, 0.0][0]) >= 2 and not split[6, 0.0][0]
    assert reasons[6, 0.0].count('rounded') >= 2 and 'rounded' not in reasons[0, 0.0]
    assert len(split[6, 0.0][1]) == len(split[0, 0.0][1]) >= 2
    for a, b in zip(split[6, 0.0][1], split[0, 0.0][1]):
        np.testing.assert_array_equal(a.point_indices, b.point_indices)
    # the cap and the can strip are tilted beyond max_tilt and convex: the slack's test drops
    # them as well, and the same other regions
    assert not split[0, 1.0][0] and reasons[0, 1.0].count('arched') >= 2
    assert len(split[0, 1.0][1]) == len(split[0, 0.0][1])
    for a, b in zip(split[0, 1.0][1], split[0, 0.0][1]):
        np.testing.assert_array_equal(a.point_indices, b.point_indices)
