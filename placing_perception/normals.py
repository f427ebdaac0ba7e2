# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Normals of an organized cloud from box sums of 3-D gradients (Holzer et al. 2012).

The reference is PCL's IntegralImageNormalEstimation with AVERAGE_3D_GRADIENT and depth change
detection: per pixel, the horizontal gradients p(u+1) - p(u-1) and the vertical gradients
p(v+1) - p(v-1) are summed over a (2r+1) x (2r+1) window and the normal is the cross product of
the two sums, turned towards the camera. Differences from PCL, on purpose:

- Depth edges: neighbours whose optical depths differ by more than
  max(min_depth_change, depth_change_factor * z^2) are split (PCL: 0.04 * (z + 1)); z^2 follows
  the stereo noise, RMS(z) = z^2 * subpixel / (f * baseline). The default 0.02 / m is about
  four standard deviations of the difference of two independent neighbours for a D435 at
  1280 px width decimated by 4 (three at 848 px): rare on a flat surface, and any step it misses
  is still cut by HoPE's dz_max. PCL's threshold would be 7 cm at 0.85 m. With 0.01 / m,
  a 640 px wide image lost two thirds of a flat plane's normals to false edges.
  Both pixels of a split pair, invalid pixels, their neighbours and the image
  border are edge pixels.
- The window never holds an edge pixel: its radius is the smaller of the depth-dependent
  radius and the chessboard distance to the nearest edge pixel minus one (PCL takes a chamfer
  distance, which lets a window's corners cross an edge). A pixel with no radius >= 1 has no
  normal.
- Depth-dependent window: r(z) = window_radius * z / reference_depth rounded, in 1..max_radius
  (PCL adds z / 10 to a constant size). With noise growing as z^2 and the pixel footprint as z,
  a radius in pixels proportional to z keeps the normal noise about constant.

Because every gradient inside a window is valid, a window's sums telescope to the four columns
(rows) at its sides; sums of those grow by two pairs per radius, so one compiled sweep over the
rows costs a few operations per pixel and radius, independent of the window's area.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_perception.errors import ConfigError, InputShapeError
from placing_perception.jit import kernel
from placing_perception.validation import (check_flag, check_int, check_number, organized_depth,
                                           organized_mask, organized_planes)

__all__ = ['NormalConfig', 'NormalField', 'estimate_normals', 'depth_edges', 'window_radius',
           'estimate_noise', 'NoiseEstimate']


@dataclass(frozen=True)
class NormalConfig:
    """
    Normal estimation settings; radii are in pixels of the grid the normals run on.

    window_radius: r at reference_depth [pixels] (window (2r+1) x (2r+1));
    reference_depth: depth at which the radius is window_radius [m];
    depth_dependent: scale the radius with depth (else window_radius everywhere);
    max_radius: largest radius [pixels];
    depth_change_factor: depth edge where |dz| > depth_change_factor * z^2 [1/m];
    min_depth_change: lower bound of that threshold [m] (a D435 depth unit is 1 mm);
    edge_sigmas: with a NoiseEstimate, the edge threshold is at least this many times the
    estimated RMS of a neighbour difference at the pixel's depth [1] (0: fixed threshold);
    fill_holes: a pixel without depth whose 3 x 3 neighbourhood holds at least 5 valid pixels
    within one edge threshold of their mean depth is filled with their mean for the windows
    only (it gets no normal itself): isolated dropouts then no longer cut a (2r + 1)^2 hole
    into a surface's normals.
    With a NoiseEstimate, a valid pixel that got no window normal (a neighbour without depth
    or beyond a step) gets the normal of a plane fitted to its near pixels: the valid pixels
    of its (2R + 1)^2 window, R = max(wanted radius, sparse_radius) [pixels], within the edge
    threshold of its depth (the others count as missing, not as an edge). It needs at least
    sparse_min_points of them [points] (0: off; else >= 4), spread across the viewing ray in
    every direction by at least sparse_spread [1] of the variance of a full window's pixels
    (R (R + 1) / 3 grid spacings^2: a strip narrower than a window, a corridor of floor
    between two objects, gets no normal, as without this), and a residual RMS along the ray
    (n - 3 degrees of freedom) of at most sparse_fit_sigmas point-noise RMS [1] (the
    neighbour-difference RMS / sqrt 2): pixels of two heights or of a fold fit no plane. Such
    a normal has radius R (HoPE's normal gate of the window its pixels span). A lace of points
    (a film that passes most rays, seen through to what is below) then has normals, and a
    box's edge still gets none that mixes two heights. Off by default: on the dev split it
    adds must-not regions (see the README's perception accuracy).
    """

    window_radius: float = 2.5
    reference_depth: float = 1.0
    depth_dependent: bool = True
    max_radius: int = 4
    depth_change_factor: float = 0.02
    min_depth_change: float = 0.002
    edge_sigmas: float = 5.0
    fill_holes: bool = True
    sparse_min_points: int = 0
    sparse_radius: int = 2
    sparse_spread: float = 0.75
    sparse_fit_sigmas: float = 3.0

    def __post_init__(self) -> None:
        object.__setattr__(self, 'window_radius',
                           check_number('window_radius', self.window_radius, 0.5, 64.0))
        object.__setattr__(self, 'reference_depth',
                           check_number('reference_depth', self.reference_depth, 0.0, 100.0,
                                        low_open=True))
        object.__setattr__(self, 'depth_dependent',
                           check_flag('depth_dependent', self.depth_dependent))
        object.__setattr__(self, 'max_radius', check_int('max_radius', self.max_radius, 1, 64))
        object.__setattr__(self, 'depth_change_factor',
                           check_number('depth_change_factor', self.depth_change_factor, 0.0,
                                        100.0, low_open=True))
        object.__setattr__(self, 'min_depth_change',
                           check_number('min_depth_change', self.min_depth_change, 0.0, 1.0))
        object.__setattr__(self, 'edge_sigmas',
                           check_number('edge_sigmas', self.edge_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'fill_holes', check_flag('fill_holes', self.fill_holes))
        object.__setattr__(self, 'sparse_min_points',
                           check_int('sparse_min_points', self.sparse_min_points, 0, 1000))
        if 0 < self.sparse_min_points < 4:
            raise ConfigError('sparse_min_points must be 0 (off) or at least 4, got '
                              f'{self.sparse_min_points!r}')
        object.__setattr__(self, 'sparse_radius',
                           check_int('sparse_radius', self.sparse_radius, 1, 64))
        object.__setattr__(self, 'sparse_spread',
                           check_number('sparse_spread', self.sparse_spread, 0.0, 1.0))
        object.__setattr__(self, 'sparse_fit_sigmas',
                           check_number('sparse_fit_sigmas', self.sparse_fit_sigmas, 0.0, 100.0,
                                        low_open=True))


@dataclass(frozen=True)
class NoiseEstimate:
    """
    The depth noise of one frame, measured on the frame itself.

    diff_per_z2: RMS of the world-height difference of two grid neighbours on a level
    surface, per squared optical depth [1/m] (stereo noise grows as z^2); pairs: how many
    neighbour pairs it was measured on; pitch: median distance of grid neighbours per optical
    depth [1] (the grid's angular spacing, decimation / f_px for a pinhole camera).
    sigma(z) = diff_per_z2 * z^2 [m].
    """

    diff_per_z2: float
    pairs: int
    pitch: float = 0.0

    def diff_rms(self, depth):
        """Return the RMS neighbour height difference [m] at optical depth [m] (any shape)."""
        depth = np.asarray(depth, np.float32)
        return np.float32(self.diff_per_z2) * depth * depth


# the mean of x^2 over |x| below the 80th percentile of |x|, for a normal x: 0.437 sigma^2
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
    planes = np.ascontiguousarray(planes, np.float32)
    depth = np.ascontiguousarray(depth, np.float32)
    mask = np.ascontiguousarray(mask, bool)
    values, pitch = _neighbour_ratios(planes, depth, mask)
    if len(values) < 50:
        return NoiseEstimate(0.0, int(len(values)), 0.0)
    k = int(_TRIMMED_SHARE * (len(values) - 1))
    kept = np.partition(values, k)[:k + 1].astype(np.float64)
    # |dx| + |dy| of a step in a random direction is 4 / pi of its length on average
    pitch = float(_median(pitch)) * np.pi / 4 if len(pitch) else 0.0
    return NoiseEstimate(float(np.sqrt(np.mean(kept * kept) / _TRIMMED_VARIANCE)),
                         int(len(values)), pitch)


def _median(values: np.ndarray) -> np.float32:
    """np.median of a non-empty float32 array without NaN, by one partition."""
    half = len(values) // 2
    if len(values) % 2:
        return np.partition(values, half)[half]
    part = np.partition(values, (half - 1, half))
    return (part[half - 1] + part[half]) / np.float32(2)


@dataclass(frozen=True, eq=False)
class NormalField:
    """
    Normals on the grid.

    normals: (3, H, W) float32 planes of unit normals, turned towards the viewpoint (0 where
    invalid); valid: (H, W) bool; radius: (H, W) uint8 window radius used (0 where invalid).
    """

    normals: np.ndarray
    valid: np.ndarray
    radius: np.ndarray


def _edge_factor(config: NormalConfig, noise: NoiseEstimate | None) -> float:
    """Return the depth-edge threshold per squared depth [1/m]."""
    factor = config.depth_change_factor
    if noise is not None:
        factor = max(factor, config.edge_sigmas * noise.diff_per_z2)
    return factor


def depth_edges(depth: np.ndarray, valid: np.ndarray, config: NormalConfig,
                noise: NoiseEstimate | None = None) -> np.ndarray:
    """Return the (H, W) bool map of edge pixels (see the module docstring)."""
    depth = np.ascontiguousarray(depth, np.float32)
    edge = np.empty(depth.shape, bool)
    _depth_edges(depth, np.ascontiguousarray(valid, bool),
                 np.float32(_edge_factor(config, noise)), np.float32(config.min_depth_change),
                 edge)
    return edge


def window_radius(depth: np.ndarray, edge: np.ndarray, config: NormalConfig) -> np.ndarray:
    """Return the (H, W) uint8 window radius per pixel; 0 where no window fits."""
    depth = np.ascontiguousarray(depth, np.float32)
    size = int(np.clip(round(config.window_radius), 1, config.max_radius))
    scale = np.float32(config.window_radius / config.reference_depth)
    radius = np.empty(depth.shape, np.uint8)
    _fitting_radius(np.ascontiguousarray(edge, bool), depth, config.depth_dependent, scale, size,
                    config.max_radius, radius)
    return radius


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
    factor = _edge_factor(config, noise)
    if config.fill_holes:
        filled_planes, filled_depth, filled_mask = planes.copy(), depth.copy(), mask.copy()
        _fill_holes(planes, depth, mask, np.float32(factor), np.float32(config.min_depth_change),
                    filled_planes, filled_depth, filled_mask)
    else:
        filled_planes, filled_depth, filled_mask = planes, depth, mask
    edge = np.empty(shape, bool)
    _depth_edges(filled_depth, filled_mask, np.float32(factor),
                 np.float32(config.min_depth_change), edge)
    radius = window_radius(filled_depth, edge, config)
    radius *= mask
    sparse = config.sparse_min_points > 0 and noise is not None and noise.diff_per_z2 > 0
    if int(radius.max()) == 0 and not sparse:
        return empty
    normals = np.empty((3,) + shape, np.float32)
    valid = np.empty(shape, bool)
    _window_normals(filled_planes, radius, viewpoint, normals, valid)
    radius *= valid
    if sparse:
        _sparse_normals(planes, depth, mask, np.float32(factor),
                        np.float32(config.min_depth_change),
                        np.float32(config.window_radius / config.reference_depth),
                        config.depth_dependent,
                        int(np.clip(round(config.window_radius), 1, config.max_radius)),
                        config.sparse_radius, config.max_radius,
                        config.sparse_min_points, np.float32(config.sparse_spread),
                        np.float32(config.sparse_fit_sigmas),
                        np.float32(noise.diff_per_z2), np.float32(noise.pitch), viewpoint,
                        normals, valid, radius)
    return NormalField(normals, valid, radius)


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


@kernel
def _neighbour_ratios(planes, depth, mask):
    """
    Return |dz| / z^2 of the valid 4-neighbour pairs on every other row, and the pitches.

    Vertical pairs first, then horizontal ones, each in row-major order; pitches: (|dx| +
    |dy|) / z of the horizontal pairs (float32, like the rest).
    """
    height, width = mask.shape
    rows = (height + 1) // 2
    values = np.empty(2 * rows * width, np.float32)
    pitches = np.empty(rows * width, np.float32)
    count = 0
    for k in range(rows - 1):
        for j in range(width):
            a, b = 2 * k, 2 * k + 2
            if mask[a, j] and mask[b, j]:
                safe = max((depth[a, j] + depth[b, j]) * np.float32(0.5), np.float32(1e-3))
                values[count] = abs(planes[2, a, j] - planes[2, b, j]) / (safe * safe)
                count += 1
    steps = 0
    for k in range(rows):
        i = 2 * k
        for j in range(width - 1):
            if mask[i, j] and mask[i, j + 1]:
                safe = max((depth[i, j] + depth[i, j + 1]) * np.float32(0.5), np.float32(1e-3))
                values[count] = abs(planes[2, i, j] - planes[2, i, j + 1]) / (safe * safe)
                count += 1
                step = (abs(planes[0, i, j] - planes[0, i, j + 1])
                        + abs(planes[1, i, j] - planes[1, i, j + 1]))
                pitches[steps] = step / safe
                steps += 1
    return values[:count], pitches[:steps]


@kernel
def _sum8(values):
    """Sum 8 float32 values in numpy's order for 8 contiguous values (pairwise)."""
    return (((values[0] + values[1]) + (values[2] + values[3]))
            + ((values[4] + values[5]) + (values[6] + values[7])))


@kernel
def _fill_holes(planes, depth, mask, factor, min_change, out_planes, out_depth, out_mask):
    """
    Fill isolated dropouts into out_* copies (see NormalConfig.fill_holes).

    A pixel without depth, not on the border, with at least 5 valid 8-neighbours whose depths
    span at most the edge threshold at their mean depth gets their mean point and depth.
    """
    height, width = mask.shape
    near = np.zeros(8, np.float32)
    for i in range(1, height - 1):
        for j in range(1, width - 1):
            if mask[i, j]:
                continue
            count = 0
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    if (di != 0 or dj != 0) and mask[i + di, j + dj]:
                        count += 1
            if count < 5:
                continue
            high, low = np.float32(-np.inf), np.float32(np.inf)
            n = 0
            for di in range(-1, 2):
                for dj in range(-1, 2):
                    if di == 0 and dj == 0:
                        continue
                    ok = mask[i + di, j + dj]
                    value = depth[i + di, j + dj]
                    near[n] = value if ok else np.float32(0)
                    if ok:
                        high, low = max(high, value), min(low, value)
                    n += 1
            mean_depth = np.float64(_sum8(near)) / count
            threshold = max(np.float64(factor) * mean_depth * mean_depth, np.float64(min_change))
            if np.float64(high - low) > threshold:
                continue
            for c in range(3):
                n = 0
                for di in range(-1, 2):
                    for dj in range(-1, 2):
                        if di == 0 and dj == 0:
                            continue
                        ok = mask[i + di, j + dj]
                        near[n] = planes[c, i + di, j + dj] if ok else np.float32(0)
                        n += 1
                out_planes[c, i, j] = np.float64(_sum8(near)) / count
            out_depth[i, j] = mean_depth
            out_mask[i, j] = True


@kernel
def _depth_edges(depth, valid, factor, min_change, edge):
    """Write the (H, W) edge map: invalid pixels, their 4-neighbours, depth jumps, border."""
    height, width = depth.shape
    for i in range(height):
        for j in range(width):
            edge[i, j] = not valid[i, j]
    for i in range(height):
        for j in range(width):
            threshold = max(depth[i, j] * depth[i, j] * factor, min_change)
            if j + 1 < width:
                if (not valid[i, j + 1] or not valid[i, j]
                        or abs(depth[i, j + 1] - depth[i, j]) > threshold):
                    edge[i, j] = edge[i, j + 1] = True
            if i + 1 < height:
                if (not valid[i + 1, j] or not valid[i, j]
                        or abs(depth[i + 1, j] - depth[i, j]) > threshold):
                    edge[i, j] = edge[i + 1, j] = True
    for j in range(width):
        edge[0, j] = edge[height - 1, j] = True
    for i in range(height):
        edge[i, 0] = edge[i, width - 1] = True


@kernel
def _wanted_radius(depth, depth_dependent, scale, size, max_radius):
    """Return a window's wanted radius [pixels]: rint(depth * scale) in 1..max_radius, or size."""
    if not depth_dependent:
        return size
    return int(min(max(np.rint(depth * scale), np.float32(1)), np.float32(max_radius)))


@kernel
def _fitting_radius(edge, depth, depth_dependent, scale, size, max_radius, radius):
    """
    Write min(wanted, chessboard distance to the nearest edge pixel - 1) per pixel (uint8).

    wanted: rint(depth * scale) within 1..max_radius when depth_dependent, else size.
    Horizontal distances to the nearest edge in each row first (capped), then the minimum
    over the rows within reach of max(row offset, horizontal distance).
    """
    height, width = edge.shape
    wanted = np.empty((height, width), np.int32)
    reach = 1
    for i in range(height):
        for j in range(width):
            want = _wanted_radius(depth[i, j], depth_dependent, scale, size, max_radius)
            wanted[i, j] = want
            reach = max(reach, want + 1)
    across = np.empty((height, width), np.int32)
    for i in range(height):
        last = -reach - 1
        for j in range(width):
            if edge[i, j]:
                last = j
            across[i, j] = min(j - last, reach)
        last = width + reach + 1
        for j in range(width - 1, -1, -1):
            if edge[i, j]:
                last = j
            across[i, j] = min(across[i, j], last - j)
    for i in range(height):
        for j in range(width):
            if edge[i, j]:
                radius[i, j] = 0
                continue
            distance = min(reach, wanted[i, j] + 1, across[i, j])
            offset = 1
            while offset < distance:
                if i - offset < 0 or i + offset >= height:
                    distance = offset
                    break
                nearest = min(across[i - offset, j], across[i + offset, j])
                if nearest <= offset:
                    distance = offset
                    break
                distance = min(distance, nearest)
                offset += 1
            radius[i, j] = max(distance - 1, 0)


@kernel
def _window_normals(planes, radius, viewpoint, normals, valid):
    """
    Write unit normals (3, H, W), turned towards viewpoint, and their (H, W) mask.

    A pixel of radius k: the horizontal (vertical) gradients summed over its window telescope
    to the pair of columns (rows) right of it minus the pair left of it, summed over 2k + 1
    rows (columns) of the zero-padded grid. Those band sums grow by two pairs per k, in this
    order: the pair of the pixel's row (column), then the pairs k rows (columns) before and
    after it. One sweep over the rows: the horizontal bands of the row for every k, and a ring
    of the vertical bands of the 2 (k_max + 1) pair rows around it.
    """
    height, width = radius.shape
    top = 0
    for i in range(height):
        for j in range(width):
            top = max(top, int(radius[i, j]))
            for c in range(3):
                normals[c, i, j] = 0
            valid[i, j] = False
    if top == 0:
        return
    pad = top + 1
    grad_u = np.zeros((3, width), np.float32)
    grad_v = np.zeros((3, width), np.float32)
    padded = np.zeros((3, height + 2 * pad, width + 2 * pad), np.float32)
    for c in range(3):
        for i in range(height):
            for j in range(width):
                padded[c, pad + i, pad + j] = planes[c, i, j]
    columns = width + 2 * pad - 1
    band_u = np.empty((3, top + 1, columns), np.float32)
    slots = 2 * pad
    band_v = np.empty((slots, 3, top + 1, width), np.float32)
    pairs = np.empty(width + 2 * pad, np.float32)
    filled = -1
    for i in range(height):
        row_top = 0
        for j in range(width):
            row_top = max(row_top, int(radius[i, j]))
        if row_top == 0:
            continue
        r = pad + i
        for c in range(3):
            _grow_band(band_u[c], padded[c], r, 0, 0, 1, row_top, pairs)
        for row in range(max(filled + 1, r - pad), r + top + 1):
            for c in range(3):
                _grow_band(band_v[row % slots, c], padded[c], row, pad, 1, 0, top, pairs)
            filled = row
        for k in range(1, row_top + 1):
            _row_gradients(band_u[:, k], band_v[(r + k) % slots, :, k],
                           band_v[(r - k - 1) % slots, :, k], pad + k, pad - k - 1, k, radius[i],
                           grad_u, grad_v)
        _oriented_cross(grad_u, grad_v, planes, radius, viewpoint, normals, valid, i)


@kernel
def _row_gradients(band_u, after, before, right, left, k, radius, grad_u, grad_v):
    """
    Write the window gradients of one row's pixels of radius k.

    band_u: (3, columns) horizontal bands of the row; after, before: (3, W) vertical bands of
    the pair rows k after and k + 1 before it; right, left: offsets of the horizontal bands'
    columns; radius: (W,); grad_u, grad_v: (3, W).
    """
    for j in range(radius.shape[0]):
        if radius[j] == k:
            for c in range(3):
                grad_u[c, j] = band_u[c, right + j] - band_u[c, left + j]
                grad_v[c, j] = after[c, j] - before[c, j]


@kernel
def _grow_band(bands, plane, row, first, down, right, top, pairs):
    """
    Write bands[k] = the pair sums of row of plane grown by k pairs on both sides, k <= top.

    A pair: plane[row, first + m] + plane[row + down, first + m + right] for every m of the
    band (bands[k] has bands.shape[1] columns); bands[k] = (bands[k - 1] + the pair k before)
    + the pair k after, along the other axis than the pair's (rows for horizontal pairs).
    pairs: scratch of at least plane.shape[1] values (vertical pairs of the row).
    """
    count = bands.shape[1]
    this, below = plane[row], plane[row + down]
    out = bands[0]
    for m in range(count):
        out[m] = this[first + m] + below[first + m + right]
    if down == 0:
        for k in range(1, top + 1):
            last, out = bands[k - 1], bands[k]
            early, late = plane[row - k], plane[row + k]
            for m in range(count):
                out[m] = ((last[m] + (early[m] + early[m + 1]))
                          + (late[m] + late[m + 1]))
        return
    for m in range(plane.shape[1]):
        pairs[m] = this[m] + below[m]
    for k in range(1, top + 1):
        last, out = bands[k - 1], bands[k]
        for m in range(count):
            out[m] = (last[m] + pairs[first + m - k]) + pairs[first + m + k]


@kernel
def _oriented_cross(grad_u, grad_v, planes, radius, viewpoint, normals, valid, i):
    """
    Write row i's unit normals v x u of the pixels with a window, turned towards viewpoint.

    grad_u, grad_v: (3, W) the row's window gradients (those of radius 0 pixels unused).
    """
    for j in range(radius.shape[1]):
        if radius[i, j] == 0:
            continue
        ux, uy, uz = grad_u[0, j], grad_u[1, j], grad_u[2, j]
        vx, vy, vz = grad_v[0, j], grad_v[1, j], grad_v[2, j]
        nx = vy * uz - vz * uy
        ny = vz * ux - vx * uz
        nz = vx * uy - vy * ux
        toward = ((viewpoint[0] - planes[0, i, j]) * nx
                  + (viewpoint[1] - planes[1, i, j]) * ny
                  + (viewpoint[2] - planes[2, i, j]) * nz)
        length = np.sqrt(nx * nx + ny * ny + nz * nz)
        if length > 0:
            scale = np.float32(1) / length
            if toward < 0:
                scale = -scale
            normals[0, i, j] = nx * scale
            normals[1, i, j] = ny * scale
            normals[2, i, j] = nz * scale
            valid[i, j] = True


@kernel
def _sparse_normals(planes, depth, mask, factor, min_change, scale, depth_dependent, size,
                    least, max_radius, min_points, spread, fit_sigmas, diff_per_z2, pitch,
                    viewpoint, normals, valid, radius):
    """
    Give valid pixels without a window normal the normal of a plane fit to their near pixels.

    See NormalConfig.sparse_min_points. Near: the valid pixels of the pixel's (2R + 1)^2
    window, R = max(wanted radius, least), whose optical depth is within the edge threshold
    of its own. In the frame of the pixel's viewing ray (e1, e2 across it, d along it) the
    offset along the ray is fitted as w = a u + b v + c by least squares, from the scatter
    matrix of the near pixels' offsets from the pixel (one pass of sums); the normal is
    d - a e1 - b e2, turned towards the viewpoint, and the pixel gets radius R. A pixel is
    skipped unless it has min_points near pixels, their smaller variance across the ray is at
    least spread times a full window's and the fit's residual passes fit_sigmas.
    """
    height, width = mask.shape
    for i in range(height):
        for j in range(width):
            if not mask[i, j] or valid[i, j]:
                continue
            centre = depth[i, j]
            want = max(_wanted_radius(centre, depth_dependent, scale, size, max_radius), least)
            threshold = max(centre * centre * factor, min_change)
            px, py, pz = planes[0, i, j], planes[1, i, j], planes[2, i, j]
            dx = np.float64(px) - viewpoint[0]
            dy = np.float64(py) - viewpoint[1]
            dz = np.float64(pz) - viewpoint[2]
            length = np.sqrt(dx * dx + dy * dy + dz * dz)
            if length == 0:
                continue
            dx, dy, dz = dx / length, dy / length, dz / length
            # e1: across the ray, from the coordinate axis least along it; e2 = d x e1
            if abs(dx) <= abs(dy) and abs(dx) <= abs(dz):
                ex, ey, ez = np.float64(0), dz, -dy
            elif abs(dy) <= abs(dz):
                ex, ey, ez = -dz, np.float64(0), dx
            else:
                ex, ey, ez = dy, -dx, np.float64(0)
            norm = np.sqrt(ex * ex + ey * ey + ez * ez)
            ex, ey, ez = ex / norm, ey / norm, ez / norm
            fx, fy, fz = dy * ez - dz * ey, dz * ex - dx * ez, dx * ey - dy * ex
            count = 0
            sx = sy = sz = sxx = sxy = sxz = syy = syz = szz = np.float64(0)
            for a in range(max(i - want, 0), min(i + want + 1, height)):
                for b in range(max(j - want, 0), min(j + want + 1, width)):
                    if not mask[a, b] or abs(depth[a, b] - centre) > threshold:
                        continue
                    qx = np.float64(planes[0, a, b] - px)
                    qy = np.float64(planes[1, a, b] - py)
                    qz = np.float64(planes[2, a, b] - pz)
                    count += 1
                    sx += qx
                    sy += qy
                    sz += qz
                    sxx += qx * qx
                    sxy += qx * qy
                    sxz += qx * qz
                    syy += qy * qy
                    syz += qy * qz
                    szz += qz * qz
            if count < min_points:
                continue
            mx, my, mz = sx / count, sy / count, sz / count
            cxx, cxy, cxz = sxx - sx * mx, sxy - sx * my, sxz - sx * mz
            cyy, cyz, czz = syy - sy * my, syz - sy * mz, szz - sz * mz
            # the scatter matrix C in the ray's frame: e^T C e, e^T C f, ...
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
            spacing = np.float64(pitch) * centre
            half = (suu + svv) / 2
            det = suu * svv - suv * suv
            smaller = half - np.sqrt(max(half * half - det, 0.0))
            full = np.float64(want * (want + 1)) / 3
            if smaller < count * np.float64(spread) * full * spacing * spacing or det <= 0:
                continue
            slope_u = (svv * suw - suv * svw) / det
            slope_v = (suu * svw - suv * suw) / det
            residual = sww - slope_u * suw - slope_v * svw
            sigma = np.float64(fit_sigmas) * diff_per_z2 * centre * centre
            if 2 * residual > (count - 3) * sigma * sigma:
                continue
            nx = dx - slope_u * ex - slope_v * fx
            ny = dy - slope_u * ey - slope_v * fy
            nz = dz - slope_u * ez - slope_v * fz
            # d points away from the camera, so the normal turned towards it is -n
            scale_n = -1.0 / np.sqrt(nx * nx + ny * ny + nz * nz)
            normals[0, i, j] = nx * scale_n
            normals[1, i, j] = ny * scale_n
            normals[2, i, j] = nz * scale_n
            valid[i, j] = True
            radius[i, j] = want
