# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Descriptors of the accepted regions.

describe_regions: the verdict on every candidate, the outlines (convex hulls) and the
placing_common Regions of the accepted ones.
"""

from __future__ import annotations

import numpy as np
from placing_common.scene import Region
from placing_perception.errors import InputShapeError
from placing_perception.jit import kernel
from placing_perception.normals import NoiseEstimate
from placing_perception.regions.config import RegionCandidate, RegionFilterConfig
from placing_perception.regions.labels import _boundary, _sort_by_label
from placing_perception.regions.shape import (_Limits, _on_tilted_neighbour, _RegionStats,
                                              _rounded, _shape_verdict)
from placing_perception.validation import organized_planes

__all__ = ['describe_regions']


def describe_regions(planes, labels, point_index, config: RegionFilterConfig | None = None,
                     noise: NoiseEstimate | None = None, depth=None, inside=None
                     ) -> tuple[tuple[Region, ...], tuple[RegionCandidate, ...]]:
    """
    Filter HoPE's regions and describe the accepted ones.

    planes: (3, H, W) float32 world x, y, z [m]; labels: (H, W) int, 0 = none, 1..K;
    point_index: (H, W) int, row of each pixel in the support cloud (used where labels > 0);
    noise, depth: the frame's NoiseEstimate and (H, W) optical z [m] for the noise-aware tests
    (None: the plain tests of the thesis); inside: optional (x, y) half extents of the
    container's inner footprint [m] about the world origin: a region with most of its points
    beyond it lies on the container's wall tops (known boxes, no support) and is rejected as
    'outside'. Return the accepted Regions (ids 0..) and a RegionCandidate per region tested.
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
    stats = _RegionStats(planes, labels, count)
    limits = _Limits(stats, config, noise, depth)
    outlines = _Outlines(planes, labels, count)
    outside = _outside_share(stats, inside)
    flat_index = point_index.ravel()
    candidates, regions = [], []
    verdicts = [_shape_verdict(k, stats, limits, config) if stats.n[k] else 'empty'
                for k in range(count)]
    on_ramp = (_on_tilted_neighbour(labels, stats, verdicts, config) if noise is not None
               else np.zeros(count, bool))
    rounded = _rounded(planes, labels, stats, limits, verdicts, on_ramp, config, noise, depth)
    for k in range(count):
        if stats.n[k] == 0:
            continue
        common = {'label': k + 1, 'points': int(stats.n[k]), 'tilt': float(stats.tilt[k]),
                  'curvature': float(stats.curvature[k]), 'bend': float(limits.bend[k]),
                  'bend_error': float(limits.bend_error[k]), 'arch': float(limits.arch[k]),
                  'arch_error': float(limits.arch_error[k])}
        reason = verdicts[k] or ('tilt' if on_ramp[k] else '') or (
            'rounded' if rounded[k] else '')
        if not reason and outside[k] > 0.5:
            reason = 'outside'
        hull = outline_xy = None
        area = 0.0 if reason == 'degenerate' else float('nan')
        if not reason:
            hull, outline_xy = outlines.hull(k)
            area = _polygon_area(outline_xy[hull]) if hull is not None else 0.0
            reason = ('outline' if not area > 0 else 'area' if area < config.min_area else '')
        candidates.append(RegionCandidate(area=area, accepted=not reason, reason=reason,
                                          **common))
        if not reason:
            members = stats.members[stats.bounds[k]:stats.bounds[k + 1]]
            regions.append(stats.region(k, len(regions), area, outline_xy[hull],
                                        flat_index[members].astype(np.uint32)))
    return tuple(regions), tuple(candidates)


def _outside_share(stats, inside) -> np.ndarray:
    """Return per label the share of its points beyond the (x, y) half extents inside."""
    count = len(stats.n)
    if inside is None or count == 0:
        return np.zeros(count)
    half_x, half_y = (float(v) for v in inside)
    beyond = (np.abs(stats.coords[0]) > half_x) | (np.abs(stats.coords[1]) > half_y)
    totals = np.add.reduceat(beyond.astype(np.float64),
                             np.minimum(stats.bounds[:-1], max(len(beyond) - 1, 0)))
    totals[np.diff(stats.bounds) == 0] = 0.0
    return totals / np.maximum(stats.n, 1.0)


class _Outlines:
    """The boundary pixels of every label, for its convex outline."""

    def __init__(self, planes: np.ndarray, labels: np.ndarray, count: int) -> None:
        flat_labels = labels.ravel()
        rim = np.flatnonzero(_boundary(labels))
        rim, self.bounds = _sort_by_label(rim, flat_labels[rim], count)
        self.xy = planes[:2].reshape(2, -1)[:, rim].T.astype(np.float64)

    def hull(self, k: int) -> tuple:
        """
        Return the convex outline of label k + 1: ((V,) hull rows or None, (M, 2) points [m]).

        The rows index the label's boundary points, counter-clockwise (_convex_hull); None when
        the hull has no area.
        """
        outline_xy = self.xy[self.bounds[k]:self.bounds[k + 1]]
        rows = _convex_hull(np.ascontiguousarray(outline_xy))
        return (rows if len(rows) else None), outline_xy


def _polygon_area(polygon: np.ndarray) -> float:
    """Return the area [m^2] of a simple polygon (V, 2) given counter-clockwise [m]."""
    x, y = polygon[:, 0], polygon[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))


@kernel
def _turn(points, a, b, c):
    """Return the cross product of b - a and c - a of rows a, b, c of points (M, 2)."""
    return ((points[b, 0] - points[a, 0]) * (points[c, 1] - points[a, 1])
            - (points[b, 1] - points[a, 1]) * (points[c, 0] - points[a, 0]))


@kernel
def _convex_hull(points):
    """
    Return the (V,) int64 rows of points (M, 2) on their convex hull, counter-clockwise.

    Andrew's monotone chain: from the lowest x (the lowest y among equal x), points on an edge
    left out; empty when fewer than three rows span a positive area.
    """
    count = points.shape[0]
    if count < 3:
        return np.empty(0, np.int64)
    order = np.argsort(points[:, 1], kind='mergesort')
    order = order[np.argsort(points[order, 0], kind='mergesort')]
    chain = np.empty(2 * count, np.int64)
    size = 0
    for t in range(count):
        while size >= 2 and _turn(points, chain[size - 2], chain[size - 1], order[t]) <= 0:
            size -= 1
        chain[size] = order[t]
        size += 1
    lower = size + 1
    for t in range(count - 2, -1, -1):
        while size >= lower and _turn(points, chain[size - 2], chain[size - 1], order[t]) <= 0:
            size -= 1
        chain[size] = order[t]
        size += 1
    size -= 1  # the chain ends where it began
    if size < 3:
        return np.empty(0, np.int64)
    return chain[:size].copy()
