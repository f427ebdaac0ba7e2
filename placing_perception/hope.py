# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
HoPE region growing on the organized grid (Dong et al. 2018; thesis Alg. 6).

A point is horizontal when its normal is within theta_max of +z (world). Horizontal points are
joined across grid neighbours (4 or 8) whose heights differ by less than dz_max; since every
accepted point becomes a seed, a region is a connected component of that graph, found here in
one pass (scipy.ndimage.label on a grid with a node per pixel and one per edge for 4-neighbours,
scipy.sparse.csgraph for 8) instead of a breadth-first search. Regions with fewer than
min_points points are dropped.

Choice of dz_max = 5 mm (HoPE's launch file: 20 mm on a 1 cm voxel grid; 2-4 mm elsewhere):
neighbours on the decimated grid are about 5 mm apart at 0.85 m (1280 px, d = 4); the depth
noise there is 1.7 mm RMS (D435 model), so two independent neighbours differ by 2.4 mm RMS and a
5 mm gate cuts ~4 % of the edges of a flat surface, far below the 50 % at which a square lattice
falls apart (bond percolation), while the temporal filter and the spatial correlation of the
noise cut fewer. Steps of more than the depth-change threshold of the normals (14 mm at
0.85 m) are already split, because pixels at a depth edge have no normal; dz_max separates
smaller steps (6 mm and more) and stops regions from creeping over slopes steeper than 45
degrees between neighbours. At 1.5 m the noise is 3x larger and a 5 mm gate fragments
surfaces: raise it there, as for 848 px or narrower images (larger noise, wider spacing).
Choice of min_points = 20 (HoPE: 3): a 3-point cluster gives no usable plane fit; 20 points
are 5 cm^2 at 0.85 m, below any face the planner could use, and the post-filter's area limit
decides the rest.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from placing_perception.errors import ConfigError, InputShapeError
from placing_perception.normals import NoiseEstimate, NormalField
from placing_perception.validation import check_int, check_number, organized_planes
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ['HopeConfig', 'HopeResult', 'grow_regions', 'adaptive_gates']

_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], bool)


@dataclass(frozen=True)
class HopeConfig:
    """
    HoPE settings.

    theta_max: largest normal tilt from +z [rad] (0.28: the 99th percentile of one raw
    frame's normal tilt on a flat floor at the cell's 0.85 m with this sensor model, from
    placing_eval.perception.figures --calibration; 0.47 at 1.5 m: recalibrate for a deeper cell;
    the thesis's 0.531 is the same percentile for its set-up); dz_max: largest height difference
    between joined neighbours [m] (see the module docstring); connectivity: 4 or 8 grid
    neighbours; min_points: smallest region [points].
    With the frame's NoiseEstimate (noise-adaptive gates, see adaptive_gates): theta_max and
    dz_max are lower bounds; theta_sigmas: the normal gate is at least this many times the
    expected normal-tilt RMS at the point's depth and window [1]; theta_cap: the normal gate
    never exceeds this [rad]; dz_sigmas: the height gate is at least this many times the
    expected RMS of a neighbour difference at the pair's depth [1]; dz_cap: never above this [m];
    noise_adaptive: measure each frame's noise (normals.estimate_noise) and use the adaptive
    gates here, in the normals' edge test and in the region tests (False: the fixed thesis
    gates everywhere); attach_steps: with the adaptive gates, valid points outside every region
    and not beside a height step join a 4-neighbour's region when their heights differ by less
    than the height gate (points without a normal next to a hole, points whose normal noise
    tilted past the gate), repeated this many times [grid pixels] (0: never).
    """

    theta_max: float = 0.28
    dz_max: float = 0.005
    connectivity: int = 4
    min_points: int = 20
    theta_sigmas: float = 4.0
    theta_cap: float = 0.75
    dz_sigmas: float = 3.5
    dz_cap: float = 0.03
    noise_adaptive: bool = True
    attach_steps: int = 2

    def __post_init__(self) -> None:
        object.__setattr__(self, 'theta_max',
                           check_number('theta_max', self.theta_max, 0.0, math.pi / 2))
        object.__setattr__(self, 'dz_max',
                           check_number('dz_max', self.dz_max, 0.0, 1.0, low_open=True))
        object.__setattr__(self, 'min_points', check_int('min_points', self.min_points, 1))
        for name in ('theta_sigmas', 'dz_sigmas'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 100.0))
        object.__setattr__(self, 'theta_cap',
                           check_number('theta_cap', self.theta_cap, 0.0, math.pi / 2))
        object.__setattr__(self, 'dz_cap', check_number('dz_cap', self.dz_cap, 0.0, 1.0))
        object.__setattr__(self, 'noise_adaptive', bool(self.noise_adaptive))
        object.__setattr__(self, 'attach_steps', check_int('attach_steps', self.attach_steps,
                                                           0, 16))
        if self.connectivity not in (4, 8):
            raise ConfigError(f'connectivity must be 4 or 8, got {self.connectivity!r}')


@dataclass(frozen=True, eq=False)
class HopeResult:
    """
    HoPE's regions on the grid.

    labels: (H, W) int32, 0 = no region, else 1..count; sizes: (count + 1,) points per label
    (sizes[0] = 0); horizontal: (H, W) bool, points that passed the normal test.
    """

    labels: np.ndarray
    sizes: np.ndarray
    horizontal: np.ndarray

    @property
    def count(self) -> int:
        """Return the number of regions."""
        return len(self.sizes) - 1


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
