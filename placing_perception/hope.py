# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
HoPE region growing on the organized grid (Dong et al. 2018; thesis Alg. 6).

A point is horizontal when its normal is within theta_max of +z (world). Horizontal points are
joined across grid neighbours (4 or 8) whose heights differ by less than dz_max; since every
accepted point becomes a seed, a region is a connected component of that graph, found here in
one pass of a compiled union-find over the grid (numbered in raster order of each region's
first point, as scipy.ndimage.label numbers them) instead of a breadth-first search. Regions
with fewer than min_points points are dropped.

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
from placing_perception.jit import kernel
from placing_perception.normals import NoiseEstimate, NormalField
from placing_perception.validation import check_flag, check_int, check_number, organized_planes

__all__ = ['HopeConfig', 'HopeResult', 'grow_regions', 'adaptive_gates']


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
        object.__setattr__(self, 'noise_adaptive',
                           check_flag('noise_adaptive', self.noise_adaptive))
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
    depth = np.ascontiguousarray(depth, np.float32)
    theta = np.empty(depth.shape, np.float32)
    dz = np.empty(depth.shape, np.float32)
    _gate_angles(depth, np.ascontiguousarray(radius, np.uint8), np.float32(noise.diff_per_z2),
                 np.float32(max(noise.pitch, 1e-6)), np.float32(config.theta_sigmas),
                 np.float32(config.theta_max), np.float32(max(config.theta_cap, config.theta_max)),
                 np.float32(config.dz_sigmas), np.float32(config.dz_max),
                 np.float32(max(config.dz_cap, config.dz_max)), theta, dz)
    # numpy's float32 cosine, not libm's: the gates stay those of the numpy implementation
    return np.cos(theta), dz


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
    z = np.ascontiguousarray(planes[2])
    adaptive = noise is not None and depth is not None and noise.diff_per_z2 > 0
    if adaptive:
        cos_gate, dz_gate = adaptive_gates(depth, normals.radius, noise, config)
        horizontal = normals.normals[2] >= cos_gate
        dz_max = np.float32(float(dz_gate.max()))
    else:
        horizontal = normals.normals[2] >= np.float32(math.cos(config.theta_max))
        dz_gate = np.full(shape, np.float32(config.dz_max))
        dz_max = np.float32(config.dz_max)
    horizontal &= normals.valid
    if not horizontal.any():
        return HopeResult(np.zeros(shape, np.int32), np.zeros(1, np.int64), horizontal)
    labels = np.empty(shape, np.int32)
    own = _label_components(horizontal, z, dz_gate, dz_max, config.connectivity == 8, labels)
    # min_points counts the points that passed the normal test, not the attached ones
    if adaptive:
        valid = (np.asarray(mask, bool) if mask is not None
                 else np.isfinite(z) & (np.asarray(depth) > 0))
        _attach(labels, z, np.ascontiguousarray(normals.valid), np.ascontiguousarray(valid),
                dz_gate, config.attach_steps)
    sizes = _keep_large(labels, own, config.min_points)
    return HopeResult(labels, sizes, horizontal)


@kernel
def _gate_angles(depth, radius, diff_per_z2, pitch, theta_sigmas, theta_low, theta_high,
                 dz_sigmas, dz_low, dz_high, theta, dz):
    """Write the (H, W) normal gate angle [rad] and height gate [m] (see adaptive_gates)."""
    height, width = depth.shape
    for i in range(height):
        for j in range(width):
            z = depth[i, j]
            spread = diff_per_z2 * z * z
            window = np.float32(2) * np.float32(radius[i, j]) + np.float32(1)
            tilt = spread / max(z * pitch, np.float32(1e-6))
            tilt /= window * np.sqrt(window)
            theta[i, j] = min(max(theta_sigmas * tilt, theta_low), theta_high)
            dz[i, j] = min(max(dz_sigmas * spread, dz_low), dz_high)


@kernel
def _root(parent, node):
    """Return node's root in the union-find forest, halving the path on the way."""
    while parent[node] != node:
        parent[node] = parent[parent[node]]
        node = parent[node]
    return node


@kernel
def _join(parent, a, b):
    """Merge the trees of a and b (the smaller root index becomes the root)."""
    a, b = _root(parent, a), _root(parent, b)
    if a < b:
        parent[b] = a
    elif b < a:
        parent[a] = b


@kernel
def _label_components(horizontal, z, dz_gate, dz_max, diagonal, labels):
    """
    Label the connected horizontal points 1..n in raster order of their first point.

    Grid neighbours join when both are horizontal and their heights differ by less than the
    larger of their height gates (diagonal neighbours, when diagonal: less than dz_max).
    Write (H, W) int32 labels (0 = not horizontal); return the (n + 1,) points per label.
    """
    height, width = horizontal.shape
    parent = np.arange(height * width)
    for i in range(height):
        for j in range(width):
            if not horizontal[i, j]:
                continue
            node = i * width + j
            if j + 1 < width and horizontal[i, j + 1]:
                if abs(z[i, j + 1] - z[i, j]) < max(dz_gate[i, j + 1], dz_gate[i, j]):
                    _join(parent, node, node + 1)
            if i + 1 < height and horizontal[i + 1, j]:
                if abs(z[i + 1, j] - z[i, j]) < max(dz_gate[i + 1, j], dz_gate[i, j]):
                    _join(parent, node, node + width)
            if diagonal and i + 1 < height:
                if j + 1 < width and horizontal[i + 1, j + 1]:
                    if abs(z[i + 1, j + 1] - z[i, j]) < dz_max:
                        _join(parent, node, node + width + 1)
                if j > 0 and horizontal[i + 1, j - 1]:
                    if abs(z[i + 1, j - 1] - z[i, j]) < dz_max:
                        _join(parent, node, node + width - 1)
    return _number_roots(parent, horizontal, labels)


@kernel
def _number_roots(parent, points, labels):
    """
    Label the union-find trees of the points 1..n in raster order of their first point.

    Write (H, W) int32 labels (0 = not a point); return the (n + 1,) points per label.
    """
    height, width = points.shape
    label_of = np.zeros(height * width, np.int32)
    sizes = np.zeros(height * width + 1, np.int64)
    count = 0
    for i in range(height):
        for j in range(width):
            labels[i, j] = 0
            if not points[i, j]:
                continue
            root = _root(parent, i * width + j)
            if label_of[root] == 0:
                count += 1
                label_of[root] = count
            labels[i, j] = label_of[root]
            sizes[label_of[root]] += 1
    return sizes[:count + 1].copy()


@kernel
def _join_components(points, join_u, join_v, labels):
    """_components_4's kernel: join_u (H, W - 1), join_v (H - 1, W) link grid neighbours."""
    height, width = points.shape
    parent = np.arange(height * width)
    for i in range(height):
        for j in range(width):
            if j + 1 < width and join_u[i, j]:
                _join(parent, i * width + j, i * width + j + 1)
            if i + 1 < height and join_v[i, j]:
                _join(parent, i * width + j, (i + 1) * width + j)
    return _number_roots(parent, points, labels)


def _components_4(points: np.ndarray, join_u: np.ndarray, join_v: np.ndarray) -> np.ndarray:
    """
    Label the 4-connected components of points linked by join_u and join_v.

    points: (H, W) bool; join_u: (H, W - 1) bool, (i, j) linked to (i, j + 1); join_v:
    (H - 1, W) bool, (i, j) linked to (i + 1, j) (links only between points). Return (H, W)
    int32 labels 1..n in raster order of each component's first point, 0 elsewhere.
    """
    labels = np.empty(points.shape, np.int32)
    _join_components(np.ascontiguousarray(points, bool), np.ascontiguousarray(join_u, bool),
                     np.ascontiguousarray(join_v, bool), labels)
    return labels


@kernel
def _attach(labels, z, has_normal, valid, dz_gate, steps):
    """
    Let valid points without a normal take a 4-neighbour's label (see attach_steps), in place.

    Points beside a height step larger than the gate (a depth edge, a gap between two boxes)
    are not attached; the others are (no normal next to a hole or the border, or a normal
    that noise tilted past the gate): a region grows by up to steps pixels over level ground,
    and the plane-residual trim of refine_labels removes what does not fit its plane. Each
    step looks at the labels of the step before, neighbours in the order above, below, left,
    right.
    """
    height, width = labels.shape
    free = np.empty((height, width), np.bool_)
    for i in range(height):
        for j in range(width):
            free[i, j] = valid[i, j] and not has_normal[i, j]
    for i in range(height):
        for j in range(width):
            if not valid[i, j]:
                continue
            if i + 1 < height and valid[i + 1, j]:
                if abs(z[i, j] - z[i + 1, j]) >= max(dz_gate[i, j], dz_gate[i + 1, j]):
                    free[i, j] = free[i + 1, j] = False
            if j + 1 < width and valid[i, j + 1]:
                if abs(z[i, j] - z[i, j + 1]) >= max(dz_gate[i, j], dz_gate[i, j + 1]):
                    free[i, j] = free[i, j + 1] = False
    candidates = np.empty(height * width, np.int64)
    count = 0
    for i in range(height):
        for j in range(width):
            if free[i, j] and labels[i, j] == 0:
                candidates[count] = i * width + j
                count += 1
    taken = np.zeros(count, np.int32)
    for _ in range(steps):
        changed = False
        for n in range(count):
            i, j = candidates[n] // width, candidates[n] % width
            if labels[i, j] != 0:
                continue
            gate = dz_gate[i, j]
            other = 0
            if i > 0 and labels[i - 1, j] > 0 and abs(z[i, j] - z[i - 1, j]) < gate:
                other = labels[i - 1, j]
            elif i + 1 < height and labels[i + 1, j] > 0 and abs(z[i, j] - z[i + 1, j]) < gate:
                other = labels[i + 1, j]
            elif j > 0 and labels[i, j - 1] > 0 and abs(z[i, j] - z[i, j - 1]) < gate:
                other = labels[i, j - 1]
            elif j + 1 < width and labels[i, j + 1] > 0 and abs(z[i, j] - z[i, j + 1]) < gate:
                other = labels[i, j + 1]
            taken[n] = other
            changed = changed or other > 0
        if not changed:
            break
        for n in range(count):
            if taken[n] > 0:
                labels[candidates[n] // width, candidates[n] % width] = taken[n]
                taken[n] = 0


@kernel
def _keep_large(labels, own, min_points):
    """
    Renumber in place the labels whose own point count is at least min_points as 1..n.

    own: (count + 1,) points per label before attaching; the rest become 0. Return the
    (n + 1,) int64 points per new label, attached ones included (0 for label 0).
    """
    renumber = np.zeros(own.shape[0], np.int32)
    kept = 0
    for label in range(1, own.shape[0]):
        if own[label] >= min_points:
            kept += 1
            renumber[label] = kept
    sizes = np.zeros(kept + 1, np.int64)
    height, width = labels.shape
    for i in range(height):
        for j in range(width):
            label = renumber[labels[i, j]]
            labels[i, j] = label
            if label > 0:
                sizes[label] += 1
    return sizes
