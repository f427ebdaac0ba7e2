# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Post-filter of HoPE's regions and their descriptors (thesis 3.3.2).

Per region: the least-squares plane (the covariance's eigenvector of the smallest eigenvalue);
tilt = angle between its normal and +z, rejected above max_tilt (thesis: 0.08 rad; the thesis
writes 5.0 degrees, 0.08 rad is 4.6 degrees); curvature l0 / (l0 + l1 + l2) of the covariance
eigenvalues (Eq. 3.3), rejected above max_curvature (thesis: 0.02); area of the convex outline,
rejected below min_area. Accepted regions become placing_common.scene.Region with their height,
centroid, horizontal principal axes, outline, tilt, curvature and point indices.

What these tests can and cannot reject: the tilt test catches a plane tilted by more than
max_tilt; the curvature of a spherical cap of angular radius a (rim normal tilt a) is about
a^2 / 24, 0.012 at a = theta_max = 0.531 rad, so a cap whose normals all pass HoPE's normal test
also passes a 0.02 curvature bound; a cap is only rejected when its region is cut off-centre
(then it is tilted) or spans more than about 0.7 rad.

With the frame's NoiseEstimate (placing_perception.normals.estimate_noise) the regions are first
refined (refine_labels): each region's plane is fitted on its points near its median height
(a level face that HoPE joined to a ramp, a plank on the floor, keeps its own level), every
region's points farther from that plane than trim_sigmas times the expected noise at their
depth or the region's own robust residual spread are dropped, and so are the points whose
(2 local_radius + 1)^2 window of the region's pixels rises off the plane by more than
local_sigmas standard errors of a window mean (a ramp's foot, a blurred rim); the rest is
split into connected pieces (a region that crept from a level face over a curved or sloped rim
loses the rim), pieces with fewer than min_points are dropped; then fragments of one plane are
merged:
regions whose pixels come within merge_gap grid pixels of each other and whose planes agree
at the midpoint of their centroids within merge_sigmas standard errors of the two heights (or
merge_min, or one neighbour-difference RMS at their depth, for a sensor's systematic errors).
After the merge the regions grow on their own planes (grow_steps times, a 4-neighbour outside
every region joins when it lies within grow_sigmas robust residual spreads of the plane, the
spread at most the frame's typical one at the region's depth), and a fragment (at most
fragment_share of a neighbour's points, within held_gap pixels) joins the neighbour whose plane
holds merge_share of its points; regions within band_gap pixels join whatever their sizes
when the larger plane holds merge_share of the smaller one within band_sigmas robust residual
spreads and at most band_off_share of the band between them is valid points off both planes
(the rest without depth or on a plane: a far floor cut by dropouts is one surface, two boxes
of one height parted by a visible crack are two); with occluder_gap, regions of one plane
farther apart than band_gap join across a band (within occluder_gap pixels of both) that
shows no depth or points in front of the plane as seen from the camera, an object standing on
the surface that hides it, with at most occluder_behind_share of the band behind the plane (a
gap, a hole, a step down). A region that passes the shape tests but
lies on the plane of a neighbour rejected as tilted (within grow_sigmas of its own residual
RMS) is a piece of that ramp and rejected as 'tilt'. Regions with most points beyond the
container's inner footprint (its wall tops) are rejected as 'outside'; the tilt test
also takes the slope of the regression z = a + g . (x, y), which a narrow region's
least-squares normal understates.
The tests then allow for the noise: the tilt bound grows by tilt_sigmas standard errors of the
fitted normal (up to max_tilt_noisy), the surface
variation is taken after removing the expected noise variance, and a quadratic fit
z = a + b x + c y + d x^2 + e x y + f y^2 rejects regions bent by more than max_bend (1 / radius)
with a significance of bend_sigmas standard errors (a ball's cap, a lying can), whatever the
cap's size. Standard errors count one independent sample per noise_pixels grid pixels (the
noise is spatially correlated). A region too small for that bending test to show a bend of
max_bend is also judged by what surrounds it (_rounded): a level face ends in a step or goes
on along its plane, while the top of a ball or of a lying can goes on smoothly downwards on
every side; such a region is rejected as 'rounded'. A narrow strip along a lying can's top
shows no significant bend of max_bend in its worse-determined axis, but its curvature across
its minor axis, taken from the same fit, is a single well-posed quantity: a region curved
across it by more than max_arch (falling away on both sides) with a significance of
arch_sigmas standard errors is rejected as 'arched'; the error counts the fit's own residual
RMS (one independent sample per noise_pixels grid pixels), not the frame's noise at the
region's depth, which a coarse grid's neighbour differences inflate with the slopes among them.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from placing_common.scene import Region
from placing_perception.errors import ConfigError, InputShapeError
from placing_perception.hope import _components_4
from placing_perception.jit import kernel
from placing_perception.normals import NoiseEstimate
from placing_perception.validation import check_number, organized_planes
from scipy import ndimage

__all__ = ['RegionFilterConfig', 'RegionCandidate', 'describe_regions', 'load_kernels',
           'refine_labels']


@dataclass(frozen=True)
class RegionFilterConfig:
    """
    Post-filter bounds.

    max_tilt: plane tilt [rad] (thesis 0.08); max_curvature: surface variation [1] (thesis
    0.02); min_area: outline area [m^2] (0.0003: the r = 2.5 cm can lids of 4.1.2 are perceived
    as 4-9 cm^2 through the film); min_height: regions lower than this world z are dropped [m]
    (-1: none, the floor being z = 0; the thesis's single-object experiments ignore the layer
    of boxes the object stands on). With a NoiseEstimate (see the module docstring):
    trim_sigmas [1] and trim_min [m]: plane-residual cut; merge_gap [grid pixels],
    merge_sigmas [1], merge_min [m]: fragment merge; tilt_sigmas [1]: slack of the tilt test,
    in standard errors of the fitted normal, up to max_tilt_noisy [rad]; max_bend [1/m] and
    bend_sigmas [1]: the bending test; noise_pixels: grid pixels per independent noise sample
    [1]; grow_steps [grid pixels], grow_sigmas [1]: growth on the region planes; merge_share,
    fragment_share [1], held_gap [grid pixels]: the merge after growth;
    local_radius [grid pixels] (0: off) and local_sigmas [1]: the windowed residual test;
    band_gap [grid pixels] (0: off), band_sigmas and band_off_share [1]: the merge across
    bands without depth; occluder_gap [grid pixels] (0: off) and occluder_behind_share [1]:
    the merge across bands of occluders (points in front of the plane, see
    _occluder_pairs); surround_radius [grid pixels] (0: off), surround_share [1],
    surround_sigmas [1], surround_depth_sigmas [1], surround_step_sigmas [1] and
    surround_rise [1]: the test of what surrounds a region (see _rounded); max_arch [1/m] and
    arch_sigmas [1]: the arch test (the curvature across the minor axis, see _bending).
    """

    max_tilt: float = 0.08
    max_curvature: float = 0.02
    min_area: float = 0.0003
    min_height: float = -1.0
    trim_sigmas: float = 3.0
    trim_min: float = 0.004
    merge_gap: int = 1
    merge_sigmas: float = 4.0
    merge_min: float = 0.001
    tilt_sigmas: float = 2.0
    max_tilt_noisy: float = 0.12
    max_bend: float = 2.0
    bend_sigmas: float = 2.5
    noise_pixels: float = 4.0
    grow_steps: int = 2
    grow_sigmas: float = 3.0
    merge_share: float = 0.9
    held_gap: int = 1
    fragment_share: float = 0.25
    local_radius: int = 2
    local_sigmas: float = 3.0
    band_gap: int = 4
    band_sigmas: float = 6.0
    band_off_share: float = 0.2
    occluder_gap: int = 0
    occluder_behind_share: float = 0.02
    surround_radius: int = 6
    surround_share: float = 0.8
    surround_sigmas: float = 5.0
    surround_depth_sigmas: float = 2.0
    surround_step_sigmas: float = 2.0
    surround_rise: float = 1.0
    max_arch: float = 16.0
    arch_sigmas: float = 3.0

    def __post_init__(self) -> None:
        object.__setattr__(self, 'max_tilt',
                           check_number('max_tilt', self.max_tilt, 0.0, np.pi / 2))
        object.__setattr__(self, 'max_curvature',
                           check_number('max_curvature', self.max_curvature, 0.0, 1.0 / 3.0))
        object.__setattr__(self, 'min_area', check_number('min_area', self.min_area, 0.0))
        if np.isnan(self.min_height):
            raise ConfigError('min_height must be a number (-1: none below the floor)')
        for name in ('trim_sigmas', 'merge_sigmas', 'tilt_sigmas', 'bend_sigmas',
                     'surround_sigmas', 'surround_depth_sigmas', 'surround_step_sigmas',
                     'surround_rise', 'arch_sigmas'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 100.0))
        for name in ('trim_min', 'merge_min'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 1.0))
        for name in ('max_bend', 'max_arch'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 1e4))
        object.__setattr__(self, 'max_tilt_noisy',
                           check_number('max_tilt_noisy', self.max_tilt_noisy, 0.0, np.pi / 2))
        object.__setattr__(self, 'noise_pixels',
                           check_number('noise_pixels', self.noise_pixels, 1.0, 1e3))
        for name, high in (('held_gap', 16), ('grow_steps', 64), ('local_radius', 8),
                           ('band_gap', 16), ('occluder_gap', 64), ('surround_radius', 16)):
            value = getattr(self, name)
            if int(value) != value or not 0 <= value <= high:
                raise ConfigError(f'{name} must be an integer in 0..{high}, got {value!r}')
        object.__setattr__(self, 'fragment_share',
                           check_number('fragment_share', self.fragment_share, 0.0, 1.0))
        object.__setattr__(self, 'merge_share',
                           check_number('merge_share', self.merge_share, 0.0, 1.0))
        object.__setattr__(self, 'surround_share',
                           check_number('surround_share', self.surround_share, 0.0, 1.0))
        object.__setattr__(self, 'grow_sigmas',
                           check_number('grow_sigmas', self.grow_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'local_sigmas',
                           check_number('local_sigmas', self.local_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'band_sigmas',
                           check_number('band_sigmas', self.band_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'band_off_share',
                           check_number('band_off_share', self.band_off_share, 0.0, 1.0))
        object.__setattr__(self, 'occluder_behind_share',
                           check_number('occluder_behind_share', self.occluder_behind_share,
                                        0.0, 1.0))
        if int(self.merge_gap) != self.merge_gap or not 0 <= self.merge_gap <= 8:
            raise ConfigError(f'merge_gap must be an integer in 0..8, got {self.merge_gap!r}')


@dataclass(frozen=True)
class RegionCandidate:
    """
    One HoPE region and the post-filter's verdict.

    label, points, tilt [rad], curvature [1], area [m^2] (nan when not computed), accepted,
    reason ('' when accepted; else 'degenerate' (points on a line), 'height' (below
    min_height), 'tilt', 'curvature', 'bent' (the quadratic fit's bending), 'outside' (on
    the container's wall tops), 'rounded' (its surroundings fall away smoothly on every side,
    see _rounded), 'arched' (it falls away on both sides of its minor axis: the top of a
    lying can), 'outline' (no hull) or 'area'); bend, bend_error: the quadratic fit's largest
    principal curvature and its standard error [1/m]; arch, arch_error: its curvature across
    the minor axis (positive: convex) and its standard error [1/m] (0 and inf without a noise
    estimate).
    """

    label: int
    points: int
    tilt: float
    curvature: float
    area: float
    accepted: bool
    reason: str
    bend: float = 0.0
    bend_error: float = float('inf')
    arch: float = 0.0
    arch_error: float = float('inf')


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
    if not _NUMPY_ONLY:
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
    if _NUMPY_ONLY:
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

    Moments in one compiled pass over the labelled pixels (label_planes_numpy without
    _NUMPY_ONLY: the same sums in the same order); coordinates are taken relative to the first
    labelled point, so the float64 sums of squares stay exact enough.
    """
    if _NUMPY_ONLY:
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
    if _NUMPY_ONLY:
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


def refine_labels(planes, labels, depth, noise: NoiseEstimate,
                  config: RegionFilterConfig | None = None, min_points: int = 1,
                  mask=None, viewpoint=None) -> np.ndarray:
    """
    Trim, merge and grow HoPE's regions (see the module docstring); return (H, W) int32 labels.

    planes: (3, H, W) world x, y, z [m]; labels: (H, W) int, 0 = none; depth: (H, W) optical
    z [m]; min_points: pieces smaller than this are dropped; mask: (H, W) bool valid points
    (None: no growth); viewpoint: (3,) camera origin in the world [m] (None: above every
    region's plane), the side of a plane that occluders are on.
    """
    labels = _trim_and_merge(planes, labels, depth, noise, config, min_points)
    if mask is not None:
        config = config if config is not None else RegionFilterConfig()
        labels = _grow_on_planes(planes, labels, np.asarray(mask, bool), config, depth, noise,
                                 viewpoint)
    return labels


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
    if _NUMPY_ONLY:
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
                        int(config.grow_steps)) if _NUMPY_ONLY else _grow(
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
    held = (held_shares_numpy if _NUMPY_ONLY else _held_shares)(*arguments)
    # a fragment: much smaller than the surface it joins (two boxes of one height side by
    # side are two surfaces)
    join = ((sizes[small] > 0) & (held >= config.merge_share)
            & (sizes[small] <= config.fragment_share * sizes[large]))
    join &= touching
    if config.band_gap > 0:
        loose = (held_shares_numpy if _NUMPY_ONLY else _held_shares)(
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
    counts = (band_counts_numpy if _NUMPY_ONLY else _band_counts)(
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
    held = (held_shares_numpy if _NUMPY_ONLY else _held_shares)(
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
    counts = (band_sides_numpy if _NUMPY_ONLY else _band_sides)(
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


_NUMPY_ONLY = False  # the kernels' tests switch to the numpy versions
# a pixel that continues a surface lies at least this share of a grid spacing from its
# neighbour horizontally (a wall's pixels lie above one another)
_MIN_RUN = 0.5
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


def _trim_and_merge(planes, labels, depth, noise: NoiseEstimate,
                    config: RegionFilterConfig | None, min_points: int) -> np.ndarray:
    """Trim and merge HoPE's regions (see refine_labels)."""
    config = config if config is not None else RegionFilterConfig()
    labels = np.asarray(labels)
    count = int(labels.max()) if labels.size else 0
    if count == 0 or noise.diff_per_z2 <= 0:
        return labels.astype(np.int32)
    depth = np.asarray(depth, np.float32)
    coords = np.asarray(planes).reshape(3, -1)
    diff, root = np.float32(noise.diff_per_z2), np.float32(np.sqrt(2.0))
    members, owner, sigma, z = (trim_members_numpy if _NUMPY_ONLY else _trim_members)(
        np.ascontiguousarray(labels).ravel(), depth.ravel(), coords, diff, root)
    seed = _level_seed(z, owner, count, sigma, config)
    seed_labels = np.zeros(labels.shape, np.int32)
    seed_labels.ravel()[members[seed]] = owner[seed] + 1
    n, mean, normal = _label_planes(planes, seed_labels, count)
    # the neighbour differences see only the uncorrelated part of a spatially correlated
    # noise: each region's own robust residual spread (1.4826 x the median |residual|, over
    # the seed's points) measures all of it
    signed, spread, keep = (trim_cut_numpy if _NUMPY_ONLY else _trim_cut)(
        members, owner, seed, coords, normal, mean, sigma, count, float(config.trim_min),
        float(config.trim_sigmas), labels.size)
    if config.local_radius > 0:
        keep[members[~_locally_level(labels, members, owner, signed, spread, config)]] = False
    labels = _relabel(keep.reshape(labels.shape), labels)
    if _NUMPY_ONLY:
        drop_small_numpy(labels, max(int(min_points), 1))
    else:
        _drop_small(labels, max(int(min_points), 1))
    count = int(labels.max())
    if count == 0:
        return labels
    n, mean, normal = _label_planes(planes, labels, count)
    mean_depth = _sum_by_label(labels.ravel(), depth, count)
    mean_depth /= np.maximum(n, 1)
    # standard error of a region's height: noise / sqrt(independent samples)
    error = noise.diff_rms(mean_depth) / np.sqrt(2.0) * np.sqrt(
        config.noise_pixels / np.maximum(n, 1))
    pairs = _near_pairs(labels, int(config.merge_gap))
    if len(pairs) == 0:
        return labels
    i, j = pairs[:, 0], pairs[:, 1]
    middle = (mean[i] + mean[j]) / 2

    def height_at(k, xy):
        nz = np.maximum(normal[k, 2], 1e-6)
        return mean[k, 2] - (normal[k, 0] * (xy[:, 0] - mean[k, 0])
                             + normal[k, 1] * (xy[:, 1] - mean[k, 1])) / nz

    step = np.abs(height_at(i, middle) - height_at(j, middle))
    # a sensor's systematic depth error (calibration, disparity steps) bends one plane by
    # about a neighbour difference's RMS: that much is always allowed
    systematic = noise.diff_rms((mean_depth[i] + mean_depth[j]) / 2)
    allowed = np.maximum(np.maximum(config.merge_min, systematic),
                         config.merge_sigmas * np.hypot(error[i], error[j]))
    join = step <= allowed
    if not join.any():
        return labels
    return _join(labels, count, i[join], j[join])


def trim_members_numpy(flat, depth, coords, diff, root) -> tuple:
    """
    Return the labelled pixels of the trim: (N,) flat pixels, owners 0..K - 1, noise, heights.

    flat: (H * W,) labels (0 = none); depth: (H * W,) float32 optical z [m]; coords: (3, H * W)
    float32 world x, y, z [m]; diff, root: float32 diff_per_z2 and sqrt(2). The noise: (N,)
    float32 expected RMS of a point [m] (NoiseEstimate.diff_rms / sqrt(2)); the heights: (N,)
    float32 world z. The numpy version of _trim_members.
    """
    members = np.flatnonzero(flat)
    d = depth[members]
    return members, flat[members] - 1, diff * d * d / root, coords[2, members]


@kernel
def _trim_members(flat, depth, coords, diff, root):
    """Compute trim_members_numpy in one pass."""
    total = 0
    for p in range(len(flat)):
        if flat[p] != 0:
            total += 1
    members = np.empty(total, np.int64)
    owner = np.empty(total, flat.dtype)
    sigma = np.empty(total, np.float32)
    z = np.empty(total, np.float32)
    n = 0
    for p in range(len(flat)):
        if flat[p] != 0:
            d = depth[p]
            members[n] = p
            owner[n] = flat[p] - 1
            sigma[n] = diff * d * d / root
            z[n] = coords[2, p]
            n += 1
    return members, owner, sigma, z


def trim_cut_numpy(members, owner, seed, coords, normal, mean, sigma, count: int,
                   trim_min: float, trim_sigmas: float, size: int) -> tuple:
    """
    Return the trim's (N,) signed plane residuals [m], (K,) spreads [m] and (size,) kept mask.

    members, owner, sigma: trim_members_numpy's; seed: (N,) bool the level seed's points;
    coords: (3, size) world x, y, z [m]; normal, mean: (K, 3) the seed planes. The spread:
    1.4826 x the median |residual| over the seed's points of each region; kept: the members
    within max(trim_min, trim_sigmas x max(sigma, spread)) of their plane. The numpy version
    of _trim_cut.
    """
    points = coords[:, members]
    offset = points - mean[owner].T
    near = normal[owner]
    # x, z, then y: the order numpy's einsum summed them in when this was written (so the
    # results equal the earlier ones there), fixed so that both forms agree on any machine
    signed = (near[:, 0] * offset[0] + near[:, 2] * offset[2]) + near[:, 1] * offset[1] + 0.0
    residual = np.abs(signed)
    spread = 1.4826 * group_median_numpy(residual[seed], owner[seed], count)
    cut = np.maximum(trim_min, trim_sigmas * np.maximum(sigma, spread[owner]))
    keep = np.zeros(size, bool)
    keep[members[residual <= cut]] = True
    return signed, spread, keep


@kernel
def _trim_cut(members, owner, seed, coords, normal, mean, sigma, count, trim_min, trim_sigmas,
              size):
    """Compute trim_cut_numpy in one pass over the members and one over the regions."""
    total = len(members)
    signed = np.empty(total, np.float64)
    starts = np.zeros(count + 1, np.int64)
    for n in range(total):
        k = owner[n]
        p = members[n]
        # x, z, then y, as trim_cut_numpy
        signed[n] = ((normal[k, 0] * (coords[0, p] - mean[k, 0])
                      + normal[k, 2] * (coords[2, p] - mean[k, 2]))
                     + normal[k, 1] * (coords[1, p] - mean[k, 1])) + 0.0
        if seed[n]:
            starts[k + 1] += 1
    for k in range(count):
        starts[k + 1] += starts[k]
    fill = starts[:-1].copy()
    grouped = np.empty(starts[count], np.float64)
    for n in range(total):
        if seed[n]:
            grouped[fill[owner[n]]] = abs(signed[n])
            fill[owner[n]] += 1
    spread = np.zeros(count, np.float64)
    for k in range(count):
        if starts[k + 1] > starts[k]:
            spread[k] = 1.4826 * np.median(grouped[starts[k]:starts[k + 1]])
    keep = np.zeros(size, np.bool_)
    for n in range(total):
        cut = _nan_maximum(trim_min, trim_sigmas * _nan_maximum(np.float64(sigma[n]),
                                                                spread[owner[n]]))
        if abs(signed[n]) <= cut:
            keep[members[n]] = True
    return signed, spread, keep


@kernel
def _nan_maximum(a, b):
    """Return np.maximum(a, b) of two float64 scalars (NaN when either is)."""
    if a != a or b != b:
        return np.nan
    return a if a >= b else b


def _locally_level(labels: np.ndarray, members: np.ndarray, owner: np.ndarray,
                   residual: np.ndarray, spread: np.ndarray, config: RegionFilterConfig
                   ) -> np.ndarray:
    """
    Return (N,) bool: the region points whose neighbourhood lies on the region's plane.

    labels: (H, W) regions 1..K; members: (N,) their flat pixels, owner: (N,) region 0..K - 1;
    residual: (N,) signed distance to the region's plane [m]; spread: (K,) the regions'
    robust residual spreads [m]. The |mean residual| over the region's own pixels in a
    (2 local_radius + 1)^2 window may exceed local_sigmas standard errors of such a mean (the
    spread, one independent sample per noise_pixels pixels) only where the noise explains it:
    a ramp's foot (a plank leaving the floor), a blurred rim or a bump rises above the plane
    by a fraction of the noise over many pixels, which a single point's cut cannot see.
    """
    labels = np.ascontiguousarray(labels, np.int32)
    members = np.ascontiguousarray(members, np.int64)
    residual = np.ascontiguousarray(residual, np.float64)
    mean, count = (window_means_numpy if _NUMPY_ONLY else _window_means)(
        labels, members, residual, int(config.local_radius))
    error = spread[owner] * np.sqrt(config.noise_pixels / np.maximum(count, 1.0))
    return np.abs(mean) <= config.local_sigmas * error


def window_means_numpy(labels: np.ndarray, members: np.ndarray, residual: np.ndarray,
                       radius: int) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (N,) per member pixel the mean residual over its window and the window's count.

    labels: (H, W) int32; members: (N,) flat labelled pixels, residual: (N,) their values.
    The window: (2 radius + 1)^2 pixels around the pixel, those of the pixel's own label,
    summed row by row (each row's part left to right, then the rows' parts top to bottom).
    The numpy version of _window_means (the same sums in the same order).
    """
    height, width = labels.shape
    values = np.zeros(labels.size)
    values[members] = residual
    values = values.reshape(labels.shape)
    total = np.zeros((height, width))
    count = np.zeros((height, width))
    for du in range(-radius, radius + 1):
        part = np.zeros((height, width))
        seen = np.zeros((height, width))
        for dv in range(-radius, radius + 1):
            rows = slice(max(du, 0), height + min(du, 0))
            cols = slice(max(dv, 0), width + min(dv, 0))
            here = (slice(max(-du, 0), height + min(-du, 0)),
                    slice(max(-dv, 0), width + min(-dv, 0)))
            same = (labels[rows, cols] == labels[here]) & (labels[here] > 0)
            part[here] += np.where(same, values[rows, cols], 0.0)
            seen[here] += same
        total += part
        count += seen
    total, count = total.ravel()[members], count.ravel()[members]
    return total / np.maximum(count, 1.0), count


@kernel
def _window_means(labels, members, residual, radius):
    """
    Compute window_means_numpy, compiled.

    Each member's row part in its own row is shared by the members of the same label above and
    below it; only where the pixel above or below holds another label is the part summed anew.
    """
    height, width = labels.shape
    values = np.zeros(height * width, np.float64)
    for n in range(len(members)):
        values[members[n]] = residual[n]
    part = np.empty(height * width, np.float64)
    part_count = np.empty(height * width, np.float64)
    row = np.empty(len(members), np.int64)
    for n in range(len(members)):
        r, c = members[n] // width, members[n] % width
        row[n] = r
        part[members[n]], part_count[members[n]] = _row_part(labels, values, r, c,
                                                             labels[r, c], radius)
    mean = np.empty(len(members), np.float64)
    count = np.empty(len(members), np.float64)
    for n in range(len(members)):
        r = row[n]
        c = members[n] - r * width
        own = labels[r, c]
        total = 0.0
        seen = 0.0
        for rr in range(max(r - radius, 0), min(r + radius + 1, height)):
            if labels[rr, c] == own:
                total += part[rr * width + c]
                seen += part_count[rr * width + c]
            else:
                other, other_count = _row_part(labels, values, rr, c, own, radius)
                total += other
                seen += other_count
        mean[n] = total / max(seen, 1.0)
        count[n] = seen
    return mean, count


@kernel
def _row_part(labels, values, r, c, own, radius):
    """Return the sum of values and the count of pixels of label own in row r within radius."""
    width = labels.shape[1]
    total = 0.0
    seen = 0.0
    for cc in range(max(c - radius, 0), min(c + radius + 1, width)):
        if labels[r, cc] == own:
            total += values[r * width + cc]
            seen += 1.0
    return total, seen


def _level_seed(z: np.ndarray, owner: np.ndarray, count: int, sigma: np.ndarray,
                config: RegionFilterConfig) -> np.ndarray:
    """
    Return (N,) bool: the points of each region near its median height (its plane's seed).

    z: (N,) world heights [m] of the regions' points, owner: (N,) region 0..count - 1, sigma:
    (N,) expected noise RMS at each point [m]. A point is kept within trim_sigmas robust
    spreads (1.4826 x the median |z - median z|) of its region's median height, or the
    plane-residual cut of its noise, or trim_min. A level surface that HoPE joined to a ramp
    (a plank lying on the floor) keeps its own level and loses the ramp, which would tilt
    the least-squares plane; a tilted or curved surface alone spreads widely and keeps
    nearly all of its points.
    """
    if not _NUMPY_ONLY:
        return _level_seed_kernel(np.ascontiguousarray(z), np.ascontiguousarray(owner),
                                  int(count), np.ascontiguousarray(sigma),
                                  float(config.trim_min), float(config.trim_sigmas))
    values = np.ascontiguousarray(z, np.float64)
    groups = np.ascontiguousarray(owner, np.int64)
    middle, deviation = group_median_deviation_numpy(values, groups, int(count))
    level = np.abs(values - middle[groups])
    spread = 1.4826 * deviation
    cut = np.maximum(config.trim_min, config.trim_sigmas * np.maximum(sigma, spread[owner]))
    return level <= cut


@kernel
def _level_seed_kernel(z, owner, count, sigma, trim_min, trim_sigmas):
    """Compute _level_seed's (N,) bool in one grouping of the heights (float64 arithmetic)."""
    values = np.empty(len(z), np.float64)
    groups = np.empty(len(owner), np.int64)
    for n in range(len(z)):
        values[n] = z[n]
        groups[n] = owner[n]
    middle, deviation = _group_median_deviation(values, groups, count)
    seed = np.empty(len(z), np.bool_)
    for n in range(len(z)):
        k = groups[n]
        cut = _nan_maximum(trim_min, trim_sigmas * _nan_maximum(np.float64(sigma[n]),
                                                                1.4826 * deviation[k]))
        seed[n] = abs(values[n] - middle[k]) <= cut
    return seed


def group_median_deviation_numpy(values: np.ndarray, owner: np.ndarray, count: int
                                 ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (count,) per owner the median of values (N,) and the median |value - median|.

    The numpy version of _group_median_deviation (0 for owners without values).
    """
    middle = group_median_numpy(values, owner, count)
    return middle, group_median_numpy(np.abs(values - middle[owner]), owner, count)


@kernel
def _grouped(values, owner, count):
    """Return (count + 1,) group starts and (N,) float64 values ordered by int64 owner."""
    starts = np.zeros(count + 1, np.int64)
    for n in range(len(owner)):
        starts[owner[n] + 1] += 1
    for k in range(count):
        starts[k + 1] += starts[k]
    fill = starts[:-1].copy()
    grouped = np.empty(len(values), np.float64)
    for n in range(len(values)):
        grouped[fill[owner[n]]] = values[n]
        fill[owner[n]] += 1
    return starts, grouped


@kernel
def _group_median_deviation(values, owner, count):
    """Compute group_median_deviation_numpy, compiled (the values grouped once)."""
    starts, grouped = _grouped(values, owner, count)
    middle = np.zeros(count, np.float64)
    deviation = np.zeros(count, np.float64)
    for k in range(count):
        if starts[k + 1] > starts[k]:
            part = grouped[starts[k]:starts[k + 1]]
            middle[k] = np.median(part)
            deviation[k] = np.median(np.abs(part - middle[k]))
    return middle, deviation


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
    if _NUMPY_ONLY or gap < 1:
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


def _median_by_owner(values: np.ndarray, owner: np.ndarray, count: int) -> np.ndarray:
    """Return (count,) the median of values (N,) per owner 0..count - 1 (0 when none)."""
    return _group_median(np.ascontiguousarray(values, np.float64),
                         np.ascontiguousarray(owner, np.int64), int(count))


def group_median_numpy(values: np.ndarray, owner: np.ndarray, count: int) -> np.ndarray:
    """Compute the kernel _group_median with numpy (its reference in the tests)."""
    order = np.lexsort((values, owner))
    bounds = np.searchsorted(owner[order], np.arange(count + 1))
    sizes = np.diff(bounds)
    middle = bounds[:-1] + np.maximum(sizes - 1, 0) // 2
    upper = bounds[:-1] + sizes // 2
    ranked = values[order]
    if len(ranked) == 0:
        return np.zeros(count)
    low = ranked[np.minimum(middle, len(ranked) - 1)]
    high = ranked[np.minimum(upper, len(ranked) - 1)]
    return np.where(sizes > 0, (low + high) / 2, 0.0)


@kernel
def _group_median(values, owner, count):
    """Return (count,) the median of float64 values (N,) per int64 owner 0..count - 1."""
    starts, grouped = _grouped(values, owner, count)
    out = np.zeros(count, np.float64)
    for k in range(count):
        if starts[k + 1] > starts[k]:
            out[k] = np.median(grouped[starts[k]:starts[k + 1]])
    return out


def _relabel(keep: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """
    Return the connected pieces (4-neighbours) of keep that join pixels of one old label.

    (H, W) int32, numbered 1..n in raster order of each piece's first pixel, 0 off keep.
    """
    if _NUMPY_ONLY:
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


def _normal_monomials() -> np.ndarray:
    """Return (6, 6) the row of bending_sums_numpy that each normal-equation entry sums."""
    index = {(0, 0): 0, (1, 0): 1, (0, 1): 2, (2, 0): 3, (1, 1): 4, (0, 2): 5, (3, 0): 6,
             (2, 1): 7, (1, 2): 8, (0, 3): 9, (4, 0): 10, (3, 1): 11, (2, 2): 12, (1, 3): 13,
             (0, 4): 14}
    powers = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]
    return np.array([[index[(a + p, b + q)] for p, q in powers] for a, b in powers])


_NORMAL_MONOMIALS = _normal_monomials()


def _bending(coords, mean, bounds, n, config: RegionFilterConfig, sigma_sq, minor, square_z):
    """
    Return per region the bending of a quadratic fit z = a + b x + c y + d x^2 + e xy + f y^2.

    Return (bend, bend_error, arch, arch_error), each (K,) [1/m]: the largest |principal
    curvature| and its standard error, and the curvature across the region's minor axis,
    positive where the surface falls away on both sides of the axis (the top of a lying can),
    and its standard error. coords (3, N) sorted by region, mean (K, 3), sigma_sq (K,) expected
    noise variance [m^2], minor (K, 2) the unit horizontal minor axes, square_z (K,) the sum of
    the squared heights about the mean [m^2].
    """
    count = len(n)
    if _NUMPY_ONLY:
        sums = bending_sums_numpy(coords, mean, bounds, n)
    else:
        sums = _bending_sums(np.ascontiguousarray(coords, np.float64),
                             np.ascontiguousarray(mean, np.float64),
                             np.ascontiguousarray(bounds, np.int64))
    normal = np.ascontiguousarray(sums[_NORMAL_MONOMIALS].transpose(2, 0, 1))
    scale = np.maximum(np.trace(normal, axis1=1, axis2=2), 1e-30)[:, None, None]
    normal += np.eye(6) * 1e-12 * scale
    rhs = sums[15:].T
    try:
        inverse = np.linalg.inv(normal)
    except np.linalg.LinAlgError:
        return (np.zeros(count), np.full(count, np.inf), np.zeros(count),
                np.full(count, np.inf))
    coef = np.einsum('kij,kj->ki', inverse, rhs)
    hessian = np.stack([np.stack([2 * coef[:, 3], coef[:, 4]], -1),
                        np.stack([coef[:, 4], 2 * coef[:, 5]], -1)], 1)
    bend = np.abs(np.linalg.eigvalsh(hessian)).max(axis=1)
    variance = sigma_sq * config.noise_pixels
    error = 2.0 * np.sqrt(variance * np.maximum(inverse[:, 3, 3], inverse[:, 5, 5]))
    error[n < 12] = np.inf
    arch, arch_error = (arch_numpy if _NUMPY_ONLY else _arch)(
        np.ascontiguousarray(coef), np.ascontiguousarray(inverse), np.ascontiguousarray(rhs),
        np.ascontiguousarray(minor, np.float64),
        np.asarray(square_z, np.float64), np.asarray(n, np.float64), float(config.noise_pixels))
    return bend, error, arch, arch_error


def arch_numpy(coef, inverse, rhs, minor, square_z, n, noise_pixels) -> tuple:
    """
    Return per region the curvature across its minor axis and its standard error [1/m].

    The curvature m^T H m of the quadratic fit along the unit minor axis m, positive where the
    surface falls away on both sides (K,); its error from the fit's own residual RMS, one
    independent sample per noise_pixels points (inf below 12 points): the frame's noise at a
    depth counts the slopes among a coarse grid's neighbour differences, the fit's residual
    has the shape removed. coef (K, 6), inverse (K, 6, 6) the fit's coefficients and inverse
    normal matrix, rhs (K, 6) its right-hand sides, minor (K, 2), square_z (K,) the sum of the
    squared heights about the mean [m^2], n (K,) point counts. The numpy version of _arch.
    """
    weights = 2.0 * np.stack([minor[:, 0] ** 2, minor[:, 0] * minor[:, 1], minor[:, 1] ** 2], 1)
    arch = -(weights * coef[:, 3:6]).sum(axis=1)
    residual = np.maximum(square_z - (coef * rhs).sum(axis=1), 0.0)
    own = residual / np.maximum(n - 6.0, 1.0) * noise_pixels
    spread = (weights[:, :, None] * inverse[:, 3:6, 3:6]).sum(axis=1)
    error = np.sqrt(own * np.maximum((spread * weights).sum(axis=1), 0.0))
    error[n < 12] = np.inf
    return arch, error


@kernel
def _arch(coef, inverse, rhs, minor, square_z, n, noise_pixels):
    """Compute arch_numpy in one compiled pass."""
    count = len(n)
    arch = np.zeros(count)
    error = np.full(count, np.inf)
    weights = np.zeros(3)
    for k in range(count):
        weights[0] = 2.0 * minor[k, 0] * minor[k, 0]
        weights[1] = 2.0 * minor[k, 0] * minor[k, 1]
        weights[2] = 2.0 * minor[k, 1] * minor[k, 1]
        explained = 0.0
        for i in range(6):
            explained += coef[k, i] * rhs[k, i]
        quadratic = 0.0
        for i in range(3):
            arch[k] -= weights[i] * coef[k, 3 + i]
            for j in range(3):
                quadratic += weights[i] * inverse[k, 3 + i, 3 + j] * weights[j]
        if n[k] >= 12:
            own = max(square_z[k] - explained, 0.0) / max(n[k] - 6.0, 1.0) * noise_pixels
            error[k] = math.sqrt(own * max(quadratic, 0.0))
    return arch, error


def bending_sums_numpy(coords, mean, bounds, n) -> np.ndarray:
    """
    Return (21, K) per region the sums of the quadratic fit's monomials about its mean.

    The 15 monomials 1, x, y, x^2, xy, y^2, x^3, x^2 y, x y^2, y^3, x^4, x^3 y, x^2 y^2,
    x y^3, y^4, then z, xz, yz, x^2 z, xy z, y^2 z; coords (3, N) float64 [m] sorted by
    region, mean (K, 3), bounds (K + 1,), n (K,) point counts. The numpy version of
    _bending_sums.
    """
    owner = np.repeat(np.arange(len(n)), np.diff(bounds))
    x, y, z = coords - mean[owner].T
    xx, xy, yy = x * x, x * y, y * y
    monomials = [np.ones_like(x), x, y, xx, xy, yy, xx * x, xx * y, x * yy, yy * y, xx * xx,
                 xx * xy, xx * yy, xy * yy, yy * yy]
    starts = np.minimum(bounds[:-1], len(x) - 1)
    sums = np.add.reduceat(np.stack(monomials + [z, x * z, y * z, xx * z, xy * z, yy * z]),
                           starts, axis=1)
    sums[:, n == 0] = 0.0
    return sums


@kernel
def _bending_sums(coords, mean, bounds):
    """Compute bending_sums_numpy in one compiled pass (summed in point order)."""
    count = len(bounds) - 1
    sums = np.zeros((21, count), np.float64)
    for k in range(count):
        for p in range(bounds[k], bounds[k + 1]):
            x = coords[0, p] - mean[k, 0]
            y = coords[1, p] - mean[k, 1]
            z = coords[2, p] - mean[k, 2]
            xx, xy, yy = x * x, x * y, y * y
            sums[0, k] += 1.0
            sums[1, k] += x
            sums[2, k] += y
            sums[3, k] += xx
            sums[4, k] += xy
            sums[5, k] += yy
            sums[6, k] += xx * x
            sums[7, k] += xx * y
            sums[8, k] += x * yy
            sums[9, k] += yy * y
            sums[10, k] += xx * xx
            sums[11, k] += xx * xy
            sums[12, k] += xx * yy
            sums[13, k] += xy * yy
            sums[14, k] += yy * yy
            sums[15, k] += z
            sums[16, k] += x * z
            sums[17, k] += y * z
            sums[18, k] += xx * z
            sums[19, k] += xy * z
            sums[20, k] += yy * z
    return sums


def describe_regions(planes, labels, point_index, config: RegionFilterConfig | None = None,
                     noise: NoiseEstimate | None = None, depth=None, inside=None
                     ) -> tuple[tuple[Region, ...], tuple[RegionCandidate, ...]]:
    """
    Filter HoPE's regions and describe the accepted ones.

    planes: (3, H, W) float32 world x, y, z [m]; labels: (H, W) int, 0 = none, 1..K;
    point_index: (H, W) int, row of each pixel in the support cloud (used where labels > 0);
    noise, depth: the frame's NoiseEstimate and (H, W) optical z [m] for the noise-aware tests
    (None: the plain tests of the thesis); inside: optional (x, y) half extents of the
    container's inner footprint [m] about the world origin: a region with most of its points
    beyond it lies on the container's wall tops (known boxes, no support) and is rejected as
    'outside'. Return the accepted Regions (ids 0..) and a RegionCandidate per region tested.
    """
    config = config if config is not None else RegionFilterConfig()
    planes = organized_planes(planes)
    labels = np.asarray(labels)
    point_index = np.asarray(point_index)
    if labels.shape != planes.shape[1:] or point_index.shape != labels.shape:
        raise InputShapeError(f'labels {labels.shape} and point_index {point_index.shape} must '
                              f'match the planes {planes.shape[1:]}')
    count = int(labels.max()) if labels.size else 0
    if count == 0:
        return (), ()
    stats = _RegionStats(planes, labels, count)
    limits = _Limits(stats, config, noise, depth)
    outlines = _Outlines(planes, labels, count)
    outside = _outside_share(stats, inside)
    flat_index = point_index.ravel()
    candidates, regions = [], []
    verdicts = [_shape_verdict(k, stats, limits, config) if stats.n[k] else 'empty'
                for k in range(count)]
    on_ramp = (_on_tilted_neighbour(labels, stats, verdicts, config) if noise is not None
               else np.zeros(count, bool))
    rounded = _rounded(planes, labels, stats, limits, verdicts, on_ramp, config, noise, depth)
    for k in range(count):
        if stats.n[k] == 0:
            continue
        common = {'label': k + 1, 'points': int(stats.n[k]), 'tilt': float(stats.tilt[k]),
                  'curvature': float(stats.curvature[k]), 'bend': float(limits.bend[k]),
                  'bend_error': float(limits.bend_error[k]), 'arch': float(limits.arch[k]),
                  'arch_error': float(limits.arch_error[k])}
        reason = verdicts[k] or ('tilt' if on_ramp[k] else '') or (
            'rounded' if rounded[k] else '')
        if not reason and outside[k] > 0.5:
            reason = 'outside'
        hull = outline_xy = None
        area = 0.0 if reason == 'degenerate' else float('nan')
        if not reason:
            hull, outline_xy = outlines.hull(k)
            area = _polygon_area(outline_xy[hull]) if hull is not None else 0.0
            reason = ('outline' if not area > 0 else 'area' if area < config.min_area else '')
        candidates.append(RegionCandidate(area=area, accepted=not reason, reason=reason,
                                          **common))
        if not reason:
            members = stats.members[stats.bounds[k]:stats.bounds[k + 1]]
            regions.append(stats.region(k, len(regions), area, outline_xy[hull],
                                        flat_index[members].astype(np.uint32)))
    return tuple(regions), tuple(candidates)


def _on_tilted_neighbour(labels: np.ndarray, stats, verdicts: list,
                         config: RegionFilterConfig) -> np.ndarray:
    """
    Return per label whether a tilted neighbour's plane holds it (a piece of a ramp).

    A label that passes the shape tests is part of a tilted surface when a label rejected as
    'tilt' comes within held_gap pixels and merge_share of its points lie within grow_sigmas
    of its own residual RMS of that label's plane: a plank that noise cut into pieces, of
    which a small one measures too level.
    """
    count = len(verdicts)
    out = np.zeros(count, bool)
    tilted = np.array([v == 'tilt' for v in verdicts])
    level = np.array([v == '' for v in verdicts])
    if not tilted.any() or not level.any():
        return out
    pairs = _near_pairs(labels, int(config.held_gap))
    if len(pairs) == 0:
        return out
    a = np.concatenate([pairs[:, 0], pairs[:, 1]])
    b = np.concatenate([pairs[:, 1], pairs[:, 0]])
    chosen = level[a] & tilted[b]
    if not chosen.any():
        return out
    a, b = a[chosen], b[chosen]
    normal = stats.normal
    nz = np.maximum(normal[:, 2], 1e-6)
    # the level piece's own residual RMS is its noise: a rough neighbour's does not widen it
    gate = config.grow_sigmas * np.sqrt(stats.values[a, 0]) / nz[b]
    slope_x = np.ascontiguousarray(-normal[:, 0] / nz)
    slope_y = np.ascontiguousarray(-normal[:, 1] / nz)
    held = np.zeros(len(a))
    for row in range(len(a)):
        gates = np.full(count, gate[row])
        arguments = (np.arange(stats.coords.shape[1], dtype=np.int64),
                     stats.bounds.astype(np.int64), stats.coords, stats.mean, slope_x, slope_y,
                     gates, a[row:row + 1].astype(np.int64), b[row:row + 1].astype(np.int64))
        held[row] = (held_shares_numpy if _NUMPY_ONLY else _held_shares)(*arguments)[0]
    out[a[held >= config.merge_share]] = True
    return out


def _rounded(planes, labels: np.ndarray, stats, limits, verdicts: list, on_ramp: np.ndarray,
             config: RegionFilterConfig, noise: NoiseEstimate | None, depth) -> np.ndarray:
    """
    Return per label whether its surroundings fall away from its plane smoothly on every side.

    A level face ends in a step (an edge down to what it stands on, a wall, a shadow without
    depth) or goes on along its own plane; the top of a ball or of a lying cylinder goes on
    downwards: its pixels just beyond the region differ from their neighbours by no more than
    the noise and a slope (surround_step_sigmas neighbour-difference RMS at the region's depth
    plus surround_rise times their horizontal distance, which is at least half a grid spacing:
    a wall's pixels lie above one another), they stay within the same noise plus surround_rise
    times their grid steps out of the region's plane, and they lie ever lower below it. A
    label that passed the shape tests is rejected when at least surround_share of its valid
    8-adjacent pixels continue it that way and the pixels so reached within surround_radius
    steps lie below its least-squares plane on average by more than surround_depth_sigmas
    noise RMS of a point and surround_sigmas standard errors of such a mean (one independent
    sample per noise_pixels pixels; the noise RMS of a point is the neighbour-difference RMS /
    sqrt 2 at the region's depth). Only labels too
    small for their own bending test are tested: those whose points cannot show a bend of
    max_bend at bend_sigmas standard errors (a table or a floor shows its own shape; a real
    stereo camera's depth runs smoothly over the edge of a table down to the floor).
    """
    count = len(verdicts)
    out = np.zeros(count, bool)
    tested = (np.array([not v for v in verdicts]) & ~on_ramp
              & (config.bend_sigmas * limits.bend_error > config.max_bend))
    if (noise is None or depth is None or config.surround_radius < 1 or not tested.any()
            or not noise.diff_per_z2 > 0 or not noise.pitch > 0):
        return out
    depth = np.ascontiguousarray(depth, np.float32)
    diff = limits.diff
    nz = np.maximum(stats.normal[:, 2], 1e-6)
    slope_x = np.ascontiguousarray(-stats.normal[:, 0] / nz)
    slope_y = np.ascontiguousarray(-stats.normal[:, 1] / nz)
    arguments = (np.ascontiguousarray(labels, np.int32), depth,
                 np.ascontiguousarray(planes, np.float32), np.asarray(stats.members, np.int64),
                 np.asarray(stats.bounds, np.int64), np.ascontiguousarray(stats.mean, np.float64),
                 slope_x, slope_y, config.surround_step_sigmas * diff,
                 float(config.surround_rise), float(noise.pitch), tested,
                 int(config.surround_radius))
    sums = (surround_numpy if _NUMPY_ONLY else _surround)(*arguments)
    adjacent, continued, reached, below = sums.T
    reached_safe = np.maximum(reached, 1.0)
    sigma = diff / np.sqrt(2.0)
    error = sigma * np.sqrt(config.noise_pixels / reached_safe)
    depth_below = below / reached_safe
    out = (tested & (adjacent > 0) & (continued >= config.surround_share * adjacent)
           & (depth_below > config.surround_sigmas * error)
           & (depth_below > config.surround_depth_sigmas * sigma))
    return out


def _outside_share(stats, inside) -> np.ndarray:
    """Return per label the share of its points beyond the (x, y) half extents inside."""
    count = len(stats.n)
    if inside is None or count == 0:
        return np.zeros(count)
    half_x, half_y = (float(v) for v in inside)
    beyond = (np.abs(stats.coords[0]) > half_x) | (np.abs(stats.coords[1]) > half_y)
    totals = np.add.reduceat(beyond.astype(np.float64),
                             np.minimum(stats.bounds[:-1], max(len(beyond) - 1, 0)))
    totals[np.diff(stats.bounds) == 0] = 0.0
    return totals / np.maximum(stats.n, 1.0)


class _RegionStats:
    """Point moments of every label: count, mean, covariance, eigen-decomposition, tilt."""

    def __init__(self, planes: np.ndarray, labels: np.ndarray, count: int) -> None:
        self.flat_labels = labels.ravel()
        members = np.flatnonzero(self.flat_labels)
        self.members, self.bounds = _sort_by_label(members, self.flat_labels[members], count)
        self.coords = planes.reshape(3, -1)[:, self.members].astype(np.float64)
        self.n, self.mean, self.cov = _moments(self.coords, self.bounds)
        values, vectors = np.linalg.eigh(self.cov)
        self.values = np.maximum(values, 0.0)
        self.normal = vectors[:, :, 0] * np.where(vectors[:, 2:3, 0] < 0, -1.0, 1.0)
        self.tilt = np.arccos(np.clip(np.abs(vectors[:, :, 0][:, 2]), 0.0, 1.0))
        self.total = self.values.sum(axis=1)
        self.curvature = np.divide(self.values[:, 0], self.total, out=np.zeros(count),
                                   where=self.total > 0)
        # major axis of each region's horizontal covariance, in closed form
        sxx, sxy, syy = self.cov[:, 0, 0], self.cov[:, 0, 1], self.cov[:, 1, 1]
        angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
        self.axes = np.stack([np.cos(angle), np.sin(angle)], axis=1)

    def region(self, k: int, region_id: int, area: float, outline: np.ndarray,
               point_indices: np.ndarray) -> Region:
        """Return the Region of label k + 1."""
        major = self.axes[k]
        if major[0] < 0 or (major[0] == 0 and major[1] < 0):
            major = -major
        return Region(id=region_id, height=float(self.mean[k, 2]), centroid=self.mean[k],
                      major_axis=[major[0], major[1], 0.0],
                      minor_axis=[-major[1], major[0], 0.0], area=area,
                      tilt=float(self.tilt[k]), curvature=float(self.curvature[k]),
                      outline=outline, point_indices=point_indices)


class _Limits:
    """The tilt bound, the curvature tested and the bending of every label (noise-aware)."""

    def __init__(self, stats: _RegionStats, config: RegionFilterConfig,
                 noise: NoiseEstimate | None, depth) -> None:
        count = len(stats.n)
        self.tilt = np.full(count, config.max_tilt)
        self.curvature = stats.curvature
        self.bend = np.zeros(count)
        self.bend_error = np.full(count, np.inf)
        self.arch = np.zeros(count)
        self.arch_error = np.full(count, np.inf)
        self.slope = stats.tilt
        self.diff = np.zeros(count)
        if noise is None or depth is None or not noise.diff_per_z2 > 0:
            return
        depth = np.asarray(depth, np.float32)
        mean_depth = _sum_by_label(stats.flat_labels, depth, count) / np.maximum(stats.n, 1)
        self.diff = noise.diff_rms(mean_depth).astype(np.float64)
        sigma_sq = self.diff ** 2 / 2.0
        samples = np.maximum(stats.n / config.noise_pixels, 1.0)
        spread = np.sqrt(np.maximum(stats.values[:, 1], 1e-12))
        self.tilt = np.minimum(
            config.max_tilt + config.tilt_sigmas * np.sqrt(sigma_sq / samples) / spread,
            max(config.max_tilt_noisy, config.max_tilt))
        self.curvature = np.divide(np.maximum(stats.values[:, 0] - sigma_sq, 0.0), stats.total,
                                   out=np.zeros(count), where=stats.total > 0)
        minor = np.stack([-stats.axes[:, 1], stats.axes[:, 0]], axis=1)
        self.bend, self.bend_error, self.arch, self.arch_error = _bending(
            stats.coords, stats.mean, stats.bounds, stats.n, config, sigma_sq, minor,
            stats.n * stats.cov[:, 2, 2])
        # the least-squares plane's normal of a narrow region turns towards its long axis when
        # the noise variance nears its width's variance; the regression of z on x, y does not
        self.slope = _regression_tilt(stats.cov)


def _regression_tilt(cov: np.ndarray) -> np.ndarray:
    """Return per (K, 3, 3) covariance the tilt [rad] of the regression z = a + g . (x, y)."""
    xy = cov[:, :2, :2]
    det = xy[:, 0, 0] * xy[:, 1, 1] - xy[:, 0, 1] ** 2
    safe = np.where(np.abs(det) > 1e-18, det, np.inf)
    gx = (xy[:, 1, 1] * cov[:, 0, 2] - xy[:, 0, 1] * cov[:, 1, 2]) / safe
    gy = (xy[:, 0, 0] * cov[:, 1, 2] - xy[:, 0, 1] * cov[:, 0, 2]) / safe
    return np.arctan(np.hypot(gx, gy))


def _shape_verdict(k: int, stats: _RegionStats, limits: _Limits,
                   config: RegionFilterConfig) -> str:
    """Return why label k + 1 fails a test before its outline ('' when it passes)."""
    if stats.values[k, 1] <= 1e-9 * max(stats.total[k], 1e-30):
        return 'degenerate'
    if stats.mean[k, 2] < config.min_height:
        return 'height'
    if max(stats.tilt[k], limits.slope[k]) > limits.tilt[k]:
        return 'tilt'
    if limits.curvature[k] > config.max_curvature:
        return 'curvature'
    if limits.bend[k] > config.max_bend and limits.bend[k] > config.bend_sigmas * \
            limits.bend_error[k]:
        return 'bent'
    if limits.arch[k] > config.max_arch and limits.arch[k] > config.arch_sigmas * \
            limits.arch_error[k]:
        return 'arched'
    return ''


class _Outlines:
    """The boundary pixels of every label, for its convex outline."""

    def __init__(self, planes: np.ndarray, labels: np.ndarray, count: int) -> None:
        flat_labels = labels.ravel()
        rim = np.flatnonzero(_boundary(labels))
        rim, self.bounds = _sort_by_label(rim, flat_labels[rim], count)
        self.xy = planes[:2].reshape(2, -1)[:, rim].T.astype(np.float64)

    def hull(self, k: int) -> tuple:
        """
        Return the convex outline of label k + 1: ((V,) hull rows or None, (M, 2) points [m]).

        The rows index the label's boundary points, counter-clockwise (_convex_hull); None when
        the hull has no area.
        """
        outline_xy = self.xy[self.bounds[k]:self.bounds[k + 1]]
        rows = _convex_hull(np.ascontiguousarray(outline_xy))
        return (rows if len(rows) else None), outline_xy


def _polygon_area(polygon: np.ndarray) -> float:
    """Return the area [m^2] of a simple polygon (V, 2) given counter-clockwise [m]."""
    x, y = polygon[:, 0], polygon[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))


@kernel
def _turn(points, a, b, c):
    """Return the cross product of b - a and c - a of rows a, b, c of points (M, 2)."""
    return ((points[b, 0] - points[a, 0]) * (points[c, 1] - points[a, 1])
            - (points[b, 1] - points[a, 1]) * (points[c, 0] - points[a, 0]))


@kernel
def _convex_hull(points):
    """
    Return the (V,) int64 rows of points (M, 2) on their convex hull, counter-clockwise.

    Andrew's monotone chain: from the lowest x (the lowest y among equal x), points on an edge
    left out; empty when fewer than three rows span a positive area.
    """
    count = points.shape[0]
    if count < 3:
        return np.empty(0, np.int64)
    order = np.argsort(points[:, 1], kind='mergesort')
    order = order[np.argsort(points[order, 0], kind='mergesort')]
    chain = np.empty(2 * count, np.int64)
    size = 0
    for t in range(count):
        while size >= 2 and _turn(points, chain[size - 2], chain[size - 1], order[t]) <= 0:
            size -= 1
        chain[size] = order[t]
        size += 1
    lower = size + 1
    for t in range(count - 2, -1, -1):
        while size >= lower and _turn(points, chain[size - 2], chain[size - 1], order[t]) <= 0:
            size -= 1
        chain[size] = order[t]
        size += 1
    size -= 1  # the chain ends where it began
    if size < 3:
        return np.empty(0, np.int64)
    return chain[:size].copy()


def surround_numpy(labels, depth, planes, members, bounds, mean, slope_x, slope_y, gate, rise,
                   pitch, tested, radius: int) -> np.ndarray:
    """
    Return (K, 4) per label how its surroundings continue: the numpy version of _surround.

    labels: (H, W) int32, 0 = none; depth: (H, W) optical z [m], 0 where no point; planes:
    (3, H, W) float32 world x, y, z [m]; members, bounds: the labels' flat pixels sorted by
    label and the (K + 1,) segment starts; mean (K, 3), slope_x, slope_y (K,): each label's
    plane z = mean_z + slope . (xy - mean_xy); gate (K,) [m], rise [1] and pitch [1] (grid
    spacing per optical depth): a pixel s steps out continues the surface of a neighbour it
    differs from in height by at most gate + rise times their horizontal distance when it lies
    within gate + rise times s grid spacings of the plane (a wall drops faster than it runs);
    tested (K,) bool; radius [grid pixels]. Per tested label: the valid
    pixels 8-adjacent to it (its perimeter), those of them that continue it, then every pixel
    reached from it through continuing 8-neighbour steps within radius steps, and the sum of
    their depths below its plane [m] (plane height - z).
    """
    height, width = labels.shape
    count = len(tested)
    out = np.zeros((count, 4))
    x, y, z = (np.asarray(planes[i], np.float64) for i in range(3))
    valid = np.asarray(depth) > 0
    shifts = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]

    def shifted(a, dr, dc, fill):
        """Return b with b[r, c] = a[r - dr, c - dc] (fill outside)."""
        b = np.full(a.shape, fill, dtype=a.dtype)
        b[max(dr, 0):height + min(dr, 0), max(dc, 0):width + min(dc, 0)] = \
            a[max(-dr, 0):height + min(-dr, 0), max(-dc, 0):width + min(-dc, 0)]
        return b

    for k in np.flatnonzero(tested):
        inside = np.zeros(labels.shape, bool)
        inside.flat[members[bounds[k]:bounds[k + 1]]] = True
        candidate = valid & ~inside
        perimeter = np.zeros(labels.shape, bool)
        for dr, dc in shifts:
            perimeter |= shifted(inside, dr, dc, False)
        perimeter &= candidate
        reached, frontier = inside.copy(), inside.copy()
        total = 0.0
        below = mean[k, 2] + slope_x[k] * (x - mean[k, 0]) + slope_y[k] * (y - mean[k, 1]) - z
        spacing = pitch * np.asarray(depth, np.float64)
        for step in range(1, int(radius) + 1):
            new = np.zeros(labels.shape, bool)
            for dr, dc in shifts:
                run = np.hypot(x - shifted(x, dr, dc, np.nan), y - shifted(y, dr, dc, np.nan))
                near = ((np.abs(z - shifted(z, dr, dc, np.nan)) <= gate[k] + rise * run)
                        & (run >= _MIN_RUN * spacing))
                new |= shifted(frontier, dr, dc, False) & near
            new &= candidate & ~reached & (np.abs(below) <= gate[k] + rise * step * spacing)
            if step == 1:
                out[k, 1] = np.count_nonzero(new & perimeter)
            total += float(np.sum(below[new]))
            out[k, 2] += np.count_nonzero(new)
            reached |= new
            frontier = new
        out[k, 0] = np.count_nonzero(perimeter)
        out[k, 3] = total
    return out


def load_kernels() -> None:
    """
    Compile (or load from numba's cache) the kernels a warm-up frame leaves out.

    The surround test runs only on regions too small for their own bending test, which the
    pipeline's synthetic warm-up frame does not have, nor two pieces of one plane.
    """
    one, indices = np.zeros(1), np.ones(1, np.int64)
    labels = np.zeros((2, 2), np.int32)
    _surround(labels, np.zeros((2, 2), np.float32), np.zeros((3, 2, 2), np.float32),
              np.zeros(1, np.int64), np.zeros(2, np.int64), np.zeros((1, 3)), one, one, one,
              0.0, 1.0, np.zeros(1, bool), 1)
    # The merges across bands and the held shares run only where two pieces of a plane meet.
    _band_counts(labels, np.zeros((2, 2), bool), np.zeros((3, 4), np.float32),
                 np.zeros((1, 3)), one, one, one, indices, indices, 1)
    _arch(np.zeros((1, 6)), np.zeros((1, 6, 6)), np.zeros((1, 6)), np.zeros((1, 2)), one, one,
          4.0)
    _held_shares(np.zeros(1, np.int64), np.zeros(2, np.int64), np.zeros((3, 2), order='F'),
                 np.zeros((2, 3), order='F'), one, one, one, np.zeros(0, np.int64),
                 np.zeros(0, np.int64))


@kernel
def _surround(labels, depth, planes, members, bounds, mean, slope_x, slope_y, gate, rise,
              pitch, tested, radius):
    """Compute surround_numpy by a breadth-first search from each label's edge pixels."""
    height, width = labels.shape
    count = len(tested)
    out = np.zeros((count, 4))
    seen = np.zeros((height, width), np.int32)
    adjacent = np.zeros((height, width), np.int32)
    frontier = np.empty(height * width, np.int64)
    following = np.empty(height * width, np.int64)
    for k in range(count):
        if not tested[k]:
            continue
        label = k + 1
        size = 0
        for p in range(bounds[k], bounds[k + 1]):
            f = members[p]
            r, c = f // width, f % width
            edge = False
            for dr in range(-1, 2):
                for dc in range(-1, 2):
                    rr, cc = r + dr, c + dc
                    if 0 <= rr < height and 0 <= cc < width and labels[rr, cc] != label:
                        edge = True
            if edge:
                frontier[size] = f
                size += 1
        for step in range(1, radius + 1):
            grown = 0
            for i in range(size):
                f = frontier[i]
                r, c = f // width, f % width
                xq, yq, zq = planes[0, r, c], planes[1, r, c], planes[2, r, c]
                for dr in range(-1, 2):
                    for dc in range(-1, 2):
                        rr, cc = r + dr, c + dc
                        if (dr == 0 and dc == 0) or not (0 <= rr < height and 0 <= cc < width):
                            continue
                        if labels[rr, cc] == label or depth[rr, cc] <= 0:
                            continue
                        if step == 1 and adjacent[rr, cc] != label:
                            adjacent[rr, cc] = label
                            out[k, 0] += 1.0
                        if seen[rr, cc] == label:
                            continue
                        x = np.float64(planes[0, rr, cc])
                        y = np.float64(planes[1, rr, cc])
                        z = np.float64(planes[2, rr, cc])
                        run = math.hypot(x - xq, y - yq)
                        spacing = pitch * depth[rr, cc]
                        if abs(z - zq) > gate[k] + rise * run or run < _MIN_RUN * spacing:
                            continue
                        below = (mean[k, 2] + slope_x[k] * (x - mean[k, 0])
                                 + slope_y[k] * (y - mean[k, 1]) - z)
                        if abs(below) > gate[k] + rise * step * spacing:
                            continue
                        seen[rr, cc] = label
                        following[grown] = rr * width + cc
                        grown += 1
                        if step == 1:
                            out[k, 1] += 1.0
                        out[k, 2] += 1.0
                        out[k, 3] += below
            frontier, following = following, frontier
            size = grown
    return out
