# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The compiled passes of estimate_obstacles from the grid points to the merge grid's levels.

Surface heights, the 2 x 2 quad blocks, the points on the container's inner faces, and each
cell's own level from its points, the bridged stereo-shadow runs, the step edges and the
surfaces carried on past their last pixel before no depth.
"""

from __future__ import annotations

import numpy as np
from placing_perception.jit import kernel
from placing_perception.obstacles.config import _GUARD, ObstacleConfig


@kernel
def _stretch(along, half, length, count):
    """Return the stretch of a face point at along [m] (float64; within 0 .. count - 1)."""
    index = int(np.floor((np.float64(along) + np.float64(half)) / np.float64(length)))
    return min(max(index, 0), count - 1)


def _levels_compiled(x, y, z, measured, mask, cap, observer, surface, extents, full_block,
                     smooth, origin_x: float, origin_y: float, grow: int,
                     config: ObstacleConfig, depth, noise, noise_ratio: float,
                     viewpoint=None, pad: int = 0) -> np.ndarray:
    """
    Return the (GX + 2 grow, GY + 2 grow) int32 merge grid of estimate_obstacles_numpy.

    pad: the grid reaches this many cells beyond the blocks' last (the origin is already that
    many before their first; boxes._square_pad).
    """
    cell = config.cell_size
    reached = noise is not None and depth is not None and noise.pitch > 0
    sigmas = (config.own_points and noise is not None and depth is not None
              and config.own_slack_sigmas > 0)
    depth_grid = (np.ascontiguousarray(depth, np.float32) if reached or sigmas
                  else np.zeros((1, 1), np.float32))
    along_ray = config.ray_slack and viewpoint is not None
    options = np.array([config.own_points, reached, sigmas, config.fill_unobserved_only,
                        grow, config.shadow_run, surface[0], along_ray], np.int64)
    camera = (np.asarray(viewpoint, np.float32).reshape(3) if along_ray
              else np.zeros(3, np.float32))
    constants = np.array([
        np.float32(origin_x + _GUARD), np.float32(origin_x - _GUARD),
        np.float32(origin_y + _GUARD), np.float32(origin_y - _GUARD),
        np.float32(origin_x), np.float32(origin_y), np.float32(1.0 / cell), np.float32(_GUARD),
        np.float32(config.floor_height), np.float32(1.0 / config.height_step),
        np.float32(config.own_slack),
        np.float32(config.own_slack_sigmas * noise_ratio / np.sqrt(2.0)) if sigmas else 0.0,
        np.float32(noise.diff_per_z2) if noise is not None else 0.0,
        np.float32(noise.pitch) if noise is not None else 0.0,
        np.float32(config.edge_step), np.float32(cell), np.float32(config.observed_share),
        camera[0], camera[1], camera[2], np.float32(pad)], np.float32)
    return _cell_levels(x, y, z, measured, mask, cap, observer, depth_grid, extents,
                        full_block, smooth, options, constants, float(cell))


@kernel
def _surface_height(height, limit, plane, px, py, capped, planed, walls, half_x, half_y,
                    floor):
    """
    Return a pixel's height as estimate_obstacles_numpy raises and lowers it (float32).

    Capped at its cap limit (capped), at its cap where its plane height is finite (planed),
    at the floor beyond the container's inner half extents (walls); the flags are scalars
    (an array passed to a per-pixel helper costs more than the helper's work).
    """
    if capped:
        if limit < height:
            height = limit
        if planed and np.isfinite(plane):
            height = limit
    if walls and (abs(px) > half_x or abs(py) > half_y):
        if floor < height:
            height = floor
    return height


@kernel
def _block_extents(x, y, z, mask, cap, plane, surface, bounds, block, depth, slabs):
    """
    Return the kept blocks of _quad_extents: (5, B) float32 inflated x0, x1, y0, y1 and top.

    Also (B,) bool: all of the block's pixels are valid (_full_blocks), and its height span is
    at most bounds[4] (edge_step), in row-major block order; kept: valid with the top above
    the floor bounds[2]; bounds[3]: the inflation's half growth (k - 1) / 2; bounds[5:10]:
    _face_constants (bounds[7] 0: no face points, then depth may be (1, 1); face points are
    lowered as the points beyond the walls). Last the (H, W)
    heights of _surface_height (valid pixels only) that the later passes use, and the same
    without the walls lowered (the bridged runs' ends: a grazing ray meets a wall where it is);
    and (H, W) bool: the pixel has a finite cap at or above its z (observed_cells_numpy's);
    slabs: the (4, B, 2) face slabs of _empty_slabs, filled by _lower_face_points.
    """
    height, width = mask.shape
    rows = (max(height - 1, 1) + block - 1) // block
    cols = (max(width - 1, 1) + block - 1) // block
    extents = np.empty((5, rows * cols), np.float32)
    full = np.empty(rows * cols, np.bool_)
    smooth = np.empty(rows * cols, np.bool_)
    heights = np.empty((height, width), np.float32)
    measured = np.empty((height, width), np.float32)
    observer = np.zeros((height, width), np.bool_)
    inf = np.float32(np.inf)
    capped, planed, walls = surface[0], surface[1], surface[2]
    for r in range(height):
        for c in range(width):
            if mask[r, c]:
                observer[r, c] = capped and np.isfinite(cap[r, c]) and z[r, c] <= cap[r, c]
                limit = cap[r, c] if capped else inf
                level = plane[r, c] if planed else inf
                heights[r, c] = _surface_height(z[r, c], limit, level, x[r, c], y[r, c],
                                                capped, planed, walls, bounds[0], bounds[1],
                                                bounds[2])
                measured[r, c] = _surface_height(z[r, c], limit, level, x[r, c], y[r, c],
                                                 capped, planed, walls, inf, inf, bounds[2])
    if bounds[7] > 0:
        _lower_face_points(x, y, mask, depth, heights, measured, bounds, slabs)
    kept = 0
    for row in range(rows):
        first_r = row * block
        end_r = min(first_r + block + 1, height)
        for col in range(cols):
            first_c = col * block
            end_c = min(first_c + block + 1, width)
            x0, x1, y0, y1, top, bottom = inf, -inf, inf, -inf, -inf, inf
            seen = False
            whole = end_r - first_r == block + 1 and end_c - first_c == block + 1
            for r in range(first_r, end_r):
                for c in range(first_c, end_c):
                    if not mask[r, c]:
                        whole = False
                        continue
                    seen = True
                    x0, x1 = min(x0, x[r, c]), max(x1, x[r, c])
                    y0, y1 = min(y0, y[r, c]), max(y1, y[r, c])
                    top, bottom = max(top, heights[r, c]), min(bottom, heights[r, c])
            if not seen or not top > bounds[2]:
                continue
            dx = (x1 - x0) * bounds[3]
            dy = (y1 - y0) * bounds[3]
            extents[0, kept], extents[1, kept] = x0 - dx, x1 + dx
            extents[2, kept], extents[3, kept] = y0 - dy, y1 + dy
            extents[4, kept] = top
            full[kept] = whole
            smooth[kept] = (top - bottom) <= bounds[4]
            kept += 1
    return (extents[:, :kept].copy(), full[:kept].copy(), smooth[:kept].copy(), heights,
            measured, observer)


@kernel
def _face_side(px, py, d, half_x, half_y, camera_x, camera_y, sigmas, per_z2, deepest):
    """
    Return the face a point inside the walls lies on (_face_points_numpy) and its offset.

    1, 2: the +x and -x faces, 3, 4: the +y and -y faces, 0: none; on two, the nearer (x when
    equal). The arguments after d: _block_extents' bounds[0], [1], [5:10].
    """
    noise = sigmas * (per_z2 * d * d)
    side_x, offset_x = _axis_face(px, half_x, camera_x, d, noise, deepest)
    side_y, offset_y = _axis_face(py, half_y, camera_y, d, noise, deepest)
    if side_x > 0 and (side_y == 0 or offset_x <= offset_y):
        return side_x, offset_x
    if side_y > 0:
        return side_y + 2, offset_y
    return 0, offset_y


@kernel
def _axis_face(value, half, camera, d, noise, deepest):
    """
    Return 1 (+ face), 2 (- face) or 0 along one axis, and the offset inside the face.

    deepest: the largest offset of a face point [m].
    """
    if value > 0 and value > camera and (half - value) * d <= noise * (value - camera) \
            and half - value <= deepest:
        return 1, half - value
    if value < 0 and value < camera and (half + value) * d <= noise * (camera - value) \
            and half + value <= deepest:
        return 2, half + value
    return 0, np.float32(0.0)


@kernel
def _lower_face_points(x, y, mask, depth, heights, measured, bounds, slabs):
    """
    Lower _face_points_numpy's points in heights to the floor bounds[2] (in place).

    slabs: (4, B, 2) float32 per face 1-4 (_face_side) and stretch of bounds[10] along it
    the largest offset inside it and the highest measured height of its lowered points,
    raised in place (face_points_numpy's). Only the points within bounds[9] (face_depth)
    of a face can lie on it: the others skip _face_side.
    """
    height, width = mask.shape
    # per pixel: 0 not a point inside the walls, 1 a point off the faces, 2-5 on face 1-4
    state = np.zeros((height, width), np.int8)
    rows = np.empty(height * width, np.int64)
    cols = np.empty(height * width, np.int64)
    offset = np.empty(height * width, np.float32)
    found = 0
    for r in range(height):
        for c in range(width):
            if not (mask[r, c] and abs(x[r, c]) <= bounds[0] and abs(y[r, c]) <= bounds[1]):
                continue
            state[r, c] = 1
            if bounds[0] - abs(x[r, c]) > bounds[9] and bounds[1] - abs(y[r, c]) > bounds[9]:
                continue
            on, off = _face_side(x[r, c], y[r, c], depth[r, c], bounds[0], bounds[1], bounds[5],
                                 bounds[6], bounds[7], bounds[8], bounds[9])
            if on > 0:
                state[r, c] = on + 1
                rows[found], cols[found], offset[found] = r, c, off
                found += 1
    for m in range(found):
        r, c = rows[m], cols[m]
        low = measured[r, c] - bounds[4]
        if (r + 1 < height and state[r + 1, c] == 1 and measured[r + 1, c] >= low) \
                or (r > 0 and state[r - 1, c] == 1 and measured[r - 1, c] >= low) \
                or (c + 1 < width and state[r, c + 1] == 1 and measured[r, c + 1] >= low) \
                or (c > 0 and state[r, c - 1] == 1 and measured[r, c - 1] >= low):
            continue
        if bounds[2] < heights[r, c]:
            heights[r, c] = bounds[2]
        k = state[r, c] - 2
        if k < 2:
            b = _stretch(y[r, c], bounds[1], bounds[10], slabs.shape[1])
        else:
            b = _stretch(x[r, c], bounds[0], bounds[10], slabs.shape[1])
        slabs[k, b, 0] = max(slabs[k, b, 0], offset[m])
        slabs[k, b, 1] = max(slabs[k, b, 1], measured[r, c])


@kernel
def _cell_levels(x, y, z, measured, mask, cap, observer, depth, extents, full, smooth,
                 options, constants, cell):
    """
    Return estimate_obstacles_numpy's merge grid from the blocks of _block_extents.

    z, measured: the heights of _surface_height with and without the walls lowered; options:
    own_points, reach from the noise, slack from the noise, fill_unobserved_only, the shadow
    growth [cells], shadow_run, capped; constants: see _levels_compiled.
    """
    own_points, fill_unobserved, grow = options[0] != 0, options[3] != 0, options[4]
    count = extents.shape[1]
    i0 = np.empty(count, np.int64)
    i1 = np.empty(count, np.int64)
    j0 = np.empty(count, np.int64)
    j1 = np.empty(count, np.int64)
    block_level = np.empty(count, np.int32)
    scale = constants[6]
    grid_x = grid_y = 0
    for q in range(count):
        i0[q] = max(np.int32(np.floor((extents[0, q] - constants[0]) * scale)), 0)
        i1[q] = np.int32(np.floor((extents[1, q] - constants[1]) * scale))
        j0[q] = max(np.int32(np.floor((extents[2, q] - constants[2]) * scale)), 0)
        j1[q] = np.int32(np.floor((extents[3, q] - constants[3]) * scale))
        block_level[q] = max(np.int32(np.ceil((extents[4, q] + constants[7] - constants[8])
                                              * constants[9])), 1)
        grid_x, grid_y = max(grid_x, i1[q] + 1), max(grid_y, j1[q] + 1)
    grid_x += int(constants[20])
    grid_y += int(constants[20])
    levels = np.zeros((grid_x, grid_y), np.int32)
    smooth_levels = np.zeros((grid_x, grid_y), np.int32)
    touched = np.zeros((grid_x, grid_y), np.int32)
    for q in range(count):
        kind = 1 if full[q] else 2
        for a in range(i0[q], min(i1[q], grid_x - 1) + 1):
            for b in range(j0[q], min(j1[q], grid_y - 1) + 1):
                levels[a, b] = max(levels[a, b], block_level[q])
                touched[a, b] = max(touched[a, b], kind)
                if smooth[q]:
                    smooth_levels[a, b] = max(smooth_levels[a, b], block_level[q])
    has = np.zeros((grid_x, grid_y), np.bool_)
    if own_points:
        own = _own_cells(x, y, z, measured, mask, cap, observer, depth, has, options,
                         constants, cell)
        reached = options[1] != 0
        for a in range(grid_x):
            for b in range(grid_y):
                if has[a, b]:
                    levels[a, b] = max(own[a, b], smooth_levels[a, b])
                elif reached:
                    # a point's square stands for the surface up to its neighbours: it raises
                    # the cells it reaches that hold no point as well
                    levels[a, b] = max(levels[a, b], own[a, b])
    if grow == 0:
        return levels
    out = np.zeros((grid_x + 2 * grow, grid_y + 2 * grow), np.int32)
    for a in range(-grow, grid_x + grow):
        for b in range(-grow, grid_y + grow):
            inside = 0 <= a < grid_x and 0 <= b < grid_y
            if fill_unobserved and inside and (touched[a, b] == 1 or has[a, b]):
                out[a + grow, b + grow] = levels[a, b]
                continue
            highest = 0
            for c in range(max(a - grow, 0), min(a + grow, grid_x - 1) + 1):
                for d in range(max(b - grow, 0), min(b + grow, grid_y - 1) + 1):
                    highest = max(highest, levels[c, d])
            out[a + grow, b + grow] = highest
    return out


@kernel
def _own_cells(x, y, z, measured, mask, cap, observer, depth, has, options, constants, cell):
    """
    Return own_levels_numpy's (GX, GY) own levels and fill has (the grid's shape).

    From the valid points (raised by their slack when outside every region), the bridged runs
    (_run_samples, float64 segments, float32 points) and, with reach, the step edges
    (edge_samples_numpy's float32 points) and the extrapolated samples
    (extrapolated_samples_numpy's, which do not mark has): a pass over the pixels, each
    raising its own point and then the samples of the run that ends at it, then _raise_edges'
    pass (levels are maxima: the order does not matter). The extra points' reach, the median
    reach, is found when the first of them is.
    """
    reached, sigmas, longest, capped = options[1] != 0, options[2] != 0, options[5], \
        options[6] != 0
    along_ray = options[7] != 0
    observing = reached and capped and constants[16] > 0
    grid_x, grid_y = has.shape
    own = np.zeros((grid_x, grid_y), np.int32)
    height, width = mask.shape
    fill = constants[15]
    fill_known = not reached
    origin_x, origin_y, scale, step = constants[4], constants[5], constants[6], constants[14]
    guard, floor, per_step = constants[7], constants[8], constants[9]
    slack_floor, slack_sigmas, per_z2 = constants[10], constants[11], constants[12]
    pitch, share = constants[13], constants[16]
    for r in range(height):
        last = -1
        for c in range(width):
            if not mask[r, c]:
                continue
            pz = z[r, c]
            px, py = x[r, c], y[r, c]
            reach = pitch * depth[r, c] + guard if reached else fill
            square = reach  # the point's own square; the extra samples keep the plain reach
            # a point lowered onto the floor for lying on a wall stands at the floor: the wall's
            # box holds it, no slack
            if (not capped or np.isinf(cap[r, c])) and not pz < measured[r, c]:
                slack = slack_floor
                if sigmas:
                    d = depth[r, c]
                    noisy = slack_sigmas * (per_z2 * d * d)
                    slack = max(slack, noisy)
                    if along_ray and reached:
                        square = reach + noisy * _horizontal_share(px, py, pz, constants)
                pz = pz + slack
            i = int(np.floor((px - origin_x) * scale))
            j = int(np.floor((py - origin_y) * scale))
            if 0 <= i < grid_x and 0 <= j < grid_y:
                has[i, j] = True
                if observing and observer[r, c]:
                    _mark_square(has, px, py, reach * share, origin_x, origin_y, scale)
                level = _point_level(pz, guard, floor, per_step)
                # _raise_square by hand: a per-pixel helper taking an array costs more
                a0, a1, b0, b1 = _square_cells(px, py, square, origin_x, origin_y, scale, grid_x,
                                               grid_y)
                if not reached:
                    own[i, j] = max(own[i, j], level)
                elif a1 - a0 <= 1 and b1 - b0 <= 1:
                    own[a0, b0] = max(own[a0, b0], level)
                    own[a0, b1] = max(own[a0, b1], level)
                    own[a1, b0] = max(own[a1, b0], level)
                    own[a1, b1] = max(own[a1, b1], level)
                else:
                    _raise_square(own, px, py, square, level, origin_x, origin_y, scale)
            if longest >= 1 and last >= 0 and 1 < c - last <= longest + 1 \
                    and (measured[r, c] - measured[r, last] > step
                         or z[r, c] - z[r, last] > step):
                if not fill_known:
                    fill, fill_known = _median_reach(mask, depth, constants), True
                _raise_run(own, has, x, y, measured, r, last, c, fill, reached, constants, cell)
            last = c
    if reached:
        _raise_edges(own, has, x, y, z, mask, depth, fill, fill_known, constants)
        return own
    grown = np.zeros((grid_x, grid_y), np.int32)  # scipy's 3 x 3 maximum_filter, zeros outside
    for a in range(grid_x):
        for b in range(grid_y):
            for c in range(max(a - 1, 0), min(a + 1, grid_x - 1) + 1):
                for d in range(max(b - 1, 0), min(b + 1, grid_y - 1) + 1):
                    grown[a, b] = max(grown[a, b], own[c, d])
    return grown


@kernel
def _point_level(pz, guard, floor, per_step):
    """Return the merge grid level of a point at height pz [m] (at least 0, int32)."""
    return np.int32(max(int(np.ceil((pz + guard - floor) * per_step)), 0))


@kernel
def _horizontal_share(px, py, pz, constants):
    """Return the horizontal part of the unit ray from the viewpoint (constants 17..19)."""
    dx, dy, dz = px - constants[17], py - constants[18], pz - constants[19]
    across = np.float32(np.sqrt(dx * dx + dy * dy))
    return across / max(np.float32(np.sqrt(dx * dx + dy * dy + dz * dz)), np.float32(1e-6))


@kernel
def _raise_unheld(own, px, py, level, half, constants):
    """Raise own to level by the square of an extra point that does not mark its cell held."""
    grid_x, grid_y = own.shape
    origin_x, origin_y, scale = constants[4], constants[5], constants[6]
    i = int(np.floor((px - origin_x) * scale))
    j = int(np.floor((py - origin_y) * scale))
    if 0 <= i < grid_x and 0 <= j < grid_y:
        _raise_square(own, px, py, half, level, origin_x, origin_y, scale)


@kernel
def _raise_point(own, has, px, py, pz, half, reached, constants):
    """Raise own by an extra point (a run's or an edge's sample) and mark its cell in has."""
    grid_x, grid_y = has.shape
    origin_x, origin_y, scale = constants[4], constants[5], constants[6]
    i = int(np.floor((px - origin_x) * scale))
    j = int(np.floor((py - origin_y) * scale))
    if i < 0 or i >= grid_x or j < 0 or j >= grid_y:
        return
    has[i, j] = True
    level = _point_level(pz, constants[7], constants[8], constants[9])
    if reached:
        _raise_square(own, px, py, half, level, origin_x, origin_y, scale)
    else:
        own[i, j] = max(own[i, j], level)


@kernel
def _raise_run(own, has, x, y, measured, r, last, c, fill, reached, constants, cell):
    """Raise own by the samples of the bridged run from (r, last) to (r, c) (_run_samples')."""
    sx, sy, sz = np.float64(x[r, last]), np.float64(y[r, last]), np.float64(measured[r, last])
    ex, ey, ez = np.float64(x[r, c]), np.float64(y[r, c]), np.float64(measured[r, c])
    steps = np.int64(np.ceil(np.hypot(ex - sx, ey - sy) / (0.25 * cell))) + 1
    for k in range(steps):
        share = k / max(steps - 1, 1)
        _raise_point(own, has, np.float32(sx + (ex - sx) * share),
                     np.float32(sy + (ey - sy) * share), np.float32(sz + (ez - sz) * share),
                     fill, reached, constants)


@kernel
def _raise_edges(own, has, x, y, z, mask, depth, fill, fill_known, constants):
    """
    Raise own by the step edges from each valid pixel down to its valid 4-neighbours.

    Also across one pixel without a point, along a row or a column, to the next one; and by
    extrapolated_samples_numpy's points past the last pixels before no depth (their cells are
    not marked as held).

    Every pair of neighbours is looked at once (a - b > step is b - a < -step exactly); the
    median reach fill is found at the first edge unless fill_known.
    """
    height, width = mask.shape
    step = constants[14]
    for r in range(height):
        for c in range(width):
            if not mask[r, c]:
                continue
            for rr, cc in ((r + 1, c), (r, c + 1), (r + 2, c), (r, c + 2)):
                if rr >= height or cc >= width or not mask[rr, cc]:
                    continue
                if (rr - r == 2 and mask[r + 1, c]) or (cc - c == 2 and mask[r, c + 1]):
                    continue  # two apart only across a pixel without a point
                drop = z[r, c] - z[rr, cc]
                if not (drop > step or drop < -step):
                    continue
                if not fill_known:
                    fill, fill_known = _median_reach(mask, depth, constants), True
                if drop > step:
                    _raise_edge(own, has, x, y, z, depth, r, c, rr, cc, fill, constants)
                else:
                    _raise_edge(own, has, x, y, z, depth, rr, cc, r, c, fill, constants)
            level = -1  # the pixel's level, found at its first extrapolated sample
            for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                rr, cc, ro, co = r + dr, c + dc, r - dr, c - dc
                if 0 <= rr < height and 0 <= cc < width and mask[rr, cc]:
                    continue
                if not (0 <= ro < height and 0 <= co < width and mask[ro, co]):
                    continue
                if abs(z[r, c] - z[ro, co]) > step:
                    continue
                if not fill_known:
                    fill, fill_known = _median_reach(mask, depth, constants), True
                if level < 0:
                    level = _point_level(z[r, c], constants[7], constants[8], constants[9])
                dx, dy = x[r, c] - x[ro, co], y[r, c] - y[ro, co]
                for k in range(2):
                    share = np.float32(0.5) if k == 0 else np.float32(1.0)
                    _raise_unheld(own, x[r, c] + share * dx, y[r, c] + share * dy, level, fill,
                                  constants)


@kernel
def _raise_edge(own, has, x, y, z, depth, r, c, rr, cc, fill, constants):
    """Raise own by the two samples of the step edge from (r, c) towards (rr, cc)."""
    reach = constants[13] * depth[r, c] + constants[7]
    dx, dy = x[rr, cc] - x[r, c], y[rr, cc] - y[r, c]
    toward = min(np.float32(1.0), reach / max(
        np.float32(np.sqrt(dx * dx + dy * dy)), np.float32(1e-6)))
    for k in range(2):
        share = np.float32(0.5) if k == 0 else np.float32(1.0)
        _raise_point(own, has, x[r, c] + share * toward * dx, y[r, c] + share * toward * dy,
                     z[r, c], fill, True, constants)


@kernel
def _mark_square(has, px, py, half, origin_x, origin_y, scale):
    """Set has over the cells of the square of half edge half about (px, py) (clipped)."""
    grid_x, grid_y = has.shape
    a0, a1, b0, b1 = _square_cells(px, py, half, origin_x, origin_y, scale, grid_x, grid_y)
    for a in range(a0, a1 + 1):
        for b in range(b0, b1 + 1):
            has[a, b] = True


@kernel
def _raise_square(own, px, py, half, level, origin_x, origin_y, scale):
    """
    Raise own to level over the cells of the square of half edge half about (px, py).

    A square within one cell per axis (a point's square at the usual reach) touches at most
    2 x 2 cells: their four maxima go without loops (a cell met twice takes the same level).
    """
    grid_x, grid_y = own.shape
    a0, a1, b0, b1 = _square_cells(px, py, half, origin_x, origin_y, scale, grid_x, grid_y)
    if a1 - a0 <= 1 and b1 - b0 <= 1:
        own[a0, b0] = max(own[a0, b0], level)
        own[a0, b1] = max(own[a0, b1], level)
        own[a1, b0] = max(own[a1, b0], level)
        own[a1, b1] = max(own[a1, b1], level)
        return
    for a in range(a0, a1 + 1):
        for b in range(b0, b1 + 1):
            own[a, b] = max(own[a, b], level)


@kernel
def _square_cells(px, py, half, origin_x, origin_y, scale, grid_x, grid_y):
    """Return the first and last cells (a0, a1, b0, b1) of the square of half edge half."""
    a0 = min(max(int(np.floor((px - half - origin_x) * scale)), 0), grid_x - 1)
    a1 = min(max(int(np.floor((px + half - origin_x) * scale)), 0), grid_x - 1)
    b0 = min(max(int(np.floor((py - half - origin_y) * scale)), 0), grid_y - 1)
    b1 = min(max(int(np.floor((py + half - origin_y) * scale)), 0), grid_y - 1)
    return a0, a1, b0, b1


@kernel
def _median_reach(mask, depth, constants):
    """
    Return np.median of the valid pixels' reach pitch x depth + guard (float32).

    Selected by the reaches' bit patterns (ordered as the values, for positive floats): a
    histogram of their leading bits finds the bins of the middle ranks, and only the values in
    those are sorted; numpy's (numba's) median where a reach is not a positive finite float.
    """
    height, width = mask.shape
    values = np.empty(height * width, np.float32)
    n = 0
    positive = True
    for r in range(height):
        for c in range(width):
            if mask[r, c]:
                value = constants[13] * depth[r, c] + constants[7]
                values[n] = value
                positive = positive and value > 0 and value < np.inf
                n += 1
    if n == 0:
        return constants[15]
    if not positive:
        return np.float32(np.median(values[:n]))
    keys = values[:n].view(np.int32) >> _MEDIAN_SHIFT
    first, last = keys.min(), keys.max()
    if last - first >= _MEDIAN_BINS:
        return np.float32(np.median(values[:n]))
    counts = np.zeros(last - first + 1, np.int64)
    for m in range(n):
        counts[keys[m] - first] += 1
    half = n >> 1
    low_rank = half - 1 if n % 2 == 0 else half
    low_bin = high_bin = -1
    before = below = 0
    for b in range(len(counts)):
        if low_bin < 0 and before + counts[b] > low_rank:
            low_bin, below = b, before
        if before + counts[b] > half:
            high_bin = b
            break
        before += counts[b]
    chosen = np.empty(before + counts[high_bin] - below, np.float32)
    k = 0
    for m in range(n):
        if low_bin <= keys[m] - first <= high_bin:
            chosen[k] = values[m]
            k += 1
    chosen.sort()
    if n % 2 == 1:
        return chosen[half - below]
    return np.float32((chosen[half - 1 - below] + chosen[half - below]) / 2)


_MEDIAN_SHIFT = 15  # _median_reach's bins: float32 bit patterns without their 15 lowest bits


_MEDIAN_BINS = 1 << 16
