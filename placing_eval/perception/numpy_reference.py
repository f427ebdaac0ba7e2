# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The numpy implementation of the compiled perception stages, kept as their tested reference.

These are the vectorised numpy versions of decimation (subsampling), the temporal filter,
camera -> world with the crop, the noise estimate, the integral-image normals, HoPE region
growing and the obstacle map (its region caps and its boxes) that placing_perception ran before
its stages became numba kernels (placing_perception.jit); the obstacle map's stay in
placing_perception.obstacles (its switch.NUMPY_ONLY runs the pipeline on them) and are named
here. They are not used at run time; test/placing_eval/perception/
test_numpy_reference.py checks that the kernels give the same results on the thesis scenes and
on randomized scenes. Same signatures and outputs as the placing_perception functions of the
same names.
"""

from __future__ import annotations

import math

import numpy as np
from placing_common.cell import Container
from placing_common.geometry import Pose
from placing_perception.decimation import decimate_xyz, DecimationConfig
from placing_perception.errors import InputShapeError
from placing_perception.hope import HopeConfig, HopeResult
from placing_perception.normals import NoiseEstimate, NormalConfig, NormalField
from placing_perception.obstacles.caps import region_caps_and_noise_numpy
from placing_perception.obstacles.reference import estimate_obstacles_numpy
from placing_perception.temporal_filter import persistence_table, TemporalFilterConfig
from placing_perception.transform import WorkingVolumeConfig, WorldCloud
from placing_perception.validation import (organized_depth, organized_mask, organized_planes,
                                           organized_xyz)
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ['decimate_to_planes', 'TemporalFilter', 'to_world', 'bounding_window',
           'estimate_noise', 'estimate_normals', 'grow_regions', 'adaptive_gates',
           'region_caps_and_noise', 'estimate_obstacles']


# ---- placing_perception/decimation.py ----


def decimate_to_planes(xyz, valid, config: DecimationConfig | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """
    decimate_xyz, returning contiguous (3, h, w) float32 x, y, z planes and an (h, w) mask.

    valid None: finite points with z > 0. One strided pass over the input when subsampling.
    """
    config = config if config is not None else DecimationConfig()
    xyz = organized_xyz(xyz)
    if config.method == 'subsample' or config.factor == 1:
        d = config.factor
        planes = np.ascontiguousarray(xyz[::d, ::d].transpose(2, 0, 1))
        z = planes[2]
        small_valid = np.isfinite(z)
        small_valid &= z > 0
        if valid is not None:
            small_valid &= organized_mask(valid, xyz.shape[:2])[::d, ::d]
        return planes, small_valid
    small, small_valid = decimate_xyz(xyz, valid, config)
    return np.ascontiguousarray(small.transpose(2, 0, 1)), small_valid


# ---- placing_perception/temporal_filter.py ----


class TemporalFilter:
    """
    Stateful temporal filter over an organized depth image or cloud (vectorised per pixel).

    apply_depth: (H, W) depth [m], 0 or non-finite = no depth.
    apply_planes: (3, H, W) x, y, z planes [m] in the camera optical frame with an (H, W)
    validity mask; z is filtered and x, y scaled along each pixel's ray.
    apply_xyz: the same for an (H, W, 3) cloud.
    A change of resolution or of input kind starts a new history (as librealsense does on a
    new stream profile).
    """

    def __init__(self, config: TemporalFilterConfig | None = None) -> None:
        self.config = config if config is not None else TemporalFilterConfig()
        self._table = persistence_table(self.config.persistence)
        self._alpha = np.float32(self.config.alpha)
        self._one_minus_alpha = np.float32(1.0) - self._alpha
        self._delta = np.float32(self.config.delta)
        self._unit = np.float32(self.config.depth_unit)
        self._kind = ''
        self._shape: tuple = ()
        self._last = np.zeros((0, 0), np.float32)
        self._history = np.zeros((0, 0), np.uint8)
        self._last_planes = np.zeros((3, 0, 0), np.float32)
        self.frames = 0

    def reset(self) -> None:
        """Forget all history: the next frame passes through unchanged."""
        self._kind = ''
        self._shape = ()
        self.frames = 0

    def _prepare(self, kind: str, shape: tuple) -> None:
        if kind == self._kind and shape == self._shape:
            return
        self._kind, self._shape = kind, shape
        self._last = np.zeros(shape, np.float32)
        self._history = np.zeros(shape, np.uint8)
        if kind == 'planes':
            self._last_planes = np.zeros((3,) + shape, np.float32)
        self.frames = 0

    def _step(self, cur: np.ndarray, cur_valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Advance one frame on (H, W) depth in units (0 where invalid).

        Return the output in units and the (H, W) mask of pixels filled from the history.
        """
        prev = self._last
        prev_valid = prev > 0
        agree = np.abs(cur - prev) < self._delta
        agree &= cur_valid
        agree &= prev_valid
        filtered = cur * self._alpha
        filtered += prev * self._one_minus_alpha
        if self.config.quantize:
            np.floor(filtered, out=filtered)
        out = np.where(agree, filtered, cur)
        self._last = np.where(cur_valid, out, prev)
        fill = self._table[self._history]
        fill &= prev_valid
        fill &= ~cur_valid
        np.copyto(out, prev, where=fill)
        history = np.left_shift(self._history, 1)
        history[cur_valid & ~agree] = 0
        history |= cur_valid
        self._history = history
        self.frames += 1
        return out, fill

    def apply_depth(self, depth) -> np.ndarray:
        """Filter one (H, W) depth image [m]; return the filtered (H, W) float32 image [m]."""
        depth = organized_depth(depth)
        if not self.config.enabled:
            return np.where(np.isfinite(depth) & (depth > 0), depth, np.float32(0))
        self._prepare('depth', depth.shape)
        cur_valid = np.isfinite(depth) & (depth > 0)
        cur = np.where(cur_valid, depth, np.float32(0)) / self._unit
        if self.config.quantize:
            np.rint(cur, out=cur)
            cur_valid &= cur > 0
        out, _ = self._step(cur, cur_valid)
        out *= self._unit
        return out

    def apply_planes(self, planes, valid=None) -> tuple[np.ndarray, np.ndarray]:
        """
        Filter one organized cloud given as planes.

        planes: (3, H, W) x, y, z [m], camera optical frame (z is the depth along the ray);
        valid: (H, W) bool or None (then z > 0 and finite).
        Return the filtered (3, H, W) float32 planes (0 where invalid) and their (H, W) mask.
        """
        planes = organized_planes(planes)
        z = planes[2]
        cur_valid = np.isfinite(z) & (z > 0)
        if valid is not None:
            cur_valid &= organized_mask(valid, z.shape)
        if not self.config.enabled:
            out = np.zeros(planes.shape, np.float32)
            np.copyto(out, planes, where=cur_valid)
            return out, cur_valid
        self._prepare('planes', z.shape)
        cur = np.zeros(z.shape, np.float32)
        np.divide(z, self._unit, out=cur, where=cur_valid)
        if self.config.quantize:
            np.rint(cur, out=cur)
            cur_valid &= cur > 0
        out_units, fill = self._step(cur, cur_valid)
        ratio = np.zeros(z.shape, np.float32)
        np.divide(out_units * self._unit, z, out=ratio, where=cur_valid)
        out = np.zeros(planes.shape, np.float32)
        np.multiply(planes, ratio, out=out, where=cur_valid)
        np.copyto(self._last_planes, out, where=cur_valid)
        np.copyto(out, self._last_planes, where=fill)
        return out, cur_valid | fill

    def apply_xyz(self, xyz, valid=None) -> tuple[np.ndarray, np.ndarray]:
        """
        Filter one organized cloud (H, W, 3) [m] in the camera optical frame.

        valid: (H, W) bool or None. Return the filtered (H, W, 3) float32 cloud (0 where
        invalid) and its (H, W) mask; same state as apply_planes.
        """
        xyz = organized_xyz(xyz)
        out, out_valid = self.apply_planes(xyz.transpose(2, 0, 1), valid)
        return np.ascontiguousarray(out.transpose(1, 2, 0)), out_valid

    def __repr__(self) -> str:
        return f'TemporalFilter({self.config!r}, frames={self.frames})'


# ---- placing_perception/transform.py ----


def to_world(planes, valid, world_T_optical: Pose, container: Container,
             config: WorkingVolumeConfig | None = None) -> WorldCloud:
    """
    Transform an organized cloud to the world and crop it.

    planes: (3, H, W) x, y, z [m] in the camera optical frame, finite everywhere (invalid
    pixels may hold any finite value; TemporalFilter.apply_planes returns 0 there);
    valid: (H, W) bool; world_T_optical: pose of the optical frame in the world;
    container: the known container (inner footprint centred on the world origin, floor top at
    z = 0).
    """
    config = config if config is not None else WorkingVolumeConfig()
    planes = organized_planes(planes)
    shape = planes.shape[1:]
    valid = organized_mask(valid, shape)
    matrix = world_T_optical.matrix()
    rotation = matrix[:3, :3].astype(np.float32)
    translation = matrix[:3, 3].astype(np.float32)
    depth = planes[2]
    mask = valid & (depth >= np.float32(config.min_depth))
    mask &= depth <= np.float32(config.max_depth)
    world = (rotation @ planes.reshape(3, -1)).reshape((3,) + shape)
    world += translation[:, None, None]
    half_x = np.float32(container.inner_size[0] / 2 + config.margin)
    half_y = np.float32(container.inner_size[1] / 2 + config.margin)
    mask &= np.abs(world[0]) <= half_x
    mask &= np.abs(world[1]) <= half_y
    mask &= world[2] >= np.float32(-config.floor_tolerance)
    if math.isfinite(config.max_height):
        mask &= world[2] <= np.float32(config.max_height)
    world *= mask
    return WorldCloud(world, mask, depth * mask, matrix[:3, 3].copy())


# ---- placing_perception/normals.py ----


_TRIMMED_SHARE = 0.8


_TRIMMED_VARIANCE = 0.4374


def estimate_noise(planes, depth, mask) -> NoiseEstimate:
    """
    Estimate the frame's noise from the height differences of grid neighbours.

    planes: (3, H, W) world x, y, z [m]; depth: (H, W) optical z [m]; mask: (H, W) bool.
    Every pair of
    valid 4-neighbours gives |dz| / z^2; the pairs above the 80th percentile (edges, slopes,
    steps) are dropped and the rest's mean square is rescaled as for a normal distribution cut
    at its 80th percentile. The height differences of a level surface are pure noise; sloped
    or stepped pairs are the largest and fall in the cut. A trimmed mean square instead of a
    median: sensors with coarse depth steps (a Kinect's disparity steps) give dz = 0 for more
    than half of the pairs.
    """
    planes = np.asarray(planes, np.float32)
    depth = np.asarray(depth, np.float32)
    mask = np.asarray(mask, bool)
    # every other row is plenty (thousands of pairs) and a quarter of the work
    height, depth, mask, x, y = (a[::2] for a in (planes[2], depth, mask, planes[0], planes[1]))
    ratios, pitches = [], []
    for axis in (0, 1):
        a = [slice(None), slice(None)]
        b = [slice(None), slice(None)]
        a[axis], b[axis] = slice(None, -1), slice(1, None)
        a, b = tuple(a), tuple(b)
        both = mask[a] & mask[b]
        mean_depth = (depth[a][both] + depth[b][both]) * np.float32(0.5)
        safe = np.maximum(mean_depth, np.float32(1e-3))
        ratios.append(np.abs(height[a][both] - height[b][both]) / (safe * safe))
        if axis == 1:
            step = np.abs(x[a][both] - x[b][both]) + np.abs(y[a][both] - y[b][both])
            pitches.append(step / safe)
    values = np.concatenate(ratios)
    if len(values) < 50:
        return NoiseEstimate(0.0, int(len(values)), 0.0)
    k = int(_TRIMMED_SHARE * (len(values) - 1))
    kept = np.partition(values, k)[:k + 1].astype(np.float64)
    pitch = np.concatenate(pitches)
    # |dx| + |dy| of a step in a random direction is 4 / pi of its length on average
    pitch = float(np.median(pitch)) * np.pi / 4 if len(pitch) else 0.0
    return NoiseEstimate(float(np.sqrt(np.mean(kept * kept) / _TRIMMED_VARIANCE)),
                         int(len(values)), pitch)


def depth_edges(depth: np.ndarray, valid: np.ndarray, config: NormalConfig,
                noise: NoiseEstimate | None = None) -> np.ndarray:
    """Return the (H, W) bool map of edge pixels (see the module docstring)."""
    factor = config.depth_change_factor
    if noise is not None:
        factor = max(factor, config.edge_sigmas * noise.diff_per_z2)
    threshold = depth * depth
    threshold *= np.float32(factor)
    np.maximum(threshold, np.float32(config.min_depth_change), out=threshold)
    invalid = ~valid
    edge = invalid.copy()
    edge[:, :-1] |= invalid[:, 1:]
    edge[:, 1:] |= invalid[:, :-1]
    edge[:-1] |= invalid[1:]
    edge[1:] |= invalid[:-1]
    jump = np.abs(depth[:, 1:] - depth[:, :-1]) > threshold[:, :-1]
    edge[:, :-1] |= jump
    edge[:, 1:] |= jump
    jump = np.abs(depth[1:] - depth[:-1]) > threshold[:-1]
    edge[:-1] |= jump
    edge[1:] |= jump
    edge[0] = edge[-1] = True
    edge[:, 0] = edge[:, -1] = True
    return edge


def window_radius(depth: np.ndarray, edge: np.ndarray, config: NormalConfig) -> np.ndarray:
    """Return the (H, W) uint8 window radius per pixel; 0 where no window fits."""
    if config.depth_dependent:
        wanted = depth * np.float32(config.window_radius / config.reference_depth)
        np.rint(wanted, out=wanted)
        np.clip(wanted, 1, config.max_radius, out=wanted)
        wanted = wanted.astype(np.uint8)
    else:
        size = int(np.clip(round(config.window_radius), 1, config.max_radius))
        wanted = np.full(depth.shape, size, np.uint8)
    # radius = how many 3 x 3 erosions of the edge-free set a pixel survives (chessboard
    # distance to the nearest edge pixel minus one), capped by the wanted radius
    radius = np.zeros(depth.shape, np.uint8)
    free = ~edge
    top = int(wanted.max())
    shrunk = np.zeros_like(free)
    for _ in range(top):
        shrunk[:, 1:-1] = free[:, 1:-1] & free[:, :-2]
        shrunk[:, 1:-1] &= free[:, 2:]
        free = np.zeros_like(free)
        free[1:-1] = shrunk[1:-1] & shrunk[:-2]
        free[1:-1] &= shrunk[2:]
        radius += free
    np.minimum(radius, wanted, out=radius)
    return radius


def _fill_holes(planes, depth, mask, config: NormalConfig, noise):
    """Return planes, depth and mask with the isolated dropouts filled (see fill_holes)."""
    height, width = mask.shape
    inner = mask.astype(np.uint8)
    count = np.zeros((height - 2, width - 2), np.uint8)
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            if (dr, dc) != (1, 1):
                count += inner[dr:dr + height - 2, dc:dc + width - 2]
    rows, cols = np.nonzero((count >= 5) & ~mask[1:-1, 1:-1])
    if len(rows) == 0:
        return planes, depth, mask
    rows += 1
    cols += 1
    offsets = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]
    near_r = rows[:, None] + np.array([o[0] for o in offsets])[None]
    near_c = cols[:, None] + np.array([o[1] for o in offsets])[None]
    ok = mask[near_r, near_c]
    count = ok.sum(axis=1)
    chosen = count >= 5
    if not chosen.any():
        return planes, depth, mask
    rows, cols, near_r, near_c, ok, count = (
        a[chosen] for a in (rows, cols, near_r, near_c, ok, count))
    near_depth = depth[near_r, near_c]
    high = np.where(ok, near_depth, -np.inf).max(axis=1)
    low = np.where(ok, near_depth, np.inf).min(axis=1)
    mean_depth = np.where(ok, near_depth, 0.0).sum(axis=1) / count
    factor = config.depth_change_factor
    if noise is not None:
        factor = max(factor, config.edge_sigmas * noise.diff_per_z2)
    threshold = np.maximum(np.float32(factor) * mean_depth * mean_depth,
                           np.float32(config.min_depth_change))
    good = (high - low) <= threshold
    if not good.any():
        return planes, depth, mask
    rows, cols, near_r, near_c, ok, count = (
        a[good] for a in (rows, cols, near_r, near_c, ok, count))
    planes = planes.copy()
    for i in range(3):
        planes[i][rows, cols] = np.where(ok, planes[i][near_r, near_c], 0.0).sum(axis=1) / count
    depth = depth.copy()
    depth[rows, cols] = mean_depth[good]
    mask = mask.copy()
    mask[rows, cols] = True
    return planes, depth, mask


def estimate_normals(planes, mask, depth, viewpoint, config: NormalConfig | None = None,
                     noise: NoiseEstimate | None = None) -> NormalField:
    """
    Estimate normals on an organized cloud.

    planes: (3, H, W) float32 x, y, z planes [m] in any frame (the world, normally), finite
    everywhere (values outside mask are not used); mask: (H, W) bool, points to use;
    depth: (H, W) optical z of each pixel [m] (edges and window size); viewpoint: (3,) camera
    origin in the planes' frame [m]: normals point towards it; noise: the frame's
    NoiseEstimate (None: the fixed depth-change threshold only).
    """
    config = config if config is not None else NormalConfig()
    planes, mask, depth, viewpoint = _normal_inputs(planes, mask, depth, viewpoint)
    shape = planes.shape[1:]
    empty = NormalField(np.zeros((3,) + shape, np.float32), np.zeros(shape, bool),
                        np.zeros(shape, np.uint8))
    if shape[0] < 3 or shape[1] < 3 or not mask.any():
        return empty
    inside, measured, own_depth = mask, planes, depth
    if config.fill_holes:
        planes, depth, mask = _fill_holes(planes, depth, mask, config, noise)
    edge = depth_edges(depth, mask, config, noise)
    radius = window_radius(depth, edge, config)
    radius *= inside
    sparse = config.sparse_min_points > 0 and noise is not None and noise.diff_per_z2 > 0
    if int(radius.max()) == 0 and not sparse:
        return empty
    grad_u, grad_v = _window_gradients(planes, radius)
    normals, valid = _oriented_cross(grad_u, grad_v, planes, viewpoint, radius)
    radius *= valid
    if sparse:
        _sparse_normals(measured, own_depth, inside, viewpoint, config, noise, normals, valid,
                        radius)
    return NormalField(normals, valid, radius)


def _sparse_normals(planes, depth, mask, viewpoint, config: NormalConfig, noise: NoiseEstimate,
                    normals, valid, radius) -> None:
    """
    Give the valid pixels without a window normal a plane fit's normal, in place.

    See NormalConfig.sparse_min_points: the scatter sums over each pixel's near pixels, offset
    by offset in the kernel's order, for all such pixels at once.
    """
    rows, cols = np.nonzero(mask & ~valid)
    if len(rows) == 0:
        return
    height, width = mask.shape
    f32, f64 = np.float32, np.float64
    factor = f32(max(config.depth_change_factor, config.edge_sigmas * noise.diff_per_z2))
    centre = depth[rows, cols]
    size = int(np.clip(round(config.window_radius), 1, config.max_radius))
    want = np.full(len(rows), max(size, config.sparse_radius), np.int64)
    if config.depth_dependent:
        scale = f32(config.window_radius / config.reference_depth)
        wanted = np.minimum(np.maximum(np.rint(centre * scale), f32(1)), f32(config.max_radius))
        want = np.maximum(wanted.astype(np.int64), config.sparse_radius)
    threshold = np.maximum(centre * centre * factor, f32(config.min_depth_change))
    own = planes[:, rows, cols]
    d = own.astype(f64) - viewpoint[:, None].astype(f64)
    length = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    fit = length > 0
    dx, dy, dz = d / np.where(fit, length, 1.0)
    zero = np.zeros(len(rows))
    first = (np.abs(dx) <= np.abs(dy)) & (np.abs(dx) <= np.abs(dz))
    second = ~first & (np.abs(dy) <= np.abs(dz))
    ex, ey, ez = np.where(first, np.array([zero, dz, -dy]),
                          np.where(second, np.array([-dz, zero, dx]), np.array([dy, -dx, zero])))
    norm = np.sqrt(ex * ex + ey * ey + ez * ez)
    ex, ey, ez = ex / norm, ey / norm, ez / norm
    fx, fy, fz = dy * ez - dz * ey, dz * ex - dx * ez, dx * ey - dy * ex
    count = np.zeros(len(rows), np.int64)
    sums = np.zeros((9, len(rows)), f64)
    top = int(want.max())
    for di in range(-top, top + 1):
        for dj in range(-top, top + 1):
            a, b = rows + di, cols + dj
            near = (abs(di) <= want) & (abs(dj) <= want)
            near &= (a >= 0) & (a < height) & (b >= 0) & (b < width)
            a, b = np.clip(a, 0, height - 1), np.clip(b, 0, width - 1)
            near &= mask[a, b] & ~(np.abs(depth[a, b] - centre) > threshold)
            qx, qy, qz = (planes[:, a, b] - own).astype(f64)
            count += near
            sums += np.where(near, np.array([qx, qy, qz, qx * qx, qx * qy, qx * qz, qy * qy,
                                             qy * qz, qz * qz]), 0.0)
    sx, sy, sz, sxx, sxy, sxz, syy, syz, szz = sums
    fit &= count >= config.sparse_min_points
    n = np.maximum(count, 1)
    mx, my, mz = sx / n, sy / n, sz / n
    cxx, cxy, cxz = sxx - sx * mx, sxy - sx * my, sxz - sx * mz
    cyy, cyz, czz = syy - sy * my, syz - sy * mz, szz - sz * mz
    cex = cxx * ex + cxy * ey + cxz * ez
    cey = cxy * ex + cyy * ey + cyz * ez
    cez = cxz * ex + cyz * ey + czz * ez
    cfx = cxx * fx + cxy * fy + cxz * fz
    cfy = cxy * fx + cyy * fy + cyz * fz
    cfz = cxz * fx + cyz * fy + czz * fz
    cdx = cxx * dx + cxy * dy + cxz * dz
    cdy = cxy * dx + cyy * dy + cyz * dz
    cdz = cxz * dx + cyz * dy + czz * dz
    suu = ex * cex + ey * cey + ez * cez
    suv = fx * cex + fy * cey + fz * cez
    svv = fx * cfx + fy * cfy + fz * cfz
    suw = dx * cex + dy * cey + dz * cez
    svw = dx * cfx + dy * cfy + dz * cfz
    sww = dx * cdx + dy * cdy + dz * cdz
    spacing = f64(f32(noise.pitch)) * centre
    half = (suu + svv) / 2
    det = suu * svv - suv * suv
    smaller = half - np.sqrt(np.maximum(half * half - det, 0.0))
    full = (want * (want + 1)).astype(f64) / 3
    fit &= ~(smaller < count * f64(f32(config.sparse_spread)) * full * spacing * spacing)
    fit &= det > 0
    det = np.where(fit, det, 1.0)
    slope_u = (svv * suw - suv * svw) / det
    slope_v = (suu * svw - suv * suw) / det
    residual = sww - slope_u * suw - slope_v * svw
    sigma = f64(f32(config.sparse_fit_sigmas)) * f32(noise.diff_per_z2) * centre * centre
    fit &= ~(2 * residual > (count - 3) * sigma * sigma)
    normal = np.array([dx - slope_u * ex - slope_v * fx, dy - slope_u * ey - slope_v * fy,
                       dz - slope_u * ez - slope_v * fz])
    scale_n = -1.0 / np.sqrt(normal[0] * normal[0] + normal[1] * normal[1]
                             + normal[2] * normal[2])
    normals[:, rows[fit], cols[fit]] = (normal * scale_n)[:, fit].astype(f32)
    valid[rows[fit], cols[fit]] = True
    radius[rows[fit], cols[fit]] = want[fit]


def _normal_inputs(planes, mask, depth, viewpoint) -> tuple:
    """Coerce and check estimate_normals' inputs; InputShapeError names a mismatch."""
    planes = organized_planes(planes)
    shape = planes.shape[1:]
    mask = organized_mask(mask, shape, 'mask')
    depth = organized_depth(depth)
    if depth.shape != shape:
        raise InputShapeError(f'depth must have shape {shape}, got {depth.shape}')
    viewpoint = np.asarray(viewpoint, np.float32).reshape(-1)
    if viewpoint.shape != (3,):
        raise InputShapeError(f'viewpoint must have 3 components, got {viewpoint.shape}')
    return planes, mask, depth, viewpoint


def _window_gradients(planes: np.ndarray, radius: np.ndarray) -> tuple:
    """
    Return the (3, H, W) horizontal and vertical window differences of every pixel.

    Each pixel's window has its own radius [pixels] (0: none); the sums come from running
    pair sums, integral-image style, so each radius costs a few passes over the grid.
    """
    height, width = radius.shape
    top = int(radius.max())
    pad = top + 1
    padded = np.zeros((3, height + 2 * pad, width + 2 * pad), np.float32)
    padded[:, pad:pad + height, pad:pad + width] = planes
    # pairs of horizontal (vertical) neighbours, then their running sums over 2k+1 rows
    # (columns): a window's telescoped sum is the pair right of it minus the pair left of it
    pairs_u = padded[:, :, :-1] + padded[:, :, 1:]
    pairs_v = padded[:, :-1] + padded[:, 1:]
    band_u = pairs_u[:, pad:pad + height].copy()
    band_v = pairs_v[:, :, pad:pad + width].copy()
    grad_u = np.zeros((3, height, width), np.float32)
    grad_v = np.zeros((3, height, width), np.float32)
    for k in range(1, top + 1):
        band_u += pairs_u[:, pad - k:pad - k + height]
        band_u += pairs_u[:, pad + k:pad + k + height]
        band_v += pairs_v[:, :, pad - k:pad - k + width]
        band_v += pairs_v[:, :, pad + k:pad + k + width]
        chosen = radius == k
        if not chosen.any():
            continue
        chosen = chosen.astype(np.float32)
        right, left = pad + k, pad - k - 1
        grad_u += (band_u[:, :, right:right + width] - band_u[:, :, left:left + width]) * chosen
        grad_v += (band_v[:, right:right + height] - band_v[:, left:left + height]) * chosen
    return grad_u, grad_v


def _oriented_cross(grad_u: np.ndarray, grad_v: np.ndarray, planes: np.ndarray,
                    viewpoint: np.ndarray, radius: np.ndarray) -> tuple:
    """Return the unit (3, H, W) normals v x u turned towards viewpoint, and their (H, W) mask."""
    ux, uy, uz = grad_u
    vx, vy, vz = grad_v
    normals = np.empty(grad_u.shape, np.float32)
    np.subtract(vy * uz, vz * uy, out=normals[0])
    np.subtract(vz * ux, vx * uz, out=normals[1])
    np.subtract(vx * uy, vy * ux, out=normals[2])
    toward = (viewpoint[0] - planes[0]) * normals[0]
    toward += (viewpoint[1] - planes[1]) * normals[1]
    toward += (viewpoint[2] - planes[2]) * normals[2]
    length = normals[0] * normals[0]
    length += normals[1] * normals[1]
    length += normals[2] * normals[2]
    np.sqrt(length, out=length)
    valid = radius > 0
    valid &= length > 0
    scale = np.zeros(radius.shape, np.float32)
    np.divide(np.float32(1), length, out=scale, where=valid)
    scale *= np.float32(1) - np.float32(2) * (toward < 0)
    normals *= scale
    return normals, valid


# ---- placing_perception/hope.py ----


_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], bool)


def _components_4(horizontal: np.ndarray, join_u: np.ndarray, join_v: np.ndarray) -> np.ndarray:
    height, width = horizontal.shape
    grid = np.zeros((2 * height - 1, 2 * width - 1), bool)
    grid[::2, ::2] = horizontal
    grid[::2, 1::2] = join_u
    grid[1::2, ::2] = join_v
    labels, _ = ndimage.label(grid, structure=_CROSS)
    return labels[::2, ::2]


def _components_8(horizontal: np.ndarray, z: np.ndarray, dz_max: np.float32,
                  join_u: np.ndarray, join_v: np.ndarray) -> np.ndarray:
    height, width = horizontal.shape
    index = np.arange(height * width).reshape(height, width)
    join_d = horizontal[:-1, :-1] & horizontal[1:, 1:]
    join_d &= np.abs(z[1:, 1:] - z[:-1, :-1]) < dz_max
    join_a = horizontal[:-1, 1:] & horizontal[1:, :-1]
    join_a &= np.abs(z[1:, :-1] - z[:-1, 1:]) < dz_max
    heads = np.concatenate([index[:, :-1][join_u], index[:-1][join_v],
                            index[:-1, :-1][join_d], index[:-1, 1:][join_a]])
    tails = np.concatenate([index[:, 1:][join_u], index[1:][join_v],
                            index[1:, 1:][join_d], index[1:, :-1][join_a]])
    graph = coo_matrix((np.ones(len(heads), np.int8), (heads, tails)),
                       shape=(height * width, height * width)).tocsr()
    _, component = connected_components(graph, directed=False)
    labels = np.zeros(height * width, np.int64)
    flat = horizontal.ravel()
    # renumber the components that hold horizontal points as 1..n
    _, inverse = np.unique(component[flat], return_inverse=True)
    labels[flat] = inverse + 1
    return labels.reshape(height, width)


def adaptive_gates(depth, radius, noise: NoiseEstimate, config: HopeConfig
                   ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the (H, W) float32 cosine of the normal gate and the (H, W) height gate [m].

    depth: (H, W) optical z [m]; radius: (H, W) normal window radius [grid pixels]. The
    expected tilt RMS of a level surface's normal is taken as s(z) / (z pitch (2r + 1)^1.5),
    s(z) the estimated neighbour-difference RMS at depth z: the integral-image gradient is a
    difference of two window sides 2r + 1 pixels apart, averaged over 2r + 1 rows. The gates
    are theta_sigmas (dz_sigmas) times that, bounded below by theta_max (dz_max) and above by
    theta_cap (dz_cap). Noise in z^2 and a window radius in z keep them nearly constant with
    depth; they grow with the noise.
    """
    depth = np.asarray(depth, np.float32)
    spread = noise.diff_rms(depth)
    width = 2.0 * radius.astype(np.float32) + 1.0
    tilt = spread / np.maximum(depth * np.float32(max(noise.pitch, 1e-6)), np.float32(1e-6))
    tilt /= width * np.sqrt(width)
    theta = np.clip(np.float32(config.theta_sigmas) * tilt, config.theta_max,
                    max(config.theta_cap, config.theta_max))
    dz = np.clip(np.float32(config.dz_sigmas) * spread, config.dz_max,
                 max(config.dz_cap, config.dz_max))
    return np.cos(theta).astype(np.float32), dz.astype(np.float32)


def _attach(labels, z, has_normal, valid, dz_gate, steps: int):
    """
    Let valid points without a normal take a 4-neighbour's label (see attach_steps).

    Points beside a height step larger than the gate (a depth edge, a gap between two boxes)
    are not attached; the others are (no normal next to a hole or the border, or a normal
    that noise tilted past the gate): a region grows by up to steps pixels over level ground,
    and the plane-residual trim of refine_labels removes what does not fit its plane.
    """
    labels = labels.astype(np.int32, copy=True)
    free = valid & ~has_normal
    step = np.zeros(valid.shape, bool)
    for axis in (0, 1):
        a = [slice(None), slice(None)]
        b = [slice(None), slice(None)]
        a[axis], b[axis] = slice(None, -1), slice(1, None)
        both = valid[tuple(a)] & valid[tuple(b)]
        gate = np.maximum(dz_gate[tuple(a)], dz_gate[tuple(b)])
        jump = both & (np.abs(z[tuple(a)] - z[tuple(b)]) >= gate)
        step[tuple(a)] |= jump
        step[tuple(b)] |= jump
    free &= ~step
    for _ in range(steps):
        taken = np.zeros_like(labels)
        for axis, shift in ((0, 1), (0, -1), (1, 1), (1, -1)):
            other = np.roll(labels, shift, axis=axis)
            other_z = np.roll(z, shift, axis=axis)
            edge = [slice(None), slice(None)]
            edge[axis] = 0 if shift == 1 else -1
            other[tuple(edge)] = 0
            ok = free & (labels == 0) & (taken == 0) & (other > 0)
            ok &= np.abs(z - other_z) < dz_gate
            taken[ok] = other[ok]
        if not taken.any():
            break
        labels += taken
    return labels


def grow_regions(planes, normals: NormalField, config: HopeConfig | None = None,
                 noise: NoiseEstimate | None = None, depth=None, mask=None) -> HopeResult:
    """
    Segment horizontal regions.

    planes: (3, H, W) float32 world x, y, z [m]; normals: their NormalField (world frame;
    invalid normals are never horizontal); noise, depth: the frame's NoiseEstimate and (H, W)
    optical z [m] for noise-adaptive gates (None: the fixed theta_max and dz_max); mask:
    (H, W) bool valid points (attach_steps; None: every point with depth > 0).
    """
    config = config if config is not None else HopeConfig()
    planes = organized_planes(planes)
    shape = planes.shape[1:]
    if normals.valid.shape != shape:
        raise InputShapeError(f'normals are {normals.valid.shape}, points {shape}')
    z = planes[2]
    if noise is not None and depth is not None and noise.diff_per_z2 > 0:
        cos_gate, dz_gate = adaptive_gates(depth, normals.radius, noise, config)
        horizontal = normals.normals[2] >= cos_gate
        dz_u = np.maximum(dz_gate[:, 1:], dz_gate[:, :-1])
        dz_v = np.maximum(dz_gate[1:], dz_gate[:-1])
        dz_max = np.float32(float(dz_gate.max()))
    else:
        horizontal = normals.normals[2] >= np.float32(math.cos(config.theta_max))
        dz_u = dz_v = dz_max = np.float32(config.dz_max)
    horizontal &= normals.valid
    if not horizontal.any():
        return HopeResult(np.zeros(shape, np.int32), np.zeros(1, np.int64), horizontal)
    join_u = horizontal[:, :-1] & horizontal[:, 1:]
    join_u &= np.abs(z[:, 1:] - z[:, :-1]) < dz_u
    join_v = horizontal[:-1] & horizontal[1:]
    join_v &= np.abs(z[1:] - z[:-1]) < dz_v
    if config.connectivity == 4:
        labels = _components_4(horizontal, join_u, join_v)
    else:
        labels = _components_8(horizontal, z, dz_max, join_u, join_v)
    # min_points counts the points that passed the normal test, not the attached ones
    own = np.bincount(labels.ravel())
    own[0] = 0
    if noise is not None and depth is not None and noise.diff_per_z2 > 0:
        valid = (np.asarray(mask, bool) if mask is not None
                 else np.isfinite(z) & (np.asarray(depth) > 0))
        labels = _attach(labels, z, normals.valid, valid, dz_gate, config.attach_steps)
    sizes = np.bincount(labels.ravel(), minlength=len(own))
    sizes[0] = 0
    keep = own >= config.min_points
    renumber = np.zeros(len(sizes), np.int32)
    renumber[keep] = np.arange(1, int(keep.sum()) + 1, dtype=np.int32)
    labels = renumber[labels]
    return HopeResult(labels, np.concatenate([[0], sizes[keep]]).astype(np.int64), horizontal)


def bounding_window(cloud: WorldCloud) -> tuple[slice, slice]:
    """Return the (rows, cols) slices of the smallest window holding every masked pixel."""
    rows = np.flatnonzero(cloud.mask.any(axis=1))
    cols = np.flatnonzero(cloud.mask.any(axis=0))
    if len(rows) == 0:
        return slice(0, 0), slice(0, 0)
    return slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1)


# ---- placing_perception/obstacles (its numpy twins) ----


region_caps_and_noise = region_caps_and_noise_numpy
estimate_obstacles = estimate_obstacles_numpy
