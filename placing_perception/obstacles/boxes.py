# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
From grid levels and face slabs to boxes.

Equal-height runs of cells merged into boxes, the slabs along the container's inner faces, the
container's own boxes, and the point-in-box test.
"""

from __future__ import annotations

import numpy as np
from placing_common.cell import Container
from placing_perception.jit import kernel
from placing_perception.obstacles.config import _GUARD, ObstacleConfig, ObstacleMap

__all__ = ['points_inside_boxes']


def _runs_to_boxes(levels: np.ndarray) -> tuple[np.ndarray, ...]:
    """
    Greedy merge of a (GX, GY) integer height grid; 0 = empty.

    Return per box: first and last row, first and last column (inclusive) and level.
    """
    rows, cols = levels.shape
    starts = np.ones((rows, cols), bool)
    starts[:, 1:] = levels[:, 1:] != levels[:, :-1]
    row_of, col_of = np.nonzero(starts)
    run_level = levels[row_of, col_of]
    flat_start = row_of * cols + col_of
    run_end = np.empty_like(flat_start)
    run_end[:-1] = flat_start[1:] - 1
    run_end[-1] = rows * cols - 1
    end_col = np.minimum(run_end, row_of * cols + cols - 1) - row_of * cols
    keep = run_level > 0
    row_of, col_of, end_col, run_level = row_of[keep], col_of[keep], end_col[keep], \
        run_level[keep]
    if len(row_of) == 0:
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, empty, empty
    order = np.lexsort((row_of, run_level, end_col, col_of))
    row_of, col_of, end_col, run_level = (row_of[order], col_of[order], end_col[order],
                                          run_level[order])
    new_box = np.ones(len(row_of), bool)
    new_box[1:] = ((col_of[1:] != col_of[:-1]) | (end_col[1:] != end_col[:-1])
                   | (run_level[1:] != run_level[:-1]) | (row_of[1:] != row_of[:-1] + 1))
    first = np.flatnonzero(new_box)
    last = np.empty_like(first)
    last[:-1] = first[1:] - 1
    last[-1] = len(row_of) - 1
    return row_of[first], row_of[last], col_of[first], end_col[first], run_level[first]


@kernel
def _merge_runs(levels):
    """
    Compute _runs_to_boxes, compiled: the same boxes in the same order.

    The runs' order of its lexsort (first column, last column, level, row) is that of one
    int64 key per run, which is unique (a row holds one run per first column).
    """
    rows, cols = levels.shape
    count = 0
    for r in range(rows):
        for c in range(cols):
            if levels[r, c] > 0 and (c == 0 or levels[r, c] != levels[r, c - 1]):
                count += 1
    row_of = np.empty(count, np.int64)
    col_of = np.empty(count, np.int64)
    end_col = np.empty(count, np.int64)
    run_level = np.empty(count, np.int64)
    n = 0
    top = 0
    for r in range(rows):
        c = 0
        while c < cols:
            end = c
            while end + 1 < cols and levels[r, end + 1] == levels[r, c]:
                end += 1
            if levels[r, c] > 0:
                row_of[n], col_of[n], end_col[n], run_level[n] = r, c, end, levels[r, c]
                top = max(top, run_level[n])
                n += 1
            c = end + 1
    key = ((col_of * cols + end_col) * (top + 1) + run_level) * rows + row_of
    order = np.argsort(key)
    starts = np.empty(count, np.bool_)
    for m in range(count):
        q, p = order[m], order[m - 1]
        starts[m] = m == 0 or col_of[q] != col_of[p] or end_col[q] != end_col[p] \
            or run_level[q] != run_level[p] or row_of[q] != row_of[p] + 1
    boxes = np.count_nonzero(starts)
    first_i = np.empty(boxes, np.int64)
    last_i = np.empty(boxes, np.int64)
    first_j = np.empty(boxes, np.int64)
    last_j = np.empty(boxes, np.int64)
    box_level = np.empty(boxes, np.int64)
    b = -1
    for m in range(count):
        q = order[m]
        if starts[m]:
            b += 1
            first_i[b], first_j[b], last_j[b] = row_of[q], col_of[q], end_col[q]
            box_level[b] = run_level[q]
        last_i[b] = row_of[q]
    return first_i, last_i, first_j, last_j, box_level


def _face_constants(config: ObstacleConfig, walls: bool, depth, noise, noise_ratio: float,
                    viewpoint) -> np.ndarray:
    """
    Return (6,) float32: camera x, y, face_sigmas x ratio / sqrt(2), diff_per_z2 and more.

    The last two: face_depth, face_stretch. The noise RMS at optical depth d is the fourth
    times d^2 times the third over face_sigmas; all 0 (no face points) without walls, noise,
    depth or viewpoint.
    """
    if not (walls and noise is not None and depth is not None and viewpoint is not None
            and config.face_sigmas > 0 and noise.diff_per_z2 > 0):
        return np.zeros(6, np.float32)
    camera = np.asarray(viewpoint, np.float64).reshape(-1)
    return np.array([camera[0], camera[1], config.face_sigmas * noise_ratio / np.sqrt(2.0),
                     noise.diff_per_z2, config.face_depth, config.face_stretch], np.float32)


def _square_pad(config: ObstacleConfig, mask, depth, noise, noise_ratio: float,
                viewpoint) -> int:
    """
    Return how many cells the merge grid extends beyond the blocks on every side.

    With the frame's noise a point's square reaches one grid spacing (noise.pitch x depth)
    and, with ray_slack, its noise slack farther: beyond the blocks at the edge of the image,
    where no block lies. 0 without own points or the noise.
    """
    if not (config.own_points and noise is not None and depth is not None and noise.pitch > 0):
        return 0
    depths = np.asarray(depth, np.float32)[mask]
    if not len(depths):
        return 0
    far = float(depths.max())
    pad = noise.pitch * far + _GUARD
    if config.ray_slack and viewpoint is not None and config.own_slack_sigmas > 0:
        pad += config.own_slack_sigmas * noise_ratio / np.sqrt(2.0) * noise.diff_per_z2 * far ** 2
    return int(np.ceil(pad / config.cell_size))


def _empty_slabs(face: np.ndarray, half_x: float, half_y: float) -> np.ndarray:
    """
    Return (4, B, 2) float32 -inf: the slabs of each wall face's stretches, to be filled.

    Per face +x, -x, +y, -y and stretch of face_stretch along it (from its -y or -x end) the
    slab's depth and height, raised by the face points; B covers the longer face (1 without
    face points).
    """
    if not face[2] > 0:
        return np.full((4, 1, 2), -np.inf, np.float32)
    longest = 2.0 * max(float(half_x), float(half_y))
    return np.full((4, int(np.ceil(longest / float(face[5]))) + 1, 2), -np.inf, np.float32)


def _append_slabs(centers: list, sizes: list, slabs: np.ndarray, container: Container | None,
                  config: ObstacleConfig) -> None:
    """
    Append boxes along the wall faces whose points were lowered: they stay covered.

    slabs: (4, B, 2) per face +x, -x, +y, -y and stretch of face_stretch along it the largest
    offset of those points inside the face and their highest height [m] (_empty_slabs). A
    stretch's box reaches from the face that offset (plus _GUARD, rounded up to _SLAB_DEPTH)
    over the stretch, from the floor to the height rounded up to height_step; neighbouring
    stretches of the same depth and height are one box (_slab_boxes, compiled).
    """
    if container is None or not np.isfinite(slabs[:, :, 0]).any():
        return
    half_x, half_y = (v / 2 for v in container.inner_size)
    center, size = _slab_boxes(slabs, np.array([half_x, half_y, config.floor_height,
                                                config.height_step, config.face_stretch,
                                                _GUARD, _SLAB_DEPTH]))
    centers.append(center)
    sizes.append(size)


@kernel
def _slab_boxes(slabs, constants):
    """
    Return the (M, 3) centres and sizes of _append_slabs' boxes (float64).

    constants: inner half x, half y, floor, height_step, face_stretch, _GUARD, _SLAB_DEPTH.
    """
    half_x, half_y, floor, step, length, guard, unit = (
        constants[0], constants[1], constants[2], constants[3], constants[4], constants[5],
        constants[6])
    count = slabs.shape[1]
    center = np.empty((4 * count, 3))
    size = np.empty((4 * count, 3))
    boxes = 0
    for k in range(4):
        b = 0
        while b < count:
            if not np.isfinite(slabs[k, b, 0]):
                b += 1
                continue
            depth = np.ceil((np.float64(slabs[k, b, 0]) + guard) / unit) * unit
            top = floor + max(np.ceil((np.float64(slabs[k, b, 1]) + guard - floor) / step),
                              1.0) * step
            last = b
            while last + 1 < count and np.isfinite(slabs[k, last + 1, 0]):
                after = np.ceil((np.float64(slabs[k, last + 1, 0]) + guard) / unit) * unit
                above = floor + max(np.ceil((np.float64(slabs[k, last + 1, 1]) + guard - floor)
                                            / step), 1.0) * step
                if after != depth or above != top:
                    break
                last += 1
            half_along = half_y if k < 2 else half_x
            low = b * length - half_along - guard
            high = (last + 1) * length - half_along + guard
            sign = 1.0 if k % 2 == 0 else -1.0
            inner = sign * ((half_x if k < 2 else half_y) - depth / 2)
            across, along = (0, 1) if k < 2 else (1, 0)
            center[boxes, across], center[boxes, along] = inner, (low + high) / 2
            size[boxes, across], size[boxes, along] = depth, high - low
            center[boxes, 2], size[boxes, 2] = (floor + top) / 2, top - floor
            boxes += 1
            b = last + 1
    return center[:boxes].copy(), size[:boxes].copy()


_SLAB_DEPTH = 0.0001  # [m] a stretch's slab depth is rounded up to this (fewer boxes)


def _level_boxes(levels, origin_x: float, origin_y: float, cell: float,
                 config: ObstacleConfig, merge=_runs_to_boxes) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the (M, 3) low and high corners [m, world] of the cuboids of a level grid.

    merge: _runs_to_boxes (numpy) or _merge_runs (compiled, the same boxes).
    """
    first_i, last_i, first_j, last_j, box_level = merge(levels)
    low = np.stack([origin_x + first_i * cell, origin_y + first_j * cell,
                    np.full(len(first_i), config.floor_height)], axis=1)
    high = np.stack([origin_x + (last_i + 1) * cell, origin_y + (last_j + 1) * cell,
                     config.floor_height + box_level * config.height_step], axis=1)
    return low, high


def _with_container(centers: list, sizes: list, container: Container | None,
                    config: ObstacleConfig, blocks: int, merged: int) -> ObstacleMap:
    """Return the map of the cuboids found, with the container's own boxes if configured."""
    if config.include_container and container is not None:
        known_centers, known_sizes = container.boxes()
        centers.append(known_centers)
        sizes.append(known_sizes)
    if not centers:
        return ObstacleMap(np.zeros((0, 3)), np.zeros((0, 3)), 0, 0)
    return ObstacleMap(np.concatenate(centers), np.concatenate(sizes), blocks, merged)


def points_inside_boxes(points, centers, sizes, tolerance: float = 1e-6) -> np.ndarray:
    """
    Return (P,) bool: which (P, 3) points lie inside at least one (N, 3) box (+ tolerance).

    For checks and tests; boxes are axis-aligned, centres and full edge lengths [m].
    """
    points = np.asarray(points, np.float64).reshape(-1, 3)
    centers = np.asarray(centers, np.float64).reshape(-1, 3)
    half = np.asarray(sizes, np.float64).reshape(-1, 3) / 2 + tolerance
    order = np.argsort(points[:, 0], kind='stable')
    xs = points[order, 0]
    low = np.searchsorted(xs, centers[:, 0] - half[:, 0], side='left')
    high = np.searchsorted(xs, centers[:, 0] + half[:, 0], side='right')
    inside = np.zeros(len(points), bool)
    for box in range(len(centers)):
        if high[box] <= low[box]:
            continue
        chosen = order[low[box]:high[box]]
        gap = np.abs(points[chosen, 1:] - centers[box, 1:]) <= half[box, 1:]
        inside[chosen[gap.all(axis=1)]] = True
    return inside
