# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Growth of regions on their own planes and the merges of fragments of one plane.

Across small gaps, across bands without depth and across occluders (see the package's
docstring); compiled, each with a numpy twin (switch.NUMPY_ONLY runs the twins).
"""

from __future__ import annotations

import numpy as np
from placing_perception.jit import kernel
from placing_perception.normals import NoiseEstimate
from placing_perception.regions import switch
from placing_perception.regions.config import RegionFilterConfig
from placing_perception.regions.labels import (_join, _label_planes, _near_pairs_within,
                                               _sort_by_label, _sum_by_label)
from placing_perception.regions.trim import group_median_numpy
from scipy import ndimage

__all__ = ['plane_offset_medians_numpy', 'band_counts_numpy', 'band_sides_numpy',
           'held_shares_numpy', 'grow_numpy']


def _grow_on_planes(planes, labels: np.ndarray, mask: np.ndarray, config: RegionFilterConfig,
                    depth, noise: NoiseEstimate, viewpoint=None) -> np.ndarray:
    """
    Let valid points outside every region join a 4-neighbour's region when its plane holds them.

    A point joins when it lies within grow_sigmas robust residual spreads (1.4826 x the
    median |residual|: all of the noise, spatially correlated or not) of the region's
    least-squares plane, or trim_min; repeated grow_steps times (one grid pixel each). HoPE's
    normal gate drops a level surface's noisiest points (a normal needs a window of them);
    the plane of the region around them does not.
    """
    count = int(labels.max()) if labels.size else 0
    if count == 0 or config.grow_steps < 1:
        return labels
    n, mean, normal = _label_planes(planes, labels, count)
    flat = labels.ravel()
    # float32: every use takes the coordinates into float64 arithmetic, converted exactly
    coords = np.asarray(planes).reshape(3, -1)
    nz = np.maximum(normal[:, 2], 1e-6)
    slope_x, slope_y = -normal[:, 0] / nz, -normal[:, 1] / nz
    if switch.NUMPY_ONLY:
        offsets = plane_offset_medians_numpy
    else:
        offsets = _plane_offset_medians
    spread = 1.4826 * offsets(np.ascontiguousarray(flat, np.int64), coords, mean, slope_x,
                              slope_y, count)
    # a region that scatters more than the frame's level surfaces (a film, a bumpy top) grows
    # with the frame's typical spread at its depth, not with its own
    mean_depth = _sum_by_label(flat, np.asarray(depth), count) / np.maximum(n, 1)
    expected = np.maximum(noise.diff_rms(mean_depth).astype(np.float64) / np.sqrt(2.0), 1e-9)
    big = n >= _TYPICAL_POINTS
    typical = np.median(spread[big] / expected[big]) if big.any() else np.inf
    scale = np.minimum(spread, typical * expected)
    gate = np.maximum(config.trim_min, config.grow_sigmas * scale)
    band_gate = np.maximum(config.trim_min, config.band_sigmas * scale)
    labels = grow_numpy(labels, mask, coords, mean, slope_x, slope_y, gate,
                        int(config.grow_steps)) if switch.NUMPY_ONLY else _grow(
        labels.astype(np.int32), mask, coords, mean, slope_x, slope_y, gate,
        int(config.grow_steps))
    return _merge_on_planes(labels, count, (coords, mean, slope_x, slope_y), gate, config,
                            mask, band_gate, viewpoint)


def plane_offset_medians_numpy(flat, coords, mean, slope_x, slope_y, count: int) -> np.ndarray:
    """
    Return (count,) per label 1..count the median |offset| of its points from its plane.

    flat: (N,) int64 labels (0 = none); coords: (3, N) float32 x, y, z [m]; mean (K, 3),
    slope_x, slope_y (K,): each label's plane z = mean z + slope . (x, y) - mean (x, y). The
    numpy version of _plane_offset_medians.
    """
    x, y, z = coords
    members = np.flatnonzero(flat)
    k = flat[members] - 1
    offset = np.abs(z[members] - mean[k, 2] - slope_x[k] * (x[members] - mean[k, 0])
                    - slope_y[k] * (y[members] - mean[k, 1]))
    return group_median_numpy(offset, k, count)


@kernel
def _plane_offset_medians(flat, coords, mean, slope_x, slope_y, count):
    """Compute plane_offset_medians_numpy in one pass (the offsets grouped as they are made)."""
    starts = np.zeros(count + 1, np.int64)
    for p in range(len(flat)):
        if flat[p] > 0:
            starts[flat[p]] += 1
    for k in range(count):
        starts[k + 1] += starts[k]
    fill = starts[:-1].copy()
    grouped = np.empty(starts[count], np.float64)
    for p in range(len(flat)):
        if flat[p] > 0:
            k = flat[p] - 1
            grouped[fill[k]] = abs(coords[2, p] - mean[k, 2]
                                   - slope_x[k] * (coords[0, p] - mean[k, 0])
                                   - slope_y[k] * (coords[1, p] - mean[k, 1]))
            fill[k] += 1
    out = np.zeros(count, np.float64)
    for k in range(count):
        if starts[k + 1] > starts[k]:
            out[k] = np.median(grouped[starts[k]:starts[k + 1]])
    return out


def _merge_on_planes(labels: np.ndarray, count: int, plane: tuple, gate: np.ndarray,
                     config: RegionFilterConfig, mask: np.ndarray, band_gate: np.ndarray,
                     viewpoint=None) -> np.ndarray:
    """
    Join regions within held_gap pixels when the larger one's plane holds the smaller one.

    Held: at least merge_share of the smaller region's points lie within the larger one's
    growth gate (gate: (K,) [m]; plane: (x, y, z) (N,) grid coordinates [m], the planes'
    (K, 3) means and (K,) slopes in x and y). A fragment of a level surface cut off by an
    occluder's shadow, by noise or by a band without depth is held; a lid, a step or a ramp
    next to it is not; only a fragment of at most fragment_share of the larger region's
    points joins (compiled: _held_shares). Regions that do not touch but come within band_gap
    pixels join whatever their sizes when each plane holds the other's points and what lies
    between them is a band without depth (see _band_pairs); regions of one plane farther
    apart join across occluders (see _occluder_pairs).
    """
    pairs, touching = _near_pairs_within(labels, max(int(config.held_gap),
                                                     int(config.band_gap)), int(config.held_gap))
    hidden = _occluder_pairs(labels, mask, plane, band_gate, config, pairs, viewpoint)
    if len(pairs) == 0:
        return _join(labels, count, *hidden) if len(hidden[0]) else labels
    flat = labels.ravel()
    members = np.flatnonzero(flat)
    members, bounds = _sort_by_label(members, flat[members], count)
    sizes = np.diff(bounds)
    small = np.where(sizes[pairs[:, 0]] <= sizes[pairs[:, 1]], pairs[:, 0], pairs[:, 1])
    large = np.where(small == pairs[:, 0], pairs[:, 1], pairs[:, 0])
    coords, mean, slope_x, slope_y = plane
    arguments = (members.astype(np.int64), bounds.astype(np.int64), coords,
                 np.ascontiguousarray(mean, np.float64), np.ascontiguousarray(slope_x),
                 np.ascontiguousarray(slope_y), np.ascontiguousarray(gate, np.float64),
                 small.astype(np.int64), large.astype(np.int64))
    held = (held_shares_numpy if switch.NUMPY_ONLY else _held_shares)(*arguments)
    # a fragment: much smaller than the surface it joins (two boxes of one height side by
    # side are two surfaces)
    join = ((sizes[small] > 0) & (held >= config.merge_share)
            & (sizes[small] <= config.fragment_share * sizes[large]))
    join &= touching
    if config.band_gap > 0:
        loose = (held_shares_numpy if switch.NUMPY_ONLY else _held_shares)(
            *arguments[:6], np.ascontiguousarray(band_gate, np.float64), *arguments[7:])
        join |= _band_pairs(labels, mask, plane, band_gate, config, pairs, loose)
    if not join.any() and not len(hidden[0]):
        return labels
    return _join(labels, count, np.concatenate([small[join], hidden[0]]),
                 np.concatenate([large[join], hidden[1]]))


def _band_pairs(labels: np.ndarray, mask: np.ndarray, plane: tuple, gate: np.ndarray,
                config: RegionFilterConfig, pairs: np.ndarray, held: np.ndarray
                ) -> np.ndarray:
    """
    Return (M,) bool: the pairs of regions (M, 2) that are one surface across a band.

    The band of a pair: the pixels of neither region within band_gap pixels (Chebyshev) of
    both. The pair is one surface when the band is not empty, at most band_off_share of its
    pixels are valid and off both planes (beyond gate: (K,) [m], band_sigmas robust residual
    spreads; the band's valid points are those that did not grow on a plane), the rest
    having no depth or lying on a plane, and the larger region's plane holds merge_share of
    the smaller one's points within the same gate (held). Dropouts and pixels whose normals
    failed split a far, noisy floor into pieces; the crack between two boxes of one height
    shows the floor or their sides, a step its wall, an object between two pieces its top.
    """
    out = np.zeros(len(pairs), bool)
    chosen = np.flatnonzero(held >= config.merge_share)
    if config.band_gap < 1 or len(chosen) == 0:
        return out
    coords, mean, slope_x, slope_y = plane
    counts = (band_counts_numpy if switch.NUMPY_ONLY else _band_counts)(
        np.ascontiguousarray(labels, np.int32), np.ascontiguousarray(mask, bool), coords,
        np.ascontiguousarray(mean, np.float64), np.ascontiguousarray(slope_x, np.float64),
        np.ascontiguousarray(slope_y, np.float64), np.ascontiguousarray(gate, np.float64),
        pairs[chosen, 0].astype(np.int64) + 1, pairs[chosen, 1].astype(np.int64) + 1,
        int(config.band_gap))
    total = counts.sum(axis=1)
    out[chosen] = (total > 0) & (counts[:, 1] <= config.band_off_share * total)
    return out


def band_counts_numpy(labels, mask, coords, mean, slope_x, slope_y, gate, first, second, gap):
    """
    Return (P, 3) per pair of labels the band's pixels on a plane, off them, without depth.

    labels: (H, W) int32 regions 1..K; mask: (H, W) valid; coords: (3, H W) grid x, y, z
    [m]; mean (K, 3), slope_x, slope_y, gate (K,) the regions' planes and gates [m];
    first, second: (P,) the pairs' labels 1..K; gap [pixels]. Off: valid and beyond both
    gates. The numpy version of _band_counts.
    """
    x, y, z = (c.reshape(labels.shape) for c in coords)
    out = np.zeros((len(first), 3), np.int64)
    for row, (a, b) in enumerate(zip(first, second)):
        near_a = _chebyshev_dilation(labels == a, gap)
        near_b = _chebyshev_dilation(labels == b, gap)
        band = near_a & near_b & (labels != a) & (labels != b)
        off_planes = np.ones(labels.shape, bool)
        for k in (a - 1, b - 1):
            off = np.abs(z - mean[k, 2] - slope_x[k] * (x - mean[k, 0])
                         - slope_y[k] * (y - mean[k, 1]))
            off_planes &= off > gate[k]
        out[row, 0] = np.count_nonzero(band & mask & ~off_planes)
        out[row, 1] = np.count_nonzero(band & mask & off_planes)
        out[row, 2] = np.count_nonzero(band & ~mask)
    return out


@kernel
def _label_boxes(labels, count):
    """Return (count + 1, 4) int64 row and column bounds (low, high inclusive) per label."""
    height, width = labels.shape
    boxes = np.empty((count + 1, 4), np.int64)
    boxes[:, 0] = height
    boxes[:, 1] = -1
    boxes[:, 2] = width
    boxes[:, 3] = -1
    for r in range(height):
        for c in range(width):
            k = labels[r, c]
            if 0 < k <= count:
                boxes[k, 0] = min(boxes[k, 0], r)
                boxes[k, 1] = max(boxes[k, 1], r)
                boxes[k, 2] = min(boxes[k, 2], c)
                boxes[k, 3] = max(boxes[k, 3], c)
    return boxes


@kernel
def _near_label(labels, a, top, bottom, left, right, gap):
    """
    Return (bottom - top + 1, right - left + 1) bool: box pixels within gap of label a.

    Chebyshev distance, the box's rows top..bottom and columns left..right inside the image;
    two passes that keep the last pixel of a seen along each row, then each column.
    """
    height, width = labels.shape
    low, high = max(top - gap, 0), min(bottom + gap, height - 1)
    rows = np.zeros((high - low + 1, right - left + 1), np.bool_)
    for r in range(low, high + 1):
        last = -2 * gap - 2
        for c in range(max(left - gap, 0), min(right + gap, width - 1) + 1):
            if labels[r, c] == a:
                last = c
            if left <= c - gap <= right and c - last <= 2 * gap:
                rows[r - low, c - gap - left] = True
        # the columns whose windows reach beyond the image's right edge
        for c in range(max(width - gap, left), right + 1):
            if c + gap > width - 1 and c - last <= gap:
                rows[r - low, c - left] = True
    out = np.zeros((bottom - top + 1, right - left + 1), np.bool_)
    for c in range(right - left + 1):
        last = -2 * gap - 2
        for r in range(low, high + 1):
            if rows[r - low, c]:
                last = r
            if top <= r - gap <= bottom and r - last <= 2 * gap:
                out[r - gap - top, c] = True
        for r in range(max(height - gap, top), bottom + 1):
            if r + gap > height - 1 and r - last <= gap:
                out[r - top, c] = True
    return out


@kernel
def _pair_band(labels, boxes, a, b, gap):
    """
    Return (M,) the flat pixels of neither region a nor b within gap of both.

    Searched in the overlap of the two regions' boxes grown by gap, row by row.
    """
    height, width = labels.shape
    top = max(max(boxes[a, 0], boxes[b, 0]) - gap, 0)
    bottom = min(min(boxes[a, 1], boxes[b, 1]) + gap, height - 1)
    left = max(max(boxes[a, 2], boxes[b, 2]) - gap, 0)
    right = min(min(boxes[a, 3], boxes[b, 3]) + gap, width - 1)
    if top > bottom or left > right:
        return np.zeros(0, np.int64)
    near = (_near_label(labels, a, top, bottom, left, right, gap)
            & _near_label(labels, b, top, bottom, left, right, gap))
    out = np.empty(near.size, np.int64)
    count = 0
    for r in range(top, bottom + 1):
        for c in range(left, right + 1):
            if near[r - top, c - left] and labels[r, c] != a and labels[r, c] != b:
                out[count] = r * width + c
                count += 1
    return out[:count]


@kernel
def _plane_offset(coords, flat, mean, slope_x, slope_y, k):
    """Return the signed height [m] of grid point flat over region k's plane."""
    return (np.float64(coords[2, flat]) - mean[k, 2]
            - slope_x[k] * (np.float64(coords[0, flat]) - mean[k, 0])
            - slope_y[k] * (np.float64(coords[1, flat]) - mean[k, 1]))


@kernel
def _band_counts(labels, mask, coords, mean, slope_x, slope_y, gate, first, second, gap):
    """Compute band_counts_numpy, compiled (each pair within its grown boxes' overlap)."""
    width = labels.shape[1]
    boxes = _label_boxes(labels, max(first.max(), second.max()))
    out = np.zeros((len(first), 3), np.int64)
    for row in range(len(first)):
        a, b = first[row], second[row]
        for flat in _pair_band(labels, boxes, a, b, gap):
            if not mask[flat // width, flat % width]:
                out[row, 2] += 1
                continue
            kind = 1
            for k in (a - 1, b - 1):
                if abs(_plane_offset(coords, flat, mean, slope_x, slope_y, k)) <= gate[k]:
                    kind = 0
            out[row, kind] += 1
    return out


def _chebyshev_dilation(inside: np.ndarray, gap: int) -> np.ndarray:
    """Return (H, W) bool: the pixels within gap pixels (Chebyshev) of an inside pixel."""
    height, width = inside.shape
    out = inside.copy()
    for du in range(-gap, gap + 1):
        for dv in range(-gap, gap + 1):
            out[max(du, 0):height + min(du, 0), max(dv, 0):width + min(dv, 0)] |= inside[
                max(-du, 0):height + min(-du, 0), max(-dv, 0):width + min(-dv, 0)]
    return out


def _occluder_pairs(labels: np.ndarray, mask: np.ndarray, plane: tuple, gate: np.ndarray,
                    config: RegionFilterConfig, near: np.ndarray, viewpoint=None) -> tuple:
    """
    Return (M,) small and (M,) large regions 0..K - 1: pairs of one plane behind occluders.

    A pair: regions whose image boxes come within 2 occluder_gap pixels of each other and
    that are not near (P, 2), the pairs within max(held_gap, band_gap) pixels, which the
    band merge and its crack test judge (a rib on a top, a crack: two surfaces). They join
    when one plane explains both: merge_share of the smaller region's points lie on the
    larger one's plane within the wider of their gates (gate: (K,) [m], band_sigmas robust
    residual spreads at each region's own depth); and the plane continues behind what lies
    between them: of the band's pixels (neither region's, within occluder_gap pixels of
    both) at most occluder_behind_share are behind a plane (valid, beyond the gate on the far
    side from the viewpoint: the floor through a gap, a hole, a step down), the others have
    no depth, lie on a plane or in front of both (an object standing on the surface, its
    sides, the mixed pixels at its edges). plane: (coords (3, H W), mean (K, 3), slope_x,
    slope_y (K,)) as in _merge_on_planes; viewpoint: (3,) [m] or None (above every plane).
    """
    empty = (np.zeros(0, np.int64), np.zeros(0, np.int64))
    gap = int(config.occluder_gap)
    count = int(labels.max()) if labels.size else 0
    if gap < 1 or count < 2:
        return empty
    small, large = _box_pairs(labels, count, 2 * gap, near)
    if len(small) == 0:
        return empty
    coords, mean, slope_x, slope_y = plane
    pair_gate = np.ascontiguousarray(np.maximum(gate[small], gate[large]), np.float64)
    flat = labels.ravel()
    members = np.flatnonzero(flat)
    members, bounds = _sort_by_label(members, flat[members], count)
    held = (held_shares_numpy if switch.NUMPY_ONLY else _held_shares)(
        members.astype(np.int64), bounds.astype(np.int64), coords,
        np.ascontiguousarray(mean[large], np.float64),
        np.ascontiguousarray(slope_x[large], np.float64),
        np.ascontiguousarray(slope_y[large], np.float64), pair_gate, small.astype(np.int64),
        np.arange(len(large), dtype=np.int64))
    chosen = np.flatnonzero(held >= config.merge_share)
    if len(chosen) == 0:
        return empty
    side = np.ones(len(mean))
    if viewpoint is not None:
        vx, vy, vz = np.asarray(viewpoint, np.float64).reshape(3)
        side = np.where(vz >= mean[:, 2] + slope_x * (vx - mean[:, 0])
                        + slope_y * (vy - mean[:, 1]), 1.0, -1.0)
    counts = (band_sides_numpy if switch.NUMPY_ONLY else _band_sides)(
        np.ascontiguousarray(labels, np.int32), np.ascontiguousarray(mask, bool), coords,
        np.ascontiguousarray(mean, np.float64), np.ascontiguousarray(slope_x, np.float64),
        np.ascontiguousarray(slope_y, np.float64), pair_gate[chosen], side,
        small[chosen].astype(np.int64) + 1, large[chosen].astype(np.int64) + 1, gap)
    total = counts.sum(axis=1)
    join = (total > 0) & (counts[:, 2] <= config.occluder_behind_share * total)
    return small[chosen[join]], large[chosen[join]]


def _box_pairs(labels: np.ndarray, count: int, reach: int, near: np.ndarray) -> tuple:
    """
    Return (M,) small and (M,) large labels - 1 of the pairs whose boxes come within reach.

    Boxes: each label's row and column bounds in the (H, W) labels; within reach pixels
    (Chebyshev) of each other; the pairs in near (P, 2) are left out; small has at most as
    many pixels as large.
    """
    found = ndimage.find_objects(labels, count)
    box = np.array([(f[0].start, f[0].stop - 1, f[1].start, f[1].stop - 1) if f is not None
                    else (0, -1 - 2 * reach, 0, -1 - 2 * reach) for f in found], np.int64)
    rows = np.maximum(box[:, None, 0] - box[None, :, 1], box[None, :, 0] - box[:, None, 1])
    cols = np.maximum(box[:, None, 2] - box[None, :, 3], box[None, :, 2] - box[:, None, 3])
    present = np.array([f is not None for f in found])
    close = (np.maximum(rows, cols) <= reach) & present[:, None] & present[None, :]
    first, second = np.nonzero(np.triu(close, 1))
    if len(near):
        keep = ~np.isin(first * count + second, near[:, 0] * count + near[:, 1])
        first, second = first[keep], second[keep]
    sizes = np.bincount(labels.ravel(), minlength=count + 1)[1:]
    swap = sizes[first] > sizes[second]
    return np.where(swap, second, first), np.where(swap, first, second)


def band_sides_numpy(labels, mask, coords, mean, slope_x, slope_y, gate, side, first, second,
                     gap):
    """
    Return (P, 4) per pair the band's pixels on a plane, in front, behind, without depth.

    labels: (H, W) int32 regions 1..K; mask: (H, W) valid; coords: (3, H W) grid x, y, z
    [m]; mean (K, 3), slope_x, slope_y (K,) the regions' planes; gate: (P,) the pairs' gates
    [m]; side: (K,) +1 / -1, the viewpoint above / below each plane; first, second: (P,) the
    pairs' labels 1..K; gap [pixels]: the band, pixels of neither within gap of both. On: a
    valid pixel within the gate of either plane; behind: else beyond the gate on the far side
    of either plane; in front: beyond it on the viewpoint's side of both. The numpy version of
    _band_sides.
    """
    x, y, z = (c.reshape(labels.shape).astype(np.float64) for c in coords)
    out = np.zeros((len(first), 4), np.int64)
    for row, (a, b) in enumerate(zip(first, second)):
        band = (_chebyshev_dilation(labels == a, gap) & _chebyshev_dilation(labels == b, gap)
                & (labels != a) & (labels != b))
        on = np.zeros(labels.shape, bool)
        behind = np.zeros(labels.shape, bool)
        for k in (a - 1, b - 1):
            off = z - mean[k, 2] - slope_x[k] * (x - mean[k, 0]) - slope_y[k] * (y - mean[k, 1])
            on |= np.abs(off) <= gate[row]
            behind |= off * side[k] < 0
        valid = band & mask
        out[row, 0] = np.count_nonzero(valid & on)
        out[row, 1] = np.count_nonzero(valid & ~on & ~behind)
        out[row, 2] = np.count_nonzero(valid & ~on & behind)
        out[row, 3] = np.count_nonzero(band & ~mask)
    return out


@kernel
def _band_sides(labels, mask, coords, mean, slope_x, slope_y, gate, side, first, second, gap):
    """Compute band_sides_numpy, compiled (each pair within its grown boxes' overlap)."""
    width = labels.shape[1]
    boxes = _label_boxes(labels, max(first.max(), second.max()))
    out = np.zeros((len(first), 4), np.int64)
    for row in range(len(first)):
        a, b = first[row], second[row]
        for flat in _pair_band(labels, boxes, a, b, gap):
            if not mask[flat // width, flat % width]:
                out[row, 3] += 1
                continue
            on = False
            behind = False
            for k in (a - 1, b - 1):
                off = _plane_offset(coords, flat, mean, slope_x, slope_y, k)
                on = on or abs(off) <= gate[row]
                behind = behind or off * side[k] < 0
            out[row, 0 if on else (2 if behind else 1)] += 1
    return out


def held_shares_numpy(members, bounds, coords, mean, slope_x, slope_y, gate, small, large):
    """
    Return (M,) per pair the share of small's points within large's gate of large's plane.

    members: (N,) flat pixels sorted by region, bounds: (K + 1,); coords: (3, P) grid
    x, y, z [m]; mean (K, 3), slope_x, slope_y, gate (K,); small, large: (M,) regions 0..K - 1.
    The numpy version of _held_shares.
    """
    x, y, z = coords
    shares = np.zeros(len(small))
    for m, (a, b) in enumerate(zip(small, large)):
        pixels = members[bounds[a]:bounds[a + 1]]
        if len(pixels):
            off = np.abs(z[pixels] - mean[b, 2] - slope_x[b] * (x[pixels] - mean[b, 0])
                         - slope_y[b] * (y[pixels] - mean[b, 1]))
            shares[m] = np.count_nonzero(off <= gate[b]) / len(pixels)
    return shares


@kernel
def _held_shares(members, bounds, coords, mean, slope_x, slope_y, gate, small, large):
    """Compute held_shares_numpy, compiled."""
    shares = np.zeros(len(small), np.float64)
    for m in range(len(small)):
        a, b = small[m], large[m]
        start, stop = bounds[a], bounds[a + 1]
        if stop <= start:
            continue
        held = 0
        for n in range(start, stop):
            p = members[n]
            off = abs(np.float64(coords[2, p]) - mean[b, 2]
                      - slope_x[b] * (np.float64(coords[0, p]) - mean[b, 0])
                      - slope_y[b] * (np.float64(coords[1, p]) - mean[b, 1]))
            if off <= gate[b]:
                held += 1
        shares[m] = held / (stop - start)
    return shares


_TYPICAL_POINTS = 200  # regions this large set the frame's typical residual spread


def grow_numpy(labels, mask, coords, mean, slope_x, slope_y, gate, steps: int) -> np.ndarray:
    """Compute the kernel _grow with numpy (its reference in the tests)."""
    labels = labels.astype(np.int32, copy=True)
    x, y, z = coords
    free = mask & (labels == 0)
    for _ in range(steps):
        best = np.zeros(labels.shape, np.int32)
        best[1:] = np.maximum(best[1:], labels[:-1])
        best[:-1] = np.maximum(best[:-1], labels[1:])
        best[:, 1:] = np.maximum(best[:, 1:], labels[:, :-1])
        best[:, :-1] = np.maximum(best[:, :-1], labels[:, 1:])
        chosen = np.flatnonzero((free & (best > 0)).ravel())
        if len(chosen) == 0:
            break
        k = best.ravel()[chosen] - 1
        off = np.abs(z[chosen] - mean[k, 2] - slope_x[k] * (x[chosen] - mean[k, 0])
                     - slope_y[k] * (y[chosen] - mean[k, 1]))
        join = off <= gate[k]
        if not join.any():
            break
        labels.ravel()[chosen[join]] = k[join] + 1
        free.ravel()[chosen[join]] = False
    return labels


@kernel
def _grow(labels, mask, coords, mean, slope_x, slope_y, gate, steps):
    """Grow (H, W) int32 labels on their planes steps times (see _grow_on_planes)."""
    height, width = labels.shape
    for _ in range(steps):
        before = labels.copy()
        joined = 0
        for r in range(height):
            for c in range(width):
                if before[r, c] != 0 or not mask[r, c]:
                    continue
                best = 0
                if r > 0 and before[r - 1, c] > best:
                    best = before[r - 1, c]
                if r + 1 < height and before[r + 1, c] > best:
                    best = before[r + 1, c]
                if c > 0 and before[r, c - 1] > best:
                    best = before[r, c - 1]
                if c + 1 < width and before[r, c + 1] > best:
                    best = before[r, c + 1]
                if best == 0:
                    continue
                k = best - 1
                flat = r * width + c
                off = abs(coords[2, flat] - mean[k, 2]
                          - slope_x[k] * (coords[0, flat] - mean[k, 0])
                          - slope_y[k] * (coords[1, flat] - mean[k, 1]))
                if off <= gate[k]:
                    labels[r, c] = best
                    joined += 1
        if joined == 0:
            break
    return labels
