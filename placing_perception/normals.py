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
(rows) at its sides; sums of those are running sums over the rows (columns), so the cost is a few
array operations per window radius in use, independent of the window's area.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_perception.errors import InputShapeError
from placing_perception.validation import (check_int, check_number, organized_depth,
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
    """

    window_radius: float = 2.5
    reference_depth: float = 1.0
    depth_dependent: bool = True
    max_radius: int = 4
    depth_change_factor: float = 0.02
    min_depth_change: float = 0.002
    edge_sigmas: float = 5.0
    fill_holes: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, 'window_radius',
                           check_number('window_radius', self.window_radius, 0.5, 64.0))
        object.__setattr__(self, 'reference_depth',
                           check_number('reference_depth', self.reference_depth, 0.0, 100.0,
                                        low_open=True))
        object.__setattr__(self, 'depth_dependent', bool(self.depth_dependent))
        object.__setattr__(self, 'max_radius', check_int('max_radius', self.max_radius, 1, 64))
        object.__setattr__(self, 'depth_change_factor',
                           check_number('depth_change_factor', self.depth_change_factor, 0.0,
                                        100.0, low_open=True))
        object.__setattr__(self, 'min_depth_change',
                           check_number('min_depth_change', self.min_depth_change, 0.0, 1.0))
        object.__setattr__(self, 'edge_sigmas',
                           check_number('edge_sigmas', self.edge_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'fill_holes', bool(self.fill_holes))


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
    inside = mask
    if config.fill_holes:
        planes, depth, mask = _fill_holes(planes, depth, mask, config, noise)
    edge = depth_edges(depth, mask, config, noise)
    radius = window_radius(depth, edge, config)
    radius *= inside
    if int(radius.max()) == 0:
        return empty
    grad_u, grad_v = _window_gradients(planes, radius)
    normals, valid = _oriented_cross(grad_u, grad_v, planes, viewpoint, radius)
    radius *= valid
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
