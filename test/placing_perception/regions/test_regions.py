# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Post-filter and descriptors: tilt, curvature (sphere caps), area, outline, axes, indices.

What the thesis says (3.3.2, figure 3.11): regions whose least-squares plane is tilted by more
than 0.08 rad (written as 5.0 degrees; 0.08 rad is 4.58 degrees) are dropped, and "when the
tilting reaches about 4 degrees, almost no point in the original planar surface is detected as
planar". A 4 degree plane (0.0698 rad) is below the 0.08 rad bound, so the tilt test keeps it;
these tests say so instead of pretending otherwise, and show the bound at work on both sides.
Curvature: a spherical cap of angular radius a has l0 / (l0 + l1 + l2) close to a^2 / 24, so a
cap whose normals pass HoPE's 0.531 rad gate (curvature about 0.012) passes the 0.02 bound; only
wider caps are rejected by curvature, and an off-centre cut of a sphere by its tilt.
"""

from __future__ import annotations

import numpy as np
from placing_perception.errors import ConfigError
from placing_perception.regions import describe_regions, RegionFilterConfig
import pytest

SPACING = 0.005


def grid(rows: int, cols: int):
    x, y = np.meshgrid((np.arange(rows) - rows / 2) * SPACING, (np.arange(cols) - cols / 2)
                       * SPACING, indexing='ij')
    return x, y


def run(z: np.ndarray, labels: np.ndarray, config: RegionFilterConfig | None = None):
    x, y = grid(*z.shape)
    planes = np.stack([x, y, z]).astype(np.float32)
    index = np.arange(z.size).reshape(z.shape)
    regions, candidates = describe_regions(planes, labels, index, config)
    return planes, regions, candidates


def test_flat_rectangle_descriptors():
    z = np.full((80, 100), 0.2)
    labels = np.zeros(z.shape, np.int32)
    labels[10:70, 20:60] = 1
    planes, regions, candidates = run(z, labels)
    assert len(regions) == 1 and candidates[0].accepted
    region = regions[0]
    assert region.height == pytest.approx(0.2, abs=1e-6)
    assert region.tilt < 1e-3 and region.curvature < 1e-6
    # outline: convex hull of the pixel centres, 59 x 39 spacings
    assert region.area == pytest.approx(59 * 39 * SPACING ** 2, rel=1e-4)
    ring = np.vstack([region.outline, region.outline[:1]])
    signed = 0.5 * np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1])
    assert signed > 0
    assert abs(region.major_axis[0]) == pytest.approx(1.0)
    assert np.allclose(np.cross(region.major_axis, region.minor_axis), [0, 0, 1])
    expected = np.flatnonzero(labels.ravel() == 1)
    assert np.array_equal(region.point_indices, expected)


@pytest.mark.parametrize('degrees, accepted', [(2.0, True), (4.0, True), (4.5, True),
                                               (4.7, False), (6.0, False)])
def test_tilt_bound_is_0_08_rad(degrees, accepted):
    x, _ = grid(60, 60)
    z = 0.3 + np.tan(np.radians(degrees)) * x
    labels = np.ones(z.shape, np.int32)
    _, regions, candidates = run(z, labels)
    assert candidates[0].tilt == pytest.approx(np.radians(degrees), abs=1e-4)
    assert candidates[0].accepted == accepted
    if not accepted:
        assert candidates[0].reason == 'tilt'


def test_four_degrees_needs_a_tighter_bound():
    x, _ = grid(60, 60)
    z = 0.3 + np.tan(np.radians(4.0)) * x
    _, regions, candidates = run(z, np.ones(z.shape, np.int32), RegionFilterConfig(max_tilt=0.06))
    assert not regions and candidates[0].reason == 'tilt'


def sphere_cap(angular_radius: float, radius: float = 0.1, rows: int = 101):
    """Top of a sphere on the grid, labelled where the normal tilt < angular_radius."""
    x, y = grid(rows, rows)
    r2 = x * x + y * y
    inside = r2 < (radius * np.sin(angular_radius)) ** 2
    z = np.sqrt(np.maximum(radius ** 2 - r2, 0.0))
    return z, inside.astype(np.int32)


@pytest.mark.parametrize('angle', [0.3, 0.531, 0.9, 1.2])
def test_sphere_cap_curvature(angle):
    z, labels = sphere_cap(angle, rows=101 if angle < 0.6 else 45)
    _, regions, candidates = run(z, labels)
    curvature = candidates[0].curvature
    assert curvature == pytest.approx(angle ** 2 / 24, rel=0.25)
    assert candidates[0].tilt < 1e-3
    if angle <= 0.531:
        assert candidates[0].accepted
    else:
        assert candidates[0].reason == 'curvature'


def test_off_centre_sphere_cut_is_rejected_by_tilt():
    z, labels = sphere_cap(0.531)
    labels[:, : labels.shape[1] // 2 + 4] = 0
    _, regions, candidates = run(z, labels)
    assert not regions and candidates[0].reason == 'tilt'


def test_area_and_degenerate_outline():
    z = np.zeros((40, 40))
    labels = np.zeros(z.shape, np.int32)
    labels[5:12, 5:12] = 1
    labels[20, 5:30] = 2
    _, regions, candidates = run(z, labels, RegionFilterConfig(min_area=0.0015))
    reasons = {c.label: c.reason for c in candidates}
    assert reasons == {1: 'area', 2: 'degenerate'} and not regions


def test_config_validation():
    with pytest.raises(ConfigError):
        RegionFilterConfig(max_tilt=-0.1)
    with pytest.raises(ConfigError):
        RegionFilterConfig(max_curvature=0.5)


def test_min_height_drops_lower_regions():
    from placing_perception.regions import describe_regions, RegionFilterConfig
    ys, xs = np.mgrid[0:20, 0:40].astype(np.float32) * 0.01
    z = np.where(xs < 0.2, 0.0, 0.2).astype(np.float32)
    planes = np.stack([xs, ys, z])
    labels = np.where(xs < 0.2, 1, 2).astype(np.int32)
    index = np.arange(labels.size).reshape(labels.shape)
    both, _ = describe_regions(planes, labels, index, RegionFilterConfig())
    upper, candidates = describe_regions(planes, labels, index,
                                         RegionFilterConfig(min_height=0.1))
    assert sorted(round(r.height, 3) for r in both) == [0.0, 0.2]
    assert [round(r.height, 3) for r in upper] == [0.2]
    assert [c.reason for c in candidates if not c.accepted] == ['height']
