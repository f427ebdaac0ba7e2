# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Label bookkeeping on the organized grid.

Per-label sums and planes, pixels sorted by label, region boundaries, near pairs of labels,
joining and relabelling; compiled, each with a numpy twin (switch.NUMPY_ONLY runs the twins).
"""

from __future__ import annotations

import numpy as np
from placing_perception.hope import _components_4
from placing_perception.jit import kernel
from placing_perception.regions import switch

__all__ = ['label_planes_numpy', 'drop_small_numpy', 'near_pairs_numpy', 'relabel_numpy']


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
    if not switch.NUMPY_ONLY:
        return _boundary_kernel(np.ascontiguousarray(labels))
    edge = np.zeros(labels.shape, bool)
    edge[:, 1:] |= labels[:, 1:] != labels[:, :-1]
    edge[:, :-1] |= labels[:, :-1] != labels[:, 1:]
    edge[1:] |= labels[1:] != labels[:-1]
    edge[:-1] |= labels[:-1] != labels[1:]
    edge[[0, -1]] = True
    edge[:, [0, -1]] = True
    return edge & (labels > 0)


@kernel
def _boundary_kernel(labels):
    """Compute _boundary in one pass."""
    height, width = labels.shape
    edge = np.zeros((height, width), np.bool_)
    for r in range(height):
        for c in range(width):
            own = labels[r, c]
            if own > 0:
                edge[r, c] = (r == 0 or r == height - 1 or c == 0 or c == width - 1
                              or labels[r - 1, c] != own or labels[r + 1, c] != own
                              or labels[r, c - 1] != own or labels[r, c + 1] != own)
    return edge


def _sort_by_label(positions: np.ndarray, labels: np.ndarray, count: int
                   ) -> tuple[np.ndarray, np.ndarray]:
    """
    Sort positions (N,) stably by their labels in 1..count.

    Return the sorted positions and the (count + 1,) bounds of each label's run.
    """
    if switch.NUMPY_ONLY:
        order = np.argsort(labels.astype(np.int16 if count < 32767 else np.int32),
                           kind='stable')
        bounds = np.searchsorted(labels[order], np.arange(1, count + 2))
        return positions[order], bounds
    return _counting_sort(np.ascontiguousarray(positions), np.ascontiguousarray(labels),
                          int(count))


@kernel
def _counting_sort(positions, labels, count):
    """
    Compute _sort_by_label's stable sort by counting (labels 0..count, larger ones last).

    Return the sorted positions and the (count + 1,) int64 bounds: the starts of labels
    1..count and the end of label count.
    """
    starts = np.zeros(count + 3, np.int64)
    for n in range(len(labels)):
        starts[min(labels[n], count + 1) + 1] += 1
    for k in range(count + 2):
        starts[k + 1] += starts[k]
    bounds = starts[1:count + 2].copy()
    out = np.empty_like(positions)
    for n in range(len(labels)):
        bucket = min(labels[n], count + 1)
        out[starts[bucket]] = positions[n]
        starts[bucket] += 1
    return out, bounds


def _label_planes(planes, labels, count):
    """
    Return per label 1..count: point count (K,), mean (K, 3) and unit normal (K, 3), +z up.

    Moments in one compiled pass over the labelled pixels (label_planes_numpy with
    switch.NUMPY_ONLY: the same sums in the same order); coordinates are taken relative to the
    first labelled point, so the float64 sums of squares stay exact enough.
    """
    if switch.NUMPY_ONLY:
        return label_planes_numpy(planes, labels, count)
    sums, origin = _label_sums(np.asarray(planes).reshape(3, -1), np.asarray(labels).ravel(),
                               int(count))
    return _planes_from_sums(sums, origin)


def _planes_from_sums(sums: np.ndarray, origin: np.ndarray):
    """Return _label_planes' (n, mean, normal) from the (K, 10) sums about origin (3,)."""
    n = sums[:, 0]
    safe = np.maximum(n, 1.0)
    mean = sums[:, 1:4] / safe[:, None]
    cov = np.empty((len(n), 3, 3))
    for row, (i, j) in enumerate(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
        cov[:, i, j] = cov[:, j, i] = sums[:, 4 + row] / safe - mean[:, i] * mean[:, j]
    normal = np.linalg.eigh(cov)[1][:, :, 0]
    normal *= np.where(normal[:, 2:3] < 0, -1.0, 1.0)
    return n, mean + origin, normal


@kernel
def _label_sums(coords, flat, count):
    """
    Return (count, 10) per-label sums (n, x, y, z, xx, xy, xz, yy, yz, zz) and the origin (3,).

    coords: (3, N) float [m]; flat: (N,) labels 0..count (0: none); coordinates in float64
    about the first labelled point (origin; zero when none).
    """
    sums = np.zeros((count, 10), np.float64)
    origin = np.zeros(3, np.float64)
    first = True
    for p in range(len(flat)):
        label = flat[p]
        if label <= 0:
            continue
        if first:
            for axis in range(3):
                origin[axis] = np.float64(coords[axis, p])
            first = False
        x = np.float64(coords[0, p]) - origin[0]
        y = np.float64(coords[1, p]) - origin[1]
        z = np.float64(coords[2, p]) - origin[2]
        row = sums[label - 1]
        row[0] += 1.0
        row[1] += x
        row[2] += y
        row[3] += z
        row[4] += x * x
        row[5] += x * y
        row[6] += x * z
        row[7] += y * y
        row[8] += y * z
        row[9] += z * z
    return sums, origin


def _sum_by_label(flat: np.ndarray, weights: np.ndarray, count: int) -> np.ndarray:
    """
    Return (count,) the float64 sums of weights (N,) per label 1..count of flat (N,).

    Compiled: np.bincount's sums in its order, without its float64 copy of the weights.
    """
    weights = np.asarray(weights).ravel()
    if switch.NUMPY_ONLY:
        return np.bincount(flat, weights=weights, minlength=count + 1)[1:count + 1]
    return _label_totals(np.asarray(flat).ravel(), weights, int(count))


@kernel
def _label_totals(flat, weights, count):
    """Compute _sum_by_label, compiled (labels beyond count are ignored)."""
    out = np.zeros(count, np.float64)
    for p in range(len(flat)):
        label = flat[p]
        if 0 < label <= count:
            out[label - 1] += np.float64(weights[p])
    return out


def label_planes_numpy(planes, labels, count):
    """Compute _label_planes with numpy bincounts (its reference in the tests)."""
    flat = labels.ravel()
    chosen = np.flatnonzero(flat)
    owner = flat[chosen]
    coords = planes.reshape(3, -1)[:, chosen].astype(np.float64)
    origin = coords[:, :1] if coords.shape[1] else np.zeros((3, 1))
    x, y, z = coords - origin
    size = count + 1

    def total(weights):
        return np.bincount(owner, weights=weights, minlength=size)[1:]

    n = np.bincount(owner, minlength=size)[1:].astype(np.float64)
    safe = np.maximum(n, 1.0)
    mean = np.stack([total(x), total(y), total(z)], axis=1) / safe[:, None]
    cov = np.empty((count, 3, 3))
    for i, j, a, b in ((0, 0, x, x), (0, 1, x, y), (0, 2, x, z), (1, 1, y, y), (1, 2, y, z),
                       (2, 2, z, z)):
        cov[:, i, j] = cov[:, j, i] = total(a * b) / safe - mean[:, i] * mean[:, j]
    normal = np.linalg.eigh(cov)[1][:, :, 0]
    normal *= np.where(normal[:, 2:3] < 0, -1.0, 1.0)
    return n, mean + origin.T, normal


def drop_small_numpy(labels: np.ndarray, min_points: int) -> None:
    """Set to 0 in place the (H, W) labels with fewer than min_points pixels (_drop_small)."""
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    labels[(sizes < min_points)[labels]] = 0


@kernel
def _drop_small(labels, min_points):
    """Compute drop_small_numpy, compiled."""
    height, width = labels.shape
    sizes = np.zeros(labels.max() + 1, np.int64)
    for r in range(height):
        for c in range(width):
            sizes[labels[r, c]] += 1
    for r in range(height):
        for c in range(width):
            if labels[r, c] > 0 and sizes[labels[r, c]] < min_points:
                labels[r, c] = 0


def _near_pairs(labels: np.ndarray, gap: int) -> np.ndarray:
    """Return near_pairs_numpy's pairs, compiled (every pair of labels within gap pixels)."""
    return _near_pairs_within(labels, gap, gap)[0]


def _near_pairs_within(labels: np.ndarray, gap: int, close: int) -> tuple:
    """
    Return near_pairs_numpy's pairs within gap pixels and (P,) bool: those within close.

    Compiled: with few labels (_PAIR_TABLE) one pass keeps each pair's nearest distance in a
    table, else pairs are listed with repeats and made unique.
    """
    if switch.NUMPY_ONLY or gap < 1:
        pairs = near_pairs_numpy(labels, gap)
        near = near_pairs_numpy(labels, min(close, gap))
        return pairs, _rows_in(pairs, near, labels)
    labels = np.ascontiguousarray(labels, np.int32)
    count = int(labels.max()) if labels.size else 0
    if count <= _PAIR_TABLE:
        pairs, nearest = _near_pair_gaps(labels, int(gap), count)
        return pairs, nearest <= close
    pairs = _listed_pairs(labels, gap)
    return pairs, _rows_in(pairs, _listed_pairs(labels, min(close, gap)), labels)


def _listed_pairs(labels: np.ndarray, gap: int) -> np.ndarray:
    """Return the unique pairs of _near_pairs_kernel's list."""
    found = _near_pairs_kernel(labels, int(gap)) if gap >= 1 else np.zeros((0, 2), np.int64)
    if len(found) == 0:
        return np.zeros((0, 2), np.int64)
    base = int(labels.max()) + 1
    keys = np.unique(found[:, 0] * base + found[:, 1])
    return np.stack([keys // base, keys % base], axis=1) - 1


def _rows_in(pairs: np.ndarray, subset: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Return (P,) bool: the rows of pairs (P, 2) that are rows of subset."""
    if len(subset) == 0 or len(pairs) == 0:
        return np.zeros(len(pairs), bool)
    base = int(labels.max()) + 1
    return np.isin(pairs[:, 0] * base + pairs[:, 1], subset[:, 0] * base + subset[:, 1])


_PAIR_TABLE = 600  # up to this many labels, near pairs are kept in a count^2 table


@kernel
def _on_label_edge(labels, r, c):
    """Return True when a pixel of the 3 x 3 window about (r, c) holds another label."""
    height, width = labels.shape
    for rr in range(max(r - 1, 0), min(r + 2, height)):
        for cc in range(max(c - 1, 0), min(c + 2, width)):
            if labels[rr, cc] != labels[r, c]:
                return True
    return False


@kernel
def _label_runs(labels):
    """
    Return the runs of one nonzero label along the rows of (H, W) labels.

    (R,) int64 first and last column, (R,) int64 label of each run, in raster order, and
    (H + 1,) int64 offsets: the runs of row r are rows[r]:rows[r + 1].
    """
    height, width = labels.shape
    total = 0
    for r in range(height):
        for c in range(width):
            if labels[r, c] > 0 and (c == 0 or labels[r, c - 1] != labels[r, c]):
                total += 1
    first = np.empty(total, np.int64)
    last = np.empty(total, np.int64)
    label = np.empty(total, np.int64)
    rows = np.zeros(height + 1, np.int64)
    n = 0
    for r in range(height):
        rows[r] = n
        for c in range(width):
            value = labels[r, c]
            if value <= 0:
                continue
            if c == 0 or labels[r, c - 1] != value:
                first[n], label[n] = c, value
                n += 1
            last[n - 1] = c
    rows[height] = n
    return first, last, label, rows


@kernel
def _near_pair_gaps(labels, gap, count):
    """
    Return (P, 2) unique pairs of labels - 1 (a < b) within gap pixels, (P,) distances.

    The distance of two labels is the smallest Chebyshev distance of their pixels: between
    two runs of pixels (_label_runs) r rows apart it is the larger of r and the columns
    between them, so the rows are compared run against run instead of pixel by pixel.
    """
    height = labels.shape[0]
    size = count + 1
    nearest = np.full(size * size, gap + 1, np.int64)
    first, last, label, rows = _label_runs(labels)
    for r in range(height):
        for other in range(max(r - gap, 0), min(r + gap + 1, height)):
            rise = abs(other - r)
            low = rows[other]
            for i in range(rows[r], rows[r + 1]):
                while low < rows[other + 1] and last[low] < first[i] - gap:
                    low += 1
                own = label[i]
                j = low
                while j < rows[other + 1] and first[j] <= last[i] + gap:
                    if label[j] > own:
                        key = own * size + label[j]
                        distance = max(rise, first[j] - last[i], first[i] - last[j])
                        if distance < nearest[key]:
                            nearest[key] = distance
                    j += 1
    found = 0
    for key in range(size * size):
        if nearest[key] <= gap:
            found += 1
    pairs = np.empty((found, 2), np.int64)
    distances = np.empty(found, np.int64)
    row = 0
    for key in range(size * size):
        if nearest[key] <= gap:
            pairs[row, 0] = key // size - 1
            pairs[row, 1] = key % size - 1
            distances[row] = nearest[key]
            row += 1
    return pairs, distances


@kernel
def _near_pairs_kernel(labels, gap):
    """Return (P, 2) int64 label pairs (a < b) within gap pixels (Chebyshev), repeated."""
    height, width = labels.shape
    out = np.empty((0, 2), np.int64)
    found = []
    for r in range(height):
        for c in range(width):
            a = labels[r, c]
            # only pixels next to another label or none look around them
            if a <= 0 or not _on_label_edge(labels, r, c):
                continue
            for rr in range(max(r - gap, 0), min(r + gap + 1, height)):
                for cc in range(max(c - gap, 0), min(c + gap + 1, width)):
                    b = labels[rr, cc]
                    if b > a:
                        found.append((a, b))
    if len(found) == 0:
        return out
    out = np.empty((len(found), 2), np.int64)
    for k in range(len(found)):
        out[k, 0] = found[k][0]
        out[k, 1] = found[k][1]
    return out


def near_pairs_numpy(labels: np.ndarray, gap: int) -> np.ndarray:
    """
    Return (P, 2) unique pairs of labels - 1 within gap pixels (Chebyshev) of each other.

    The numpy version of _near_pairs_kernel.
    """
    if gap < 1:
        return np.zeros((0, 2), np.int64)
    height, width = labels.shape
    pairs = []
    for du in range(-gap, gap + 1):
        for dv in range(-gap, gap + 1):
            a = labels[max(du, 0):height + min(du, 0), max(dv, 0):width + min(dv, 0)]
            b = labels[max(-du, 0):height + min(-du, 0), max(-dv, 0):width + min(-dv, 0)]
            both = (a > 0) & (b > a)
            if both.any():
                pairs.append(np.stack([a[both], b[both]], axis=1))
    if not pairs:
        return np.zeros((0, 2), np.int64)
    return np.unique(np.concatenate(pairs), axis=0).astype(np.int64) - 1


def _join(labels: np.ndarray, count: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Return labels with the pairs (i, j) of labels - 1 joined (union-find), renumbered."""
    parent = np.arange(count)

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for a, b in zip(np.asarray(i).tolist(), np.asarray(j).tolist()):
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    component = np.array([root(k) for k in range(count)])
    renumber = np.concatenate([[0], component + 1]).astype(np.int32)
    return renumber[labels]


def _relabel(keep: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """
    Return the connected pieces (4-neighbours) of keep that join pixels of one old label.

    (H, W) int32, numbered 1..n in raster order of each piece's first pixel, 0 off keep.
    """
    if switch.NUMPY_ONLY:
        return relabel_numpy(keep, labels)
    return _relabel_runs(np.ascontiguousarray(keep, bool), np.ascontiguousarray(labels))


def relabel_numpy(keep: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Compute _relabel from the links between grid neighbours (the reference of the tests)."""
    join_u = keep[:, :-1] & keep[:, 1:] & (labels[:, :-1] == labels[:, 1:])
    join_v = keep[:-1] & keep[1:] & (labels[:-1] == labels[1:])
    return _components_4(keep, join_u, join_v).astype(np.int32)


@kernel
def _relabel_runs(keep, labels):
    """
    Compute _relabel on runs: stretches of a row's kept pixels of one old label.

    Runs of neighbouring rows that overlap and share the old label are joined (union-find);
    a piece's first run in raster order holds its first pixel.
    """
    height, width = keep.shape
    # the old label + 1 on kept pixels, 0 elsewhere: runs of one value are the runs wanted
    shifted = np.zeros((height, width), np.int64)
    for r in range(height):
        for c in range(width):
            if keep[r, c]:
                shifted[r, c] = labels[r, c] + 1
    first, last, label, rows = _label_runs(shifted)
    total = len(first)
    parent = np.arange(total)
    for r in range(1, height):
        i, j = rows[r - 1], rows[r]
        while i < rows[r] and j < rows[r + 1]:
            if first[i] <= last[j] and first[j] <= last[i] and label[i] == label[j]:
                _join_roots(parent, i, j)
            if last[i] < last[j]:
                i += 1
            else:
                j += 1
    out = np.zeros((height, width), np.int32)
    number = np.zeros(total, np.int32)
    count = 0
    for r in range(height):
        for k in range(rows[r], rows[r + 1]):
            root = _find_root(parent, k)
            if number[root] == 0:
                count += 1
                number[root] = count
            for c in range(first[k], last[k] + 1):
                out[r, c] = number[root]
    return out


@kernel
def _find_root(parent, node):
    """Return node's root in the union-find forest, halving the path on the way."""
    while parent[node] != node:
        parent[node] = parent[parent[node]]
        node = parent[node]
    return node


@kernel
def _join_roots(parent, a, b):
    """Merge the trees of a and b (the smaller root index becomes the root)."""
    a, b = _find_root(parent, a), _find_root(parent, b)
    if a < b:
        parent[b] = a
    elif b < a:
        parent[a] = b
