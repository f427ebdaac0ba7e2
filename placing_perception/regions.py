# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Post-filter of HoPE's regions and their descriptors (thesis 3.3.2).

Per region: the least-squares plane (the covariance's eigenvector of the smallest eigenvalue);
tilt = angle between its normal and +z, rejected above max_tilt (thesis: 0.08 rad; the thesis
writes 5.0 degrees, 0.08 rad is 4.6 degrees); curvature l0 / (l0 + l1 + l2) of the covariance
eigenvalues (Eq. 3.3), rejected above max_curvature (thesis: 0.02); area of the convex outline,
rejected below min_area. Accepted regions become placing_common.scene.Region with their height,
centroid, horizontal principal axes, outline, tilt, curvature and point indices.

What these tests can and cannot reject: the tilt test catches a plane tilted by more than
max_tilt; the curvature of a spherical cap of angular radius a (rim normal tilt a) is about
a^2 / 24, 0.012 at a = theta_max = 0.531 rad, so a cap whose normals all pass HoPE's normal test
also passes a 0.02 curvature bound; a cap is only rejected when its region is cut off-centre
(then it is tilted) or spans more than about 0.7 rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_common.scene import Region
from placing_perception.errors import ConfigError, InputShapeError
from placing_perception.validation import check_number, organized_planes
from scipy.spatial import ConvexHull
from scipy.spatial import QhullError

__all__ = ['RegionFilterConfig', 'RegionCandidate', 'describe_regions']


@dataclass(frozen=True)
class RegionFilterConfig:
    """
    Post-filter bounds.

    max_tilt: plane tilt [rad] (thesis 0.08); max_curvature: surface variation [1] (thesis
    0.02); min_area: outline area [m^2] (0.0003: the r = 2.5 cm can lids of 4.1.2 are perceived
    as 4-9 cm^2 through the film); min_height: regions lower than this world z are dropped [m]
    (-1: none, the floor being z = 0; the thesis's single-object experiments ignore the layer
    of boxes the object stands on).
    """

    max_tilt: float = 0.08
    max_curvature: float = 0.02
    min_area: float = 0.0003
    min_height: float = -1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, 'max_tilt',
                           check_number('max_tilt', self.max_tilt, 0.0, np.pi / 2))
        object.__setattr__(self, 'max_curvature',
                           check_number('max_curvature', self.max_curvature, 0.0, 1.0 / 3.0))
        object.__setattr__(self, 'min_area', check_number('min_area', self.min_area, 0.0))
        if np.isnan(self.min_height):
            raise ConfigError('min_height must be a number (-1: none below the floor)')


@dataclass(frozen=True)
class RegionCandidate:
    """
    One HoPE region and the post-filter's verdict.

    label, points, tilt [rad], curvature [1], area [m^2] (nan when not computed), accepted,
    reason ('' when accepted; else 'degenerate' (points on a line), 'height' (below
    min_height), 'tilt', 'curvature', 'outline' (no hull) or 'area').
    """

    label: int
    points: int
    tilt: float
    curvature: float
    area: float
    accepted: bool
    reason: str


def _moments(coords: np.ndarray, bounds: np.ndarray) -> tuple[np.ndarray, ...]:
    """
    Point count (K,), mean (K, 3) and covariance (K, 3, 3) of K consecutive segments.

    coords: (3, N) float64 points [m] sorted by segment; bounds: (K + 1,) segment starts and
    the end. Raw moments in float64 are exact enough here (coordinates of about 1 m, variances
    down to 1e-8 m^2).
    """
    x, y, z = coords
    features = np.stack([x, y, z, x * x, x * y, x * z, y * y, y * z, z * z])
    n = np.diff(bounds).astype(np.float64)
    safe = np.maximum(n, 1.0)
    sums = np.add.reduceat(features, np.minimum(bounds[:-1], features.shape[1] - 1), axis=1)
    sums[:, n == 0] = 0.0
    mean = (sums[:3] / safe).T
    second = sums[3:] / safe
    cov = np.empty((len(n), 3, 3))
    pairs = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
    for row, (i, j) in enumerate(pairs):
        cov[:, i, j] = cov[:, j, i] = second[row] - mean[:, i] * mean[:, j]
    return n, mean, cov


def _boundary(labels: np.ndarray) -> np.ndarray:
    """(H, W) bool: labelled pixels with a 4-neighbour of another label (or the image border)."""
    edge = np.zeros(labels.shape, bool)
    edge[:, 1:] |= labels[:, 1:] != labels[:, :-1]
    edge[:, :-1] |= labels[:, :-1] != labels[:, 1:]
    edge[1:] |= labels[1:] != labels[:-1]
    edge[:-1] |= labels[:-1] != labels[1:]
    edge[[0, -1]] = True
    edge[:, [0, -1]] = True
    return edge & (labels > 0)


def _sort_by_label(positions: np.ndarray, labels: np.ndarray, count: int
                   ) -> tuple[np.ndarray, np.ndarray]:
    """
    Sort positions (N,) stably by their labels in 1..count.

    Return the sorted positions and the (count + 1,) bounds of each label's run.
    """
    order = np.argsort(labels.astype(np.int16 if count < 32767 else np.int32), kind='stable')
    bounds = np.searchsorted(labels[order], np.arange(1, count + 2))
    return positions[order], bounds


def describe_regions(planes, labels, point_index, config: RegionFilterConfig | None = None
                     ) -> tuple[tuple[Region, ...], tuple[RegionCandidate, ...]]:
    """
    Filter HoPE's regions and describe the accepted ones.

    planes: (3, H, W) float32 world x, y, z [m]; labels: (H, W) int, 0 = none, 1..K;
    point_index: (H, W) int, row of each pixel in the support cloud (used where labels > 0).
    Return the accepted Regions (ids 0..) and a RegionCandidate per HoPE region.
    """
    config = config if config is not None else RegionFilterConfig()
    planes = organized_planes(planes)
    labels = np.asarray(labels)
    point_index = np.asarray(point_index)
    if labels.shape != planes.shape[1:] or point_index.shape != labels.shape:
        raise InputShapeError(f'labels {labels.shape} and point_index {point_index.shape} must '
                              f'match the planes {planes.shape[1:]}')
    count = int(labels.max()) if labels.size else 0
    if count == 0:
        return (), ()
    flat_labels = labels.ravel()
    members = np.flatnonzero(flat_labels)
    members, bounds = _sort_by_label(members, flat_labels[members], count)
    coords = planes.reshape(3, -1)[:, members].astype(np.float64)
    n, mean, cov = _moments(coords, bounds)
    values, vectors = np.linalg.eigh(cov)
    values = np.maximum(values, 0.0)
    normal = vectors[:, :, 0]
    tilt = np.arccos(np.clip(np.abs(normal[:, 2]), 0.0, 1.0))
    total = values.sum(axis=1)
    curvature = np.divide(values[:, 0], total, out=np.zeros(count), where=total > 0)
    candidates = []
    regions = []
    rim = np.flatnonzero(_boundary(labels))
    rim, rim_bounds = _sort_by_label(rim, flat_labels[rim], count)
    rim_xy = planes[:2].reshape(2, -1)[:, rim].T.astype(np.float64)
    flat_index = point_index.ravel()
    for k in range(count):
        if n[k] == 0:
            continue
        label = k + 1
        common = {'label': label, 'points': int(n[k]), 'tilt': float(tilt[k]),
                  'curvature': float(curvature[k])}
        if values[k, 1] <= 1e-9 * max(total[k], 1e-30):
            candidates.append(RegionCandidate(area=0.0, accepted=False, reason='degenerate',
                                              **common))
            continue
        if mean[k, 2] < config.min_height:
            candidates.append(RegionCandidate(area=float('nan'), accepted=False,
                                              reason='height', **common))
            continue
        if tilt[k] > config.max_tilt:
            candidates.append(RegionCandidate(area=float('nan'), accepted=False,
                                              reason='tilt', **common))
            continue
        if curvature[k] > config.max_curvature:
            candidates.append(RegionCandidate(area=float('nan'), accepted=False,
                                              reason='curvature', **common))
            continue
        outline_xy = rim_xy[rim_bounds[k]:rim_bounds[k + 1]]
        try:
            hull = ConvexHull(outline_xy)
        except (QhullError, ValueError):
            candidates.append(RegionCandidate(area=0.0, accepted=False, reason='outline',
                                              **common))
            continue
        area = float(hull.volume)
        if area < config.min_area:
            candidates.append(RegionCandidate(area=area, accepted=False, reason='area',
                                              **common))
            continue
        candidates.append(RegionCandidate(area=area, accepted=True, reason='', **common))
        major = np.linalg.eigh(cov[k, :2, :2])[1][:, 1]
        if major[0] < 0 or (major[0] == 0 and major[1] < 0):
            major = -major
        regions.append(Region(
            id=len(regions), height=float(mean[k, 2]), centroid=mean[k],
            major_axis=[major[0], major[1], 0.0], minor_axis=[-major[1], major[0], 0.0],
            area=area, tilt=float(tilt[k]), curvature=float(curvature[k]),
            outline=outline_xy[hull.vertices],
            point_indices=flat_index[members[bounds[k]:bounds[k + 1]]].astype(np.uint32)))
    return tuple(regions), tuple(candidates)
