# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The surface the support check sees: each region's points at their region's smoothed height.

The support check lets an object go above the highest level that min_points support points
within the support radius carry under its footprint, and counts the points near each vertex
of the face at that level. On a D435's depth (3-11 mm RMS at 0.5-1.2 m and 848x480) the
highest of the hundreds of measured points under a box lies two to three RMS above the
surface, so the box was let go about a centimetre above the floor, and a 26 x 20 cm face found
no support at that level. surface_points gives each point of a region its region's least
squares plane at the point plus the mean residual from that plane of the region's points
within `radius` of it horizontally: on a plane that is the plane's height at any point, at a
rim too; a bump wider than the radius (a soft bag's) keeps most of its rise; the noise falls
with the square root of the independent samples in the disk. Points outside every region keep
their measured heights (obstacles and rims stay where they were measured).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ['surface_points', 'surface_points_numpy', 'region_planes', 'load_kernels']


def region_planes(points: np.ndarray, owner: np.ndarray, count: int) -> np.ndarray:
    """
    Return (count, 3) float64 a, b, c of each region's least-squares plane z = a + b x + c y.

    points: (P, 3) float64 [m]; owner: (P,) region number 0..count - 1 of each point, -1 for
    none. A region with fewer than 3 points or points on a line gets its mean height (b = c = 0).
    """
    coefs = np.zeros((count, 3))
    for k in range(count):
        own = points[owner == k]
        if not len(own):
            continue
        centre = own.mean(axis=0)
        coefs[k, 0] = centre[2]
        if len(own) < 3:
            continue
        design = np.column_stack([np.ones(len(own)), own[:, 0] - centre[0],
                                  own[:, 1] - centre[1]])
        solution, _, rank, _ = np.linalg.lstsq(design, own[:, 2] - centre[2], rcond=None)
        if rank == 3:
            b, c = solution[1], solution[2]
            coefs[k] = (centre[2] + solution[0] - b * centre[0] - c * centre[1], b, c)
    return coefs


def _owners(points: np.ndarray, regions) -> np.ndarray:
    owner = np.full(len(points), -1, np.int64)
    for number, region in enumerate(regions):
        owner[np.asarray(region.point_indices, np.int64)] = number
    owner[~np.all(np.isfinite(points), axis=1)] = -1
    return owner


def surface_points(support_points, regions, radius: float) -> np.ndarray:
    """
    Return a (P, 3) float64 copy of support_points with the regions' points smoothed.

    support_points: (P, 3) world [m]; regions: placing_common Regions (point_indices into
    support_points); radius [m] (0: the points unchanged). See the module docstring.
    """
    points = np.array(support_points, dtype=np.float64, copy=True).reshape(-1, 3)
    if radius <= 0 or not regions or not len(points):
        return points
    owner = _owners(points, regions)
    owned = np.flatnonzero(owner >= 0)
    if not len(owned):
        return points
    coefs = region_planes(points, owner, len(regions))
    low = points[owned, :2].min(axis=0)
    cells = np.floor((points[owned, :2] - low) / radius).astype(np.int64)
    shape = cells.max(axis=0) + 1
    key = cells[:, 0] * shape[1] + cells[:, 1]
    order = owned[np.argsort(key, kind='stable')]
    starts = np.zeros(shape[0] * shape[1] + 1, np.int64)
    np.cumsum(np.bincount(key, minlength=shape[0] * shape[1]), out=starts[1:])
    points[:, 2] = _smoothed_z(points, owner, coefs, order, starts, low, float(radius),
                               int(shape[0]), int(shape[1]))
    return points


def load_kernels() -> None:
    """Load the compiled kernel (from numba's cache, else compile it) before a search."""
    _smoothed_z(np.zeros((1, 3)), np.zeros(1, np.int64), np.zeros((1, 3)),
                np.zeros(1, np.int64), np.array([0, 1], np.int64), np.zeros(2), 1.0, 1, 1)


@numba.njit(cache=True, nogil=True)
def _smoothed_z(points, owner, coefs, order, starts, low, radius, rows, cols):
    """
    Return surface_points' (P,) z from the owned points bucketed by radius-wide cells.

    order: the owned points' rows by cell (row-major cells of rows x cols from low (2,)),
    stably; starts: (rows cols + 1,) each cell's first entry in order. Each point's residual
    is computed once; each disk's are summed in order's order.
    """
    z = points[:, 2].copy()
    limit = radius * radius
    residual = np.zeros(len(z))
    for m in range(len(order)):
        p = order[m]
        k = owner[p]
        residual[p] = z[p] - (coefs[k, 0] + coefs[k, 1] * points[p, 0]
                              + coefs[k, 2] * points[p, 1])
    for m in range(len(order)):
        p = order[m]
        k = owner[p]
        px, py = points[p, 0], points[p, 1]
        ci = int(np.floor((px - low[0]) / radius))
        cj = int(np.floor((py - low[1]) / radius))
        total = 0.0
        seen = 0
        for i in range(max(ci - 1, 0), min(ci + 2, rows)):
            for j in range(max(cj - 1, 0), min(cj + 2, cols)):
                cell = i * cols + j
                for n in range(starts[cell], starts[cell + 1]):
                    q = order[n]
                    if owner[q] != k:
                        continue
                    dx, dy = points[q, 0] - px, points[q, 1] - py
                    if dx * dx + dy * dy <= limit:
                        total += residual[q]
                        seen += 1
        z[p] = coefs[k, 0] + coefs[k, 1] * px + coefs[k, 2] * py + total / seen
    return z


def surface_points_numpy(support_points, regions, radius: float) -> np.ndarray:
    """Return surface_points by brute force (every pair of points; for tests)."""
    points = np.array(support_points, dtype=np.float64, copy=True).reshape(-1, 3)
    if radius <= 0 or not regions or not len(points):
        return points
    owner = _owners(points, regions)
    coefs = region_planes(points, owner, len(regions))
    z = points[:, 2].copy()
    for k in range(len(regions)):
        own = points[owner == k]
        if not len(own):
            continue
        residual = own[:, 2] - (coefs[k, 0] + coefs[k, 1] * own[:, 0] + coefs[k, 2] * own[:, 1])
        gaps = ((own[:, None, 0] - own[None, :, 0]) ** 2
                + (own[:, None, 1] - own[None, :, 1]) ** 2)
        near = gaps <= radius * radius
        level = coefs[k, 0] + coefs[k, 1] * own[:, 0] + coefs[k, 2] * own[:, 1]
        z[owner == k] = level + (near @ residual) / near.sum(axis=1)
    points[:, 2] = z
    return points
