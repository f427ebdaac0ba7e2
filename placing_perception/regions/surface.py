# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The heights the support points of accepted regions carry: their surface, not their noise.

The planner lets an object go above the highest level that a few support points carry under
its footprint, and counts the points near each vertex of the face at that level. On a D435's
depth (3-11 mm RMS at 0.5-1.2 m and 848x480) the highest of the hundreds of points under a
box lies two to three RMS above the surface: the box would be released about a centimetre
too high, and a large face found unsupported at that level. So each point of an accepted
region is given its region's plane at the point plus the mean residual from that plane of
the region's own pixels in the (2 k + 1)^2 grid window around it (k: support_smoothing). On a
plane that is the plane's height whatever the window holds; a bump wider than the window (a
soft bag's) keeps most of its rise; the noise falls by the square root of the independent
samples in the window. Points outside every accepted region keep their measured heights.
"""

from __future__ import annotations

import numpy as np
from placing_perception.jit import kernel
from placing_perception.regions import switch
from placing_perception.regions.labels import _label_planes

__all__ = ['smooth_support_heights', 'smoothed_heights_numpy']


def smooth_support_heights(support: np.ndarray, planes, labels, point_index, accepted,
                           radius: int) -> np.ndarray:
    """
    Give the accepted regions' points in support (N, 3) float32 their smoothed heights.

    planes: (3, H, W) float32 world x, y, z [m]; labels: (H, W) int32 refined labels (0 =
    none); point_index: (H, W) int64 each pixel's row in support; accepted: the labels of the
    accepted regions; radius: k [grid pixels] (0: support unchanged). support is changed in
    place and returned.
    """
    out = support
    labels = np.ascontiguousarray(labels, dtype=np.int32)
    count = int(labels.max()) if labels.size else 0
    if radius <= 0 or count == 0 or not len(accepted):
        return out
    keep = np.zeros(count + 1, dtype=np.bool_)
    keep[np.asarray(accepted, dtype=np.int64)] = True
    _, mean, normal = _label_planes(planes, labels, count)
    coefs = _plane_coefficients(mean, normal)
    rows, heights = (smoothed_heights_numpy if switch.NUMPY_ONLY else _smoothed_heights)(
        np.ascontiguousarray(planes, dtype=np.float32), labels, keep, coefs,
        np.ascontiguousarray(point_index, dtype=np.int64), int(radius))
    out[rows, 2] = heights
    return out


def _plane_coefficients(mean: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Return (K + 1, 3) float64 a, b, c of z = a + b x + c y per label 0..K (row 0 unused)."""
    nz = np.maximum(normal[:, 2], 1e-6)
    b, c = -normal[:, 0] / nz, -normal[:, 1] / nz
    a = mean[:, 2] - b * mean[:, 0] - c * mean[:, 1]
    return np.vstack([np.zeros((1, 3)), np.column_stack([a, b, c])])


def smoothed_heights_numpy(planes, labels, keep, coefs, point_index, radius) -> tuple:
    """
    Return the (M,) support rows of the kept labels' pixels and their (M,) float32 heights.

    Row-major pixel order; a pixel's height: its label's plane z = a + b x + c y at the pixel
    plus the mean of z minus the plane over the pixels of its label in its (2 radius + 1)^2
    window (float64 sums, the window's rows top to bottom, each left to right). The numpy
    version of _smoothed_heights.
    """
    height, width = labels.shape
    own = np.where(keep[labels], labels, 0)
    x, y, z = (np.asarray(p, np.float64) for p in planes)
    residual = z - (coefs[labels, 0] + coefs[labels, 1] * x + coefs[labels, 2] * y)
    total = np.zeros((height, width))
    seen = np.zeros((height, width))
    pad = np.pad(labels, radius, constant_values=0)
    pad_residual = np.pad(residual, radius)
    for dr in range(2 * radius + 1):
        for dc in range(2 * radius + 1):
            same = pad[dr:dr + height, dc:dc + width] == own
            total += np.where(same, pad_residual[dr:dr + height, dc:dc + width], 0.0)
            seen += same
    chosen = own.ravel() > 0
    level = (coefs[labels, 0] + coefs[labels, 1] * x + coefs[labels, 2] * y).ravel()[chosen]
    mean = total.ravel()[chosen] / seen.ravel()[chosen]
    return point_index.ravel()[chosen], (level + mean).astype(np.float32)


@kernel
def _smoothed_heights(planes, labels, keep, coefs, point_index, radius):
    """Compute smoothed_heights_numpy in two passes over the grid (compiled)."""
    height, width = labels.shape
    residual = np.zeros((height, width), np.float64)
    total = 0
    for r in range(height):
        for c in range(width):
            k = labels[r, c]
            residual[r, c] = np.float64(planes[2, r, c]) - (
                coefs[k, 0] + coefs[k, 1] * np.float64(planes[0, r, c])
                + coefs[k, 2] * np.float64(planes[1, r, c]))
            if k > 0 and keep[k]:
                total += 1
    rows = np.empty(total, np.int64)
    heights = np.empty(total, np.float32)
    n = 0
    for r in range(height):
        for c in range(width):
            k = labels[r, c]
            if k == 0 or not keep[k]:
                continue
            sum_residual = 0.0
            seen = 0.0
            for rr in range(max(r - radius, 0), min(r + radius + 1, height)):
                for cc in range(max(c - radius, 0), min(c + radius + 1, width)):
                    if labels[rr, cc] == k:
                        sum_residual += residual[rr, cc]
                        seen += 1.0
            level = coefs[k, 0] + coefs[k, 1] * np.float64(planes[0, r, c]) \
                + coefs[k, 2] * np.float64(planes[1, r, c])
            rows[n] = point_index[r, c]
            heights[n] = np.float32(level + sum_residual / seen)
            n += 1
    return rows, heights
