# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The plane-residual trim of refine_labels.

Each region's level seed, its robust residual cut, the windowed residual test and the grouped
medians they use; compiled, each with a numpy twin (switch.NUMPY_ONLY runs the twins).
"""

from __future__ import annotations

import numpy as np
from placing_perception.jit import kernel
from placing_perception.normals import NoiseEstimate
from placing_perception.regions import switch
from placing_perception.regions.config import RegionFilterConfig
from placing_perception.regions.labels import (_drop_small, _join, _label_planes, _near_pairs,
                                               _relabel, _sum_by_label, drop_small_numpy)

__all__ = ['trim_members_numpy', 'trim_cut_numpy', 'window_means_numpy',
           'group_median_deviation_numpy', 'group_median_numpy']


def _trim_and_merge(planes, labels, depth, noise: NoiseEstimate,
                    config: RegionFilterConfig | None, min_points: int) -> np.ndarray:
    """Trim and merge HoPE's regions (see refine_labels)."""
    config = config if config is not None else RegionFilterConfig()
    labels = np.asarray(labels)
    count = int(labels.max()) if labels.size else 0
    if count == 0 or noise.diff_per_z2 <= 0:
        return labels.astype(np.int32)
    depth = np.asarray(depth, np.float32)
    coords = np.asarray(planes).reshape(3, -1)
    diff, root = np.float32(noise.diff_per_z2), np.float32(np.sqrt(2.0))
    members, owner, sigma, z = (trim_members_numpy if switch.NUMPY_ONLY else _trim_members)(
        np.ascontiguousarray(labels).ravel(), depth.ravel(), coords, diff, root)
    seed = _level_seed(z, owner, count, sigma, config)
    seed_labels = np.zeros(labels.shape, np.int32)
    seed_labels.ravel()[members[seed]] = owner[seed] + 1
    n, mean, normal = _label_planes(planes, seed_labels, count)
    # the neighbour differences see only the uncorrelated part of a spatially correlated
    # noise: each region's own robust residual spread (1.4826 x the median |residual|, over
    # the seed's points) measures all of it
    signed, spread, keep = (trim_cut_numpy if switch.NUMPY_ONLY else _trim_cut)(
        members, owner, seed, coords, normal, mean, sigma, count, float(config.trim_min),
        float(config.trim_sigmas), labels.size)
    if config.local_radius > 0:
        keep[members[~_locally_level(labels, members, owner, signed, spread, config)]] = False
    labels = _relabel(keep.reshape(labels.shape), labels)
    if switch.NUMPY_ONLY:
        drop_small_numpy(labels, max(int(min_points), 1))
    else:
        _drop_small(labels, max(int(min_points), 1))
    count = int(labels.max())
    if count == 0:
        return labels
    n, mean, normal = _label_planes(planes, labels, count)
    mean_depth = _sum_by_label(labels.ravel(), depth, count)
    mean_depth /= np.maximum(n, 1)
    # standard error of a region's height: noise / sqrt(independent samples)
    error = noise.diff_rms(mean_depth) / np.sqrt(2.0) * np.sqrt(
        config.noise_pixels / np.maximum(n, 1))
    pairs = _near_pairs(labels, int(config.merge_gap))
    if len(pairs) == 0:
        return labels
    i, j = pairs[:, 0], pairs[:, 1]
    middle = (mean[i] + mean[j]) / 2

    def height_at(k, xy):
        nz = np.maximum(normal[k, 2], 1e-6)
        return mean[k, 2] - (normal[k, 0] * (xy[:, 0] - mean[k, 0])
                             + normal[k, 1] * (xy[:, 1] - mean[k, 1])) / nz

    step = np.abs(height_at(i, middle) - height_at(j, middle))
    # a sensor's systematic depth error (calibration, disparity steps) bends one plane by
    # about a neighbour difference's RMS: that much is always allowed
    systematic = noise.diff_rms((mean_depth[i] + mean_depth[j]) / 2)
    allowed = np.maximum(np.maximum(config.merge_min, systematic),
                         config.merge_sigmas * np.hypot(error[i], error[j]))
    join = step <= allowed
    if not join.any():
        return labels
    return _join(labels, count, i[join], j[join])


def trim_members_numpy(flat, depth, coords, diff, root) -> tuple:
    """
    Return the labelled pixels of the trim: (N,) flat pixels, owners 0..K - 1, noise, heights.

    flat: (H * W,) labels (0 = none); depth: (H * W,) float32 optical z [m]; coords: (3, H * W)
    float32 world x, y, z [m]; diff, root: float32 diff_per_z2 and sqrt(2). The noise: (N,)
    float32 expected RMS of a point [m] (NoiseEstimate.diff_rms / sqrt(2)); the heights: (N,)
    float32 world z. The numpy version of _trim_members.
    """
    members = np.flatnonzero(flat)
    d = depth[members]
    return members, flat[members] - 1, diff * d * d / root, coords[2, members]


@kernel
def _trim_members(flat, depth, coords, diff, root):
    """Compute trim_members_numpy in one pass."""
    total = 0
    for p in range(len(flat)):
        if flat[p] != 0:
            total += 1
    members = np.empty(total, np.int64)
    owner = np.empty(total, flat.dtype)
    sigma = np.empty(total, np.float32)
    z = np.empty(total, np.float32)
    n = 0
    for p in range(len(flat)):
        if flat[p] != 0:
            d = depth[p]
            members[n] = p
            owner[n] = flat[p] - 1
            sigma[n] = diff * d * d / root
            z[n] = coords[2, p]
            n += 1
    return members, owner, sigma, z


def trim_cut_numpy(members, owner, seed, coords, normal, mean, sigma, count: int,
                   trim_min: float, trim_sigmas: float, size: int) -> tuple:
    """
    Return the trim's (N,) signed plane residuals [m], (K,) spreads [m] and (size,) kept mask.

    members, owner, sigma: trim_members_numpy's; seed: (N,) bool the level seed's points;
    coords: (3, size) world x, y, z [m]; normal, mean: (K, 3) the seed planes. The spread:
    1.4826 x the median |residual| over the seed's points of each region; kept: the members
    within max(trim_min, trim_sigmas x max(sigma, spread)) of their plane. The numpy version
    of _trim_cut.
    """
    points = coords[:, members]
    offset = points - mean[owner].T
    near = normal[owner]
    # x, z, then y: the order numpy's einsum summed them in when this was written (so the
    # results equal the earlier ones there), fixed so that both forms agree on any machine
    signed = (near[:, 0] * offset[0] + near[:, 2] * offset[2]) + near[:, 1] * offset[1] + 0.0
    residual = np.abs(signed)
    spread = 1.4826 * group_median_numpy(residual[seed], owner[seed], count)
    cut = np.maximum(trim_min, trim_sigmas * np.maximum(sigma, spread[owner]))
    keep = np.zeros(size, bool)
    keep[members[residual <= cut]] = True
    return signed, spread, keep


@kernel
def _trim_cut(members, owner, seed, coords, normal, mean, sigma, count, trim_min, trim_sigmas,
              size):
    """Compute trim_cut_numpy in one pass over the members and one over the regions."""
    total = len(members)
    signed = np.empty(total, np.float64)
    starts = np.zeros(count + 1, np.int64)
    for n in range(total):
        k = owner[n]
        p = members[n]
        # x, z, then y, as trim_cut_numpy
        signed[n] = ((normal[k, 0] * (coords[0, p] - mean[k, 0])
                      + normal[k, 2] * (coords[2, p] - mean[k, 2]))
                     + normal[k, 1] * (coords[1, p] - mean[k, 1])) + 0.0
        if seed[n]:
            starts[k + 1] += 1
    for k in range(count):
        starts[k + 1] += starts[k]
    fill = starts[:-1].copy()
    grouped = np.empty(starts[count], np.float64)
    for n in range(total):
        if seed[n]:
            grouped[fill[owner[n]]] = abs(signed[n])
            fill[owner[n]] += 1
    spread = np.zeros(count, np.float64)
    for k in range(count):
        if starts[k + 1] > starts[k]:
            spread[k] = 1.4826 * np.median(grouped[starts[k]:starts[k + 1]])
    keep = np.zeros(size, np.bool_)
    for n in range(total):
        cut = _nan_maximum(trim_min, trim_sigmas * _nan_maximum(np.float64(sigma[n]),
                                                                spread[owner[n]]))
        if abs(signed[n]) <= cut:
            keep[members[n]] = True
    return signed, spread, keep


@kernel
def _nan_maximum(a, b):
    """Return np.maximum(a, b) of two float64 scalars (NaN when either is)."""
    if a != a or b != b:
        return np.nan
    return a if a >= b else b


def _locally_level(labels: np.ndarray, members: np.ndarray, owner: np.ndarray,
                   residual: np.ndarray, spread: np.ndarray, config: RegionFilterConfig
                   ) -> np.ndarray:
    """
    Return (N,) bool: the region points whose neighbourhood lies on the region's plane.

    labels: (H, W) regions 1..K; members: (N,) their flat pixels, owner: (N,) region 0..K - 1;
    residual: (N,) signed distance to the region's plane [m]; spread: (K,) the regions'
    robust residual spreads [m]. The |mean residual| over the region's own pixels in a
    (2 local_radius + 1)^2 window may exceed local_sigmas standard errors of such a mean (the
    spread, one independent sample per noise_pixels pixels) only where the noise explains it:
    a ramp's foot (a plank leaving the floor), a blurred rim or a bump rises above the plane
    by a fraction of the noise over many pixels, which a single point's cut cannot see.
    """
    labels = np.ascontiguousarray(labels, np.int32)
    members = np.ascontiguousarray(members, np.int64)
    residual = np.ascontiguousarray(residual, np.float64)
    mean, count = (window_means_numpy if switch.NUMPY_ONLY else _window_means)(
        labels, members, residual, int(config.local_radius))
    error = spread[owner] * np.sqrt(config.noise_pixels / np.maximum(count, 1.0))
    return np.abs(mean) <= config.local_sigmas * error


def window_means_numpy(labels: np.ndarray, members: np.ndarray, residual: np.ndarray,
                       radius: int) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (N,) per member pixel the mean residual over its window and the window's count.

    labels: (H, W) int32; members: (N,) flat labelled pixels, residual: (N,) their values.
    The window: (2 radius + 1)^2 pixels around the pixel, those of the pixel's own label,
    summed row by row (each row's part left to right, then the rows' parts top to bottom).
    The numpy version of _window_means (the same sums in the same order).
    """
    height, width = labels.shape
    values = np.zeros(labels.size)
    values[members] = residual
    values = values.reshape(labels.shape)
    total = np.zeros((height, width))
    count = np.zeros((height, width))
    for du in range(-radius, radius + 1):
        part = np.zeros((height, width))
        seen = np.zeros((height, width))
        for dv in range(-radius, radius + 1):
            rows = slice(max(du, 0), height + min(du, 0))
            cols = slice(max(dv, 0), width + min(dv, 0))
            here = (slice(max(-du, 0), height + min(-du, 0)),
                    slice(max(-dv, 0), width + min(-dv, 0)))
            same = (labels[rows, cols] == labels[here]) & (labels[here] > 0)
            part[here] += np.where(same, values[rows, cols], 0.0)
            seen[here] += same
        total += part
        count += seen
    total, count = total.ravel()[members], count.ravel()[members]
    return total / np.maximum(count, 1.0), count


@kernel
def _window_means(labels, members, residual, radius):
    """
    Compute window_means_numpy, compiled.

    Each member's row part in its own row is shared by the members of the same label above and
    below it; only where the pixel above or below holds another label is the part summed anew.
    """
    height, width = labels.shape
    values = np.zeros(height * width, np.float64)
    for n in range(len(members)):
        values[members[n]] = residual[n]
    part = np.empty(height * width, np.float64)
    part_count = np.empty(height * width, np.float64)
    row = np.empty(len(members), np.int64)
    for n in range(len(members)):
        r, c = members[n] // width, members[n] % width
        row[n] = r
        part[members[n]], part_count[members[n]] = _row_part(labels, values, r, c,
                                                             labels[r, c], radius)
    mean = np.empty(len(members), np.float64)
    count = np.empty(len(members), np.float64)
    for n in range(len(members)):
        r = row[n]
        c = members[n] - r * width
        own = labels[r, c]
        total = 0.0
        seen = 0.0
        for rr in range(max(r - radius, 0), min(r + radius + 1, height)):
            if labels[rr, c] == own:
                total += part[rr * width + c]
                seen += part_count[rr * width + c]
            else:
                other, other_count = _row_part(labels, values, rr, c, own, radius)
                total += other
                seen += other_count
        mean[n] = total / max(seen, 1.0)
        count[n] = seen
    return mean, count


@kernel
def _row_part(labels, values, r, c, own, radius):
    """Return the sum of values and the count of pixels of label own in row r within radius."""
    width = labels.shape[1]
    total = 0.0
    seen = 0.0
    for cc in range(max(c - radius, 0), min(c + radius + 1, width)):
        if labels[r, cc] == own:
            total += values[r * width + cc]
            seen += 1.0
    return total, seen


def _level_seed(z: np.ndarray, owner: np.ndarray, count: int, sigma: np.ndarray,
                config: RegionFilterConfig) -> np.ndarray:
    """
    Return (N,) bool: the points of each region near its median height (its plane's seed).

    z: (N,) world heights [m] of the regions' points, owner: (N,) region 0..count - 1, sigma:
    (N,) expected noise RMS at each point [m]. A point is kept within trim_sigmas robust
    spreads (1.4826 x the median |z - median z|) of its region's median height, or the
    plane-residual cut of its noise, or trim_min. A level surface that HoPE joined to a ramp
    (a plank lying on the floor) keeps its own level and loses the ramp, which would tilt
    the least-squares plane; a tilted or curved surface alone spreads widely and keeps
    nearly all of its points.
    """
    if not switch.NUMPY_ONLY:
        return _level_seed_kernel(np.ascontiguousarray(z), np.ascontiguousarray(owner),
                                  int(count), np.ascontiguousarray(sigma),
                                  float(config.trim_min), float(config.trim_sigmas))
    values = np.ascontiguousarray(z, np.float64)
    groups = np.ascontiguousarray(owner, np.int64)
    middle, deviation = group_median_deviation_numpy(values, groups, int(count))
    level = np.abs(values - middle[groups])
    spread = 1.4826 * deviation
    cut = np.maximum(config.trim_min, config.trim_sigmas * np.maximum(sigma, spread[owner]))
    return level <= cut


@kernel
def _level_seed_kernel(z, owner, count, sigma, trim_min, trim_sigmas):
    """Compute _level_seed's (N,) bool in one grouping of the heights (float64 arithmetic)."""
    values = np.empty(len(z), np.float64)
    groups = np.empty(len(owner), np.int64)
    for n in range(len(z)):
        values[n] = z[n]
        groups[n] = owner[n]
    middle, deviation = _group_median_deviation(values, groups, count)
    seed = np.empty(len(z), np.bool_)
    for n in range(len(z)):
        k = groups[n]
        cut = _nan_maximum(trim_min, trim_sigmas * _nan_maximum(np.float64(sigma[n]),
                                                                1.4826 * deviation[k]))
        seed[n] = abs(values[n] - middle[k]) <= cut
    return seed


def group_median_deviation_numpy(values: np.ndarray, owner: np.ndarray, count: int
                                 ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (count,) per owner the median of values (N,) and the median |value - median|.

    The numpy version of _group_median_deviation (0 for owners without values).
    """
    middle = group_median_numpy(values, owner, count)
    return middle, group_median_numpy(np.abs(values - middle[owner]), owner, count)


@kernel
def _grouped(values, owner, count):
    """Return (count + 1,) group starts and (N,) float64 values ordered by int64 owner."""
    starts = np.zeros(count + 1, np.int64)
    for n in range(len(owner)):
        starts[owner[n] + 1] += 1
    for k in range(count):
        starts[k + 1] += starts[k]
    fill = starts[:-1].copy()
    grouped = np.empty(len(values), np.float64)
    for n in range(len(values)):
        grouped[fill[owner[n]]] = values[n]
        fill[owner[n]] += 1
    return starts, grouped


@kernel
def _group_median_deviation(values, owner, count):
    """Compute group_median_deviation_numpy, compiled (the values grouped once)."""
    starts, grouped = _grouped(values, owner, count)
    middle = np.zeros(count, np.float64)
    deviation = np.zeros(count, np.float64)
    for k in range(count):
        if starts[k + 1] > starts[k]:
            part = grouped[starts[k]:starts[k + 1]]
            middle[k] = np.median(part)
            deviation[k] = np.median(np.abs(part - middle[k]))
    return middle, deviation


def _median_by_owner(values: np.ndarray, owner: np.ndarray, count: int) -> np.ndarray:
    """Return (count,) the median of values (N,) per owner 0..count - 1 (0 when none)."""
    return _group_median(np.ascontiguousarray(values, np.float64),
                         np.ascontiguousarray(owner, np.int64), int(count))


def group_median_numpy(values: np.ndarray, owner: np.ndarray, count: int) -> np.ndarray:
    """Compute the kernel _group_median with numpy (its reference in the tests)."""
    order = np.lexsort((values, owner))
    bounds = np.searchsorted(owner[order], np.arange(count + 1))
    sizes = np.diff(bounds)
    middle = bounds[:-1] + np.maximum(sizes - 1, 0) // 2
    upper = bounds[:-1] + sizes // 2
    ranked = values[order]
    if len(ranked) == 0:
        return np.zeros(count)
    low = ranked[np.minimum(middle, len(ranked) - 1)]
    high = ranked[np.minimum(upper, len(ranked) - 1)]
    return np.where(sizes > 0, (low + high) / 2, 0.0)


@kernel
def _group_median(values, owner, count):
    """Return (count,) the median of float64 values (N,) per int64 owner 0..count - 1."""
    starts, grouped = _grouped(values, owner, count)
    out = np.zeros(count, np.float64)
    for k in range(count):
        if starts[k + 1] > starts[k]:
            out[k] = np.median(grouped[starts[k]:starts[k + 1]])
    return out
