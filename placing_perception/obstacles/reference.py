# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Alg. 5 and the merged obstacle map in numpy: the reference of the compiled passes.

quad_cuboids is the thesis's per-quad cuboid set as is; estimate_obstacles_numpy computes what
estimate_obstacles computes, pass by pass, and the tests compare the two.
"""

from __future__ import annotations

import numpy as np
from placing_common.cell import Container
from placing_perception.obstacles.boxes import (_append_slabs, _empty_slabs, _face_constants,
                                                _level_boxes, _square_pad, _with_container)
from placing_perception.obstacles.config import _GUARD, ObstacleConfig, ObstacleMap
from placing_perception.validation import organized_mask, organized_planes
from scipy.ndimage import maximum_filter

__all__ = ['own_levels_numpy', 'observed_cells_numpy', 'edge_samples_numpy',
           'extrapolated_samples_numpy', 'quad_cuboids',
           'rasterise_numpy', 'face_points_numpy', 'estimate_obstacles_numpy']


def _windows(values: np.ndarray, block: int, reduce) -> np.ndarray:
    """
    Reduce (H, W) values over (block + 1)-wide windows with stride block on both axes.

    values must have (H - 1) and (W - 1) divisible by block.
    """
    for axis in (0, 1):
        count = (values.shape[axis] - 1) // block
        take = [slice(None), slice(None)]
        take[axis] = slice(0, count * block, block)
        out = values[tuple(take)]
        for offset in range(1, block + 1):
            take[axis] = slice(offset, offset + count * block, block)
            out = reduce(out, values[tuple(take)])
        values = out
    return values


def _quad_extents(planes: np.ndarray, mask: np.ndarray, inflation: float, block: int = 1):
    """
    Per block of block x block quads: inflated (x0, x1, y0, y1), top z and a valid flag.

    A block's box is the bounding box of its (block + 1)^2 pixels; block 1 gives the Alg. 5 quad
    cuboids, (H - 1, W - 1) of them. The base is inflated by the factor inflation about its
    centre; a box holding another holds it inflated too, so blocks stay conservative.
    """
    height, width = mask.shape
    rows = -(-max(height - 1, 1) // block) * block + 1
    cols = -(-max(width - 1, 1) // block) * block + 1
    inf = np.float32(np.inf)

    def extent(values: np.ndarray, fill: np.float32, reduce) -> np.ndarray:
        filled = np.full((rows, cols), fill, np.float32)
        np.copyto(filled[:height, :width], values, where=mask)
        return _windows(filled, block, reduce)

    x, y, z = planes
    x0 = extent(x, inf, np.minimum)
    x1 = extent(x, -inf, np.maximum)
    y0 = extent(y, inf, np.minimum)
    y1 = extent(y, -inf, np.maximum)
    top = extent(z, -inf, np.maximum)
    padded = np.zeros((rows, cols), bool)
    padded[:height, :width] = mask
    valid = _windows(padded, block, np.logical_or)
    grow = np.float32((inflation - 1.0) / 2.0)
    dx = (x1 - x0) * grow
    dy = (y1 - y0) * grow
    return x0 - dx, x1 + dx, y0 - dy, y1 + dy, top, valid


def _block_bottom(z: np.ndarray, mask: np.ndarray, block: int) -> np.ndarray:
    """Return per block of _quad_extents the lowest z of its valid pixels (inf: none)."""
    height, width = mask.shape
    rows = -(-max(height - 1, 1) // block) * block + 1
    cols = -(-max(width - 1, 1) // block) * block + 1
    filled = np.full((rows, cols), np.inf, np.float32)
    np.copyto(filled[:height, :width], z, where=mask)
    return _windows(filled, block, np.minimum)


def _run_samples(planes, mask, cell: float, longest: int, min_step: float,
                 lowered=None) -> np.ndarray:
    """
    Return (3, S) points on the segments that bridge the short runs of pixels without depth.

    Along a grid row (the stereo baseline), a run of at most longest pixels without a point
    between two valid pixels whose right one is higher by more than min_step [m] (an
    occluder) is bridged by the straight segment between their points, sampled
    every quarter cell: in the stereo shadow beside a near object the hidden surface lies under
    the right imager's ray that grazes the occluder's edge (the run's near end) and meets the
    background at the first point both imagers see (its far end), so under that segment.
    lowered: optional (H, W) heights with the container's walls lowered to the floor; a run
    that rises by more than min_step on them is bridged too (from a wall higher than the
    occluder), the segment always between the points of planes.
    """
    width = mask.shape[1]
    valid = np.flatnonzero(mask.ravel())
    if len(valid) < 2 or longest < 1:
        return np.zeros((3, 0), np.float32)
    gap = np.diff(valid)
    same_row = (valid[1:] // width) == (valid[:-1] // width)
    bridge = np.flatnonzero(same_row & (gap > 1) & (gap <= longest + 1))
    flat = planes.reshape(3, -1)
    # the stereo shadow lies left of a near object (the right imager sits at +x, along the
    # row): the run's right end is the occluder, higher than its left end by a step
    step = flat[2, valid[bridge + 1]] - flat[2, valid[bridge]]
    rising = step > np.float32(min_step)
    if lowered is not None:
        # a run that rises to the occluder from a wall lowered to the floor is bridged too
        low = lowered.ravel()
        rising |= low[valid[bridge + 1]] - low[valid[bridge]] > np.float32(min_step)
    bridge = bridge[rising]
    if len(bridge) == 0:
        return np.zeros((3, 0), np.float32)
    start = flat[:, valid[bridge]].astype(np.float64)
    end = flat[:, valid[bridge + 1]].astype(np.float64)
    length = np.hypot(end[0] - start[0], end[1] - start[1])
    steps = np.ceil(length / (0.25 * cell)).astype(np.int64) + 1
    owner = np.repeat(np.arange(len(bridge)), steps)
    offset = np.arange(len(owner)) - np.repeat(np.cumsum(steps) - steps, steps)
    share = offset / np.maximum(steps[owner] - 1, 1)
    samples = start[:, owner] + (end - start)[:, owner] * share
    return samples.astype(np.float32)


def own_levels_numpy(planes, mask, origin_x: float, origin_y: float, cell: float,
                     grid_x: int, grid_y: int, config, extra=None, reach=None, across=None,
                     unheld: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the (GX, GY) highest level of the points in each cell and which cells hold one.

    extra: optional (3, S) further points (the bridged runs); reach: None (a point's level
    reaches the 8 neighbouring cells) or the (H, W) half edge of the square a point stands for
    [m] (one grid spacing at its depth: the surface between it and its neighbours), the extra
    points taking the median reach; across: None or (H, W) how much farther the points' own
    squares reach [m] (_ray_slack_numpy); unheld: the last unheld extra points raise levels
    but do not count as points their cells hold (extrapolated_samples_numpy's).
    """
    x, y, z = (planes[i][mask] for i in range(3))
    half = None if reach is None else reach[mask]
    if extra is not None and extra.shape[1]:
        x, y, z = (np.concatenate([a, b]) for a, b in zip((x, y, z), extra))
        if half is not None:
            fill = np.median(half) if len(half) else np.float32(cell)
            half = np.concatenate([half, np.full(extra.shape[1], fill, np.float32)])
    if half is not None and across is not None:
        half[:np.count_nonzero(mask)] += across[mask]
    scale = np.float32(1.0 / cell)
    i = np.floor((x - np.float32(origin_x)) * scale).astype(np.int64)
    j = np.floor((y - np.float32(origin_y)) * scale).astype(np.int64)
    inside = (i >= 0) & (i < grid_x) & (j >= 0) & (j < grid_y)
    flat = i[inside] * grid_y + j[inside]
    level = np.ceil((z[inside] + np.float32(_GUARD) - np.float32(config.floor_height))
                    * np.float32(1.0 / config.height_step)).astype(np.int32)
    np.maximum(level, 0, out=level)
    held = np.ones(len(x), bool)
    held[len(x) - unheld:] = False
    has = np.zeros(grid_x * grid_y, bool)
    has[flat[held[inside]]] = True
    if half is None:
        own = np.zeros(grid_x * grid_y, np.int32)
        np.maximum.at(own, flat, level)
        own = maximum_filter(own.reshape(grid_x, grid_y), size=3, mode='constant')
        return own, has.reshape(grid_x, grid_y)
    x, y, half = x[inside], y[inside], half[inside]
    i0 = np.floor((x - half - np.float32(origin_x)) * scale).astype(np.int32)
    i1 = np.floor((x + half - np.float32(origin_x)) * scale).astype(np.int32)
    j0 = np.floor((y - half - np.float32(origin_y)) * scale).astype(np.int32)
    j1 = np.floor((y + half - np.float32(origin_y)) * scale).astype(np.int32)
    np.clip(i0, 0, grid_x - 1, out=i0)
    np.clip(i1, 0, grid_x - 1, out=i1)
    np.clip(j0, 0, grid_y - 1, out=j0)
    np.clip(j1, 0, grid_y - 1, out=j1)
    own = rasterise_numpy(i0, i1, j0, j1, level, grid_x, grid_y)
    return own, has.reshape(grid_x, grid_y)


def _ray_slack_numpy(planes, free, viewpoint, noisy) -> np.ndarray:
    """
    Return (H, W) float32: how much farther out a free point's square reaches [m].

    planes: (3, H, W) world points [m]; free: (H, W) bool, points outside every region and
    off the walls (the others get 0); viewpoint: (3,) camera origin [m]; noisy: (H, W) the
    slack from the noise [m]. The depth noise moves a point along its ray: the slack's
    horizontal part is the slack times the ray's horizontal share.
    """
    camera = np.asarray(viewpoint, np.float32).reshape(3)
    dx, dy, dz = (planes[k] - camera[k] for k in range(3))
    across = np.sqrt(dx * dx + dy * dy)
    share = across / np.maximum(np.sqrt(dx * dx + dy * dy + dz * dz), np.float32(1e-6))
    return np.where(free, np.asarray(noisy, np.float32) * share, np.float32(0.0))


def observed_cells_numpy(planes, mask, reach, share: float, origin_x: float, origin_y: float,
                         cell: float, grid_x: int, grid_y: int) -> np.ndarray:
    """
    Return the (GX, GY) cells under the square of share x reach about each masked point.

    planes: (3, H, W) world points [m]; mask: (H, W) the points (a region's points at or
    below their caps); reach: (H, W)
    half edge of a point's square, one grid spacing [m]. Half a spacing about a point is
    nearer to it than to any neighbour: the surface there is the point's, observed.
    """
    x, y = planes[0][mask], planes[1][mask]
    half = reach[mask] * np.float32(share)
    scale = np.float32(1.0 / cell)
    i = np.floor((x - np.float32(origin_x)) * scale)
    j = np.floor((y - np.float32(origin_y)) * scale)
    inside = (i >= 0) & (i < grid_x) & (j >= 0) & (j < grid_y)
    x, y, half = x[inside], y[inside], half[inside]
    bounds = []
    for values, origin, count in ((x, origin_x, grid_x), (y, origin_y, grid_y)):
        for sign in (-1, 1):
            index = np.floor((values + sign * half - np.float32(origin)) * scale)
            bounds.append(np.clip(index.astype(np.int32), 0, count - 1))
    i0, i1, j0, j1 = bounds
    ones = np.ones(len(x), np.int32)
    return rasterise_numpy(i0, i1, j0, j1, ones, grid_x, grid_y) > 0


def edge_samples_numpy(planes, mask, reach, step: float) -> np.ndarray:
    """
    Return (3, S) points that carry the top of a step edge one grid spacing towards the step.

    A valid pixel with a valid 4-neighbour lower by more than step (or, across one pixel
    without a point along a row or a column, the next pixel) is the last point of its top: the
    top's edge lies somewhere before the next point, up to one spacing (reach, (H, W) [m])
    beyond it. The points lie at the top's height at a half and a whole spacing towards the
    lower neighbour (never beyond it).
    """
    out = []
    x, y, z = planes
    for axis in (0, 1):
        for gap in (1, 2):
            near, far, middle = ([slice(None), slice(None)] for _ in range(3))
            near[axis], far[axis], middle[axis] = slice(None, -gap), slice(gap, None), \
                slice(1, -1)
            near, far = tuple(near), tuple(far)
            pair = mask[near] & mask[far]
            if gap == 2:
                pair &= ~mask[tuple(middle)]
            for a, b in ((near, far), (far, near)):
                edge = pair & (z[a] - z[b] > np.float32(step))
                if not edge.any():
                    continue
                top = np.stack([x[a][edge], y[a][edge], z[a][edge]])
                dx, dy = x[b][edge] - top[0], y[b][edge] - top[1]
                scale = np.minimum(1.0, reach[a][edge] / np.maximum(np.hypot(dx, dy), 1e-6))
                for share in (0.5, 1.0):
                    out.append(np.stack([top[0] + share * scale * dx,
                                         top[1] + share * scale * dy, top[2]]))
    if not out:
        return np.zeros((3, 0), np.float32)
    return np.concatenate(out, axis=1).astype(np.float32)


def extrapolated_samples_numpy(planes, mask, step: float) -> np.ndarray:
    """
    Return (3, S) points that carry a surface on past its last pixel before no depth.

    A valid pixel whose 4-neighbour on one side has no point or lies beyond the grid, while the
    neighbour on the other side is valid and within step [m] of its height, is the last point
    seen of its surface that way: the surface may go on up to where the next pixel would be,
    about as far again as the other neighbour (farther than one grid spacing at its depth where
    the surface is seen at a glancing angle). The points lie at the pixel's height at a half and
    a whole of that step beyond it (their cells do not count as holding points).
    """
    height, width = mask.shape
    valid = np.pad(mask, 1)
    padded = [np.pad(plane, 1) for plane in planes]
    out = []
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        ahead = (slice(1 + dr, height + 1 + dr), slice(1 + dc, width + 1 + dc))
        behind = (slice(1 - dr, height + 1 - dr), slice(1 - dc, width + 1 - dc))
        last = mask & ~valid[ahead] & valid[behind]
        last &= np.abs(planes[2] - padded[2][behind]) <= np.float32(step)
        if not last.any():
            continue
        here = [plane[last] for plane in planes]
        dx = here[0] - padded[0][behind][last]
        dy = here[1] - padded[1][behind][last]
        for share in (np.float32(0.5), np.float32(1.0)):
            out.append(np.stack([here[0] + share * dx, here[1] + share * dy, here[2]]))
    if not out:
        return np.zeros((3, 0), np.float32)
    return np.concatenate(out, axis=1).astype(np.float32)


def _full_blocks(mask: np.ndarray, block: int) -> np.ndarray:
    """Return per block of _quad_extents: all of its pixels are valid (and inside the image)."""
    height, width = mask.shape
    rows = -(-max(height - 1, 1) // block) * block + 1
    cols = -(-max(width - 1, 1) // block) * block + 1
    padded = np.zeros((rows, cols), bool)
    padded[:height, :width] = mask
    return _windows(padded, block, np.logical_and)


def quad_cuboids(planes, mask, config: ObstacleConfig | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the unmerged Alg. 5 cuboids: (Q, 3) centres and (Q, 3) sizes [m].

    planes: (3, H, W) world x, y, z [m]; mask: (H, W) bool. Quads whose top is not above
    floor_height are left out.
    """
    config = config if config is not None else ObstacleConfig()
    planes = organized_planes(planes)
    mask = organized_mask(mask, planes.shape[1:], 'mask')
    x0, x1, y0, y1, top, valid = _quad_extents(planes, mask, config.inflation)
    keep = valid & (top > np.float32(config.floor_height))
    low = np.stack([x0[keep], y0[keep], np.full(int(keep.sum()), config.floor_height)], axis=1)
    high = np.stack([x1[keep], y1[keep], top[keep]], axis=1).astype(np.float64)
    return (low + high) / 2, high - low


def rasterise_numpy(i0, i1, j0, j1, level, grid_x: int, grid_y: int) -> np.ndarray:
    """
    Compute _cell_levels' rasterisation of blocks with numpy (its reference in the tests).

    Most quads touch at most 2 x 2 cells: those go in four scatter passes; larger ones
    (at occlusion edges) are expanded cell by cell.
    """
    levels = np.zeros(grid_x * grid_y, np.int32)
    # the second row / column of a quad's 2 x 2 cells, or its first when it has only one
    i_next = np.minimum(i1, i0 + 1) * grid_y
    j_next = np.minimum(j1, j0 + 1)
    i_first = i0 * grid_y
    for cells in (i_first + j0, i_first + j_next, i_next + j0, i_next + j_next):
        np.maximum.at(levels, cells, level)
    large = np.flatnonzero((i1 - i0 > 1) | (j1 - j0 > 1))
    if len(large):
        span_i = (i1[large] - i0[large] + 1).astype(np.int64)
        span_j = (j1[large] - j0[large] + 1).astype(np.int64)
        per_quad = span_i * span_j
        owner = np.repeat(np.arange(len(large)), per_quad)
        offset = np.arange(len(owner)) - np.repeat(np.cumsum(per_quad) - per_quad, per_quad)
        row, col = np.divmod(offset, span_j[owner])
        cells = (i0[large][owner] + row) * grid_y + j0[large][owner] + col
        np.maximum.at(levels, cells, level[large][owner])
    return levels.reshape(grid_x, grid_y)


def _face_sides_numpy(planes, mask, depth, half_x, half_y, face) -> tuple:
    """Return (H, W) _face_side per point (0: none) and its (H, W) float32 offset [m]."""
    x, y = planes[0], planes[1]
    depth = np.asarray(depth, np.float32)
    noise = face[2] * (face[3] * depth * depth)
    beyond = (np.abs(x) > half_x) | (np.abs(y) > half_y)
    sides, offsets = [], []
    for axis, values, half, camera in ((0, x, half_x, face[0]), (1, y, half_y, face[1])):
        side = np.zeros(mask.shape, np.int64)
        offset = np.zeros(mask.shape, np.float32)
        plus = (values > 0) & (values > camera) & ((half - values) * depth
                                                   <= noise * (values - camera))
        plus &= half - values <= face[4]
        minus = (values < 0) & (values < camera) & ((half + values) * depth
                                                    <= noise * (camera - values))
        minus &= half + values <= face[4]
        side[plus], offset[plus] = 2 * axis + 1, (half - values)[plus]
        side[minus], offset[minus] = 2 * axis + 2, (half + values)[minus]
        sides.append(side)
        offsets.append(offset)
    first = (sides[0] > 0) & ((sides[1] == 0) | (offsets[0] <= offsets[1]))
    side = np.where(first, sides[0], sides[1])
    offset = np.where(first, offsets[0], offsets[1])
    inside = mask & ~beyond
    return np.where(inside, side, 0), offset


def face_points_numpy(planes, mask, depth, half_x, half_y, face, step) -> tuple:
    """
    Return (H, W) bool: the points that lie on a container wall's inner face (face_sigmas).

    planes: (3, H, W) float32 world points, capped (not lowered) [m]; half_x, half_y: the
    inner half extents [m] (float32); face: _face_constants; step: edge_step [m]. Also the
    (4, B, 2) float32 face slabs (_empty_slabs, _lower_face_points'). The numpy version of
    _block_extents' face points.
    """
    x, y, z = planes
    side, offset = _face_sides_numpy(planes, mask, depth, half_x, half_y, face)
    on = side > 0
    beyond = (np.abs(x) > half_x) | (np.abs(y) > half_y)
    other = mask & ~beyond & ~on
    held = np.zeros(mask.shape, bool)
    floor = z - np.float32(step)
    height, width = mask.shape
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        rows = slice(max(-dr, 0), height - max(dr, 0))
        cols = slice(max(-dc, 0), width - max(dc, 0))
        near = (slice(max(dr, 0), height + min(dr, 0)), slice(max(dc, 0), width + min(dc, 0)))
        held[rows, cols] |= other[near] & (z[near] >= floor[rows, cols])
    lowered = on & ~held
    slabs = _empty_slabs(face, half_x, half_y)
    count = slabs.shape[1]
    for k in range(4):
        chosen = lowered & (side == k + 1)
        if not chosen.any():
            continue
        along, half = (y, half_y) if k < 2 else (x, half_x)
        index = np.floor((along[chosen].astype(np.float64) + np.float64(half))
                         / np.float64(face[5])).astype(np.int64)
        index = np.clip(index, 0, count - 1)
        np.maximum.at(slabs[k, :, 0], index, offset[chosen])
        np.maximum.at(slabs[k, :, 1], index, z[chosen])
    return lowered, slabs


def estimate_obstacles_numpy(planes, mask, container: Container | None = None,
                             config: ObstacleConfig | None = None, cap=None, depth=None,
                             noise=None, noise_ratio: float = 1.0, plane=None, viewpoint=None
                             ) -> ObstacleMap:
    """
    Return the merged obstacle boxes of an organized world cloud, with numpy.

    The reference of placing_perception.obstacles.estimate_obstacles: the same arguments and
    result (viewpoint None: no face points).
    """
    config = config if config is not None else ObstacleConfig()
    planes = organized_planes(planes)
    mask = organized_mask(mask, planes.shape[1:], 'mask')
    below_cap = mask if cap is None else mask & (planes[2] <= cap)
    if cap is not None:
        # a region's point stands for its level surface: its cap, the region's plane plus
        # the margin (a point measured low by the noise would otherwise leave the surface
        # above it free)
        raised = np.minimum(planes[2], cap)
        if plane is not None:
            # the region's plane plus the margin, whatever the point's own noise
            raised = np.where(np.isfinite(plane), cap, raised)
        planes = np.stack([planes[0], planes[1], raised])
    measured = planes
    slabs = None
    on_wall = np.zeros(mask.shape, bool)
    if config.own_points and config.include_container and container is not None:
        # points beyond the container's inner faces lie on its walls, which are known boxes:
        # they raise nothing (kept as points: a hole would be bridged or filled)
        half_x, half_y = (np.float32(v / 2) for v in container.inner_size)
        beyond = (np.abs(planes[0]) > half_x) | (np.abs(planes[1]) > half_y)
        face = _face_constants(config, True, depth, noise, noise_ratio, viewpoint)
        if face[2] > 0:
            # points on a wall's inner face within the noise lie on the wall too
            lowered, slabs = face_points_numpy(planes, mask, depth, half_x, half_y, face,
                                               np.float32(config.edge_step))
            beyond |= lowered
        floor = np.float32(config.floor_height)
        on_wall = beyond & (planes[2] > floor)
        planes = np.stack([planes[0], planes[1],
                           np.where(beyond, np.minimum(planes[2], floor), planes[2])])
    centers, sizes = [], []
    if slabs is not None and mask.any():
        _append_slabs(centers, sizes, slabs, container, config)
    merged = blocks = 0
    if mask.any():
        extents = _quad_extents(planes, mask, config.inflation, config.quad_block)
        x0, x1, y0, y1, top, valid = extents
        keep = valid & (top > np.float32(config.floor_height))
        blocks = int(np.count_nonzero(keep))
    if blocks:
        full_block = _full_blocks(mask, config.quad_block)[keep]
        if config.own_points:
            bottom = _block_bottom(planes[2], mask, config.quad_block)[keep]
            smooth = (top[keep] - bottom) <= np.float32(config.edge_step)
        x0, x1, y0, y1, top = (values[keep] for values in (x0, x1, y0, y1, top))
        cell = config.cell_size
        # the guard keeps float32 rounding from uncovering a point
        pad = _square_pad(config, mask, depth, noise, noise_ratio, viewpoint)
        origin_x = (np.floor((float(x0.min()) - _GUARD) / cell) - pad) * cell
        origin_y = (np.floor((float(y0.min()) - _GUARD) / cell) - pad) * cell
        scale = np.float32(1.0 / cell)
        guard = np.float32(_GUARD)
        i0 = np.floor((x0 - np.float32(origin_x + _GUARD)) * scale).astype(np.int32)
        i1 = np.floor((x1 - np.float32(origin_x - _GUARD)) * scale).astype(np.int32)
        j0 = np.floor((y0 - np.float32(origin_y + _GUARD)) * scale).astype(np.int32)
        j1 = np.floor((y1 - np.float32(origin_y - _GUARD)) * scale).astype(np.int32)
        np.maximum(i0, 0, out=i0)
        np.maximum(j0, 0, out=j0)
        level = np.ceil((top + guard - np.float32(config.floor_height))
                        * np.float32(1.0 / config.height_step)).astype(np.int32)
        np.maximum(level, 1, out=level)
        grid_x, grid_y = int(i1.max()) + 1 + pad, int(j1.max()) + 1 + pad
        levels = rasterise_numpy(i0, i1, j0, j1, level, grid_x, grid_y)
        has_own = None
        if config.own_points:
            raised = planes
            slack = np.float32(config.own_slack)
            noisy = None  # the slack from the noise [m], (H, W)
            if noise is not None and depth is not None and config.own_slack_sigmas > 0:
                noisy = np.float32(config.own_slack_sigmas * noise_ratio
                                   / np.sqrt(2.0)) * noise.diff_rms(depth)
                slack = np.maximum(slack, noisy)
            free = np.isinf(cap) if cap is not None else np.ones(mask.shape, bool)
            free &= ~on_wall
            if np.any(slack > 0):
                raised = np.stack([planes[0], planes[1],
                                   planes[2] + np.where(free, slack, np.float32(0.0))])
            bridged = _run_samples(measured, mask, cell, config.shadow_run, config.edge_step,
                                   planes[2])
            reach = across = None
            beyond = np.zeros((3, 0), np.float32)
            if noise is not None and depth is not None and noise.pitch > 0:
                reach = np.float32(noise.pitch) * np.asarray(depth, np.float32) + guard
                beyond = extrapolated_samples_numpy(planes, mask, config.edge_step)
                bridged = np.concatenate(
                    [bridged, edge_samples_numpy(planes, mask, reach, config.edge_step), beyond],
                    axis=1)
                if config.ray_slack and viewpoint is not None and noisy is not None:
                    across = _ray_slack_numpy(planes, free, viewpoint, noisy)
            own, has_own = own_levels_numpy(raised, mask, origin_x, origin_y, cell, grid_x,
                                            grid_y, config, bridged, reach, across,
                                            unheld=beyond.shape[1])
            if reach is not None and cap is not None and config.observed_share > 0:
                has_own |= observed_cells_numpy(planes, below_cap & np.isfinite(cap), reach,
                                                config.observed_share, origin_x, origin_y,
                                                cell, grid_x, grid_y)
            smooth_levels = rasterise_numpy(i0[smooth], i1[smooth], j0[smooth], j1[smooth],
                                            level[smooth], grid_x, grid_y)
            # a point's square (with the frame's noise) stands for the surface up to its
            # neighbours: it raises the cells it reaches that hold no point as well
            empty = np.maximum(levels, own) if reach is not None else levels
            levels = np.where(has_own, np.maximum(own, smooth_levels), empty)
        grow = int(np.ceil(config.shadow_margin / cell - 1e-9))
        if grow:
            grown = maximum_filter(np.pad(levels, grow), size=2 * grow + 1, mode='constant')
            if config.fill_unobserved_only:
                # observed: touched by a block whose pixels are all valid and by no block
                # with a pixel without depth (those border a shadow or a hole)
                # 1: only full blocks touch the cell, 2: some block with a hole does
                touched = np.where(full_block, 1, 2).astype(np.int32)
                observed = rasterise_numpy(i0, i1, j0, j1, touched, grid_x, grid_y) == 1
                if has_own is not None:
                    observed |= has_own
                observed = np.pad(observed, grow)
                levels = np.where(observed, np.pad(levels, grow), grown)
            else:
                levels = grown
            origin_x -= grow * cell
            origin_y -= grow * cell
        low, high = _level_boxes(levels, origin_x, origin_y, cell, config)
        centers.append((low + high) / 2)
        sizes.append(high - low)
        merged = len(low)
    return _with_container(centers, sizes, container, config, blocks, merged)
