# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The arch test: the strip along a lying can's top is refused, a flat strip of its size kept."""

from __future__ import annotations

import numpy as np
from placing_eval.sim.noise import noisy_top_down
from placing_perception.normals import estimate_noise
from placing_perception.regions import describe_regions, RegionFilterConfig, switch
import pytest

CAMERA_HEIGHT = 0.45  # [m] above the floor, looking straight down
F_PX = 640.0  # [px] focal length of the full 1280 px image
DECIMATION = 4
SPACING = CAMERA_HEIGHT * DECIMATION / F_PX  # [m] grid spacing on the floor
ROWS = COLS = 64
TILT = 0.35  # [rad] the strip ends where the can's side tilts this much (HoPE's normal gate)
HALF_LENGTH = 0.08  # [m] the can's half length along x
# the other tests of the region opened: only the arch test may refuse it
ONLY_ARCH = {'max_tilt': 0.4, 'max_tilt_noisy': 0.4, 'max_curvature': 0.3,
             'bend_sigmas': 100.0, 'surround_radius': 0}


def _frame(kind: str, radius: float, noise_scale: float, seed: int):
    """
    Return planes (3, R, C), labels (R, C), point index, depth (R, C) and the noise estimate.

    kind 'can': a can of this radius [m] lying along x, its label the strip whose normals tilt
    less than TILT; 'box': a box top as high as the can, its label a strip of the same size.
    """
    rng = np.random.default_rng(seed)
    y, x = (np.mgrid[:ROWS, :COLS] - (ROWS - 1) / 2.0) * SPACING
    along = np.abs(x) < HALF_LENGTH
    half_width = radius * np.sin(TILT)
    strip = (np.abs(x) < HALF_LENGTH - SPACING) & (np.abs(y) < half_width)
    if kind == 'can':
        z = np.where(along & (np.abs(y) < radius),
                     radius + np.sqrt(np.maximum(radius ** 2 - y ** 2, 0.0)), 0.0)
    else:
        z = np.where(along & (np.abs(y) < radius), 2.0 * radius, 0.0)
    z = noisy_top_down(z, CAMERA_HEIGHT, F_PX, DECIMATION, rng, noise_scale)
    planes = np.stack([x, y, z]).astype(np.float32)
    depth = (CAMERA_HEIGHT - planes[2]).astype(np.float32)
    noise = estimate_noise(planes, depth, np.ones(depth.shape, bool))
    index = np.arange(ROWS * COLS).reshape(ROWS, COLS)
    return planes, strip.astype(np.int32), index, depth, noise


def _candidate(kind: str, radius: float, noise_scale: float, seed: int, **changes):
    planes, labels, index, depth, noise = _frame(kind, radius, noise_scale, seed)
    config = RegionFilterConfig(**dict(ONLY_ARCH, **changes))
    _, candidates = describe_regions(planes, labels, index, config, noise, depth)
    return candidates[0]


@pytest.mark.parametrize('seed', range(6))
@pytest.mark.parametrize('radius', [0.03, 0.04])
def test_a_lying_can_strip_is_refused_as_arched(radius, seed):
    candidate = _candidate('can', radius, 1.0, seed)
    assert candidate.reason == 'arched', (candidate.arch, candidate.arch_error)
    # its curvature is the can's, within the noise
    assert abs(candidate.arch - 1.0 / radius) < 3.0 * candidate.arch_error
    # no other test refuses it
    assert _candidate('can', radius, 1.0, seed, max_arch=1e4).accepted


@pytest.mark.parametrize('seed', range(6))
@pytest.mark.parametrize('radius, noise_scale', [(0.03, 1.0), (0.04, 1.0), (0.03, 2.0),
                                                 (0.04, 2.0)])
def test_a_flat_strip_of_the_same_size_is_kept(radius, noise_scale, seed):
    can = _candidate('can', radius, 1.0, seed)
    candidate = _candidate('box', radius, noise_scale, seed)
    assert candidate.accepted, (candidate.reason, candidate.arch, candidate.arch_error)
    assert abs(candidate.points - can.points) <= 0.1 * can.points


def test_arch_kernel_equals_numpy(monkeypatch):
    planes, labels, index, depth, noise = _frame('can', 0.04, 1.0, 7)
    labels = labels.copy()
    labels[:, :12] = 2  # a second label: a piece of the floor
    labels[:2, 20:25] = 3  # a third one under 12 points: no error
    config = RegionFilterConfig(**ONLY_ARCH)
    _, compiled = describe_regions(planes, labels, index, config, noise, depth)
    monkeypatch.setattr(switch, 'NUMPY_ONLY', True)
    _, reference = describe_regions(planes, labels, index, config, noise, depth)
    arch = np.array([[c.arch, c.arch_error] for c in compiled])
    np.testing.assert_allclose(arch, [[c.arch, c.arch_error] for c in reference], rtol=1e-9,
                               atol=1e-9)
    assert arch[0, 0] > config.arch_sigmas * arch[0, 1] > 0 and np.isinf(arch[2, 1])
    assert [c.reason for c in compiled] == [c.reason for c in reference]


def _verdict(tilt: float, arch: float, arch_error: float, **changes) -> str:
    """_shape_verdict of one region with these measures (the other tests passed)."""
    from types import SimpleNamespace
    from placing_perception.regions.shape import _shape_verdict
    # one region: a plane with a spread in x and y; its tilt bound with the slack 0.12 rad
    stats = SimpleNamespace(values=np.array([[1e-6, 1e-2, 1e-2]]), total=np.array([2e-2]),
                            mean=np.array([[0.0, 0.0, 0.1]]), tilt=np.array([tilt]))
    limits = SimpleNamespace(tilt=np.array([0.12]), slope=np.zeros(1), curvature=np.zeros(1),
                             bend=np.zeros(1), bend_error=np.array([np.inf]),
                             arch=np.array([arch]), arch_error=np.array([arch_error]))
    return _shape_verdict(0, stats, limits, RegionFilterConfig(**changes))


def test_a_region_that_needs_the_tilt_slack_must_not_be_convex():
    # tilted beyond max_tilt (0.08) but within the noise slack (0.12): kept only when it does
    # not fall away across its minor axis by a standard error (an off-centre cut of a can)
    assert _verdict(0.10, 10.0, 8.0) == 'arched'
    assert _verdict(0.10, 10.0, 8.0, slack_arch_sigmas=0.0) == ''
    assert _verdict(0.10, 5.0, 8.0) == ''
    assert _verdict(0.10, -10.0, 8.0) == ''
    assert _verdict(0.05, 10.0, 8.0) == ''
    assert _verdict(0.13, 0.0, 8.0) == 'tilt'
    # without a noise estimate the arch error is infinite: no region loses the slack
    assert _verdict(0.10, 0.0, np.inf) == ''
