# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The shape tests of describe_regions.

Per-region statistics, the tilt and curvature limits with their noise allowance, the bending
and arch tests, and what surrounds a small region (_rounded); see the package's docstring.
"""

from __future__ import annotations

import math

import numpy as np
from placing_common.scene import Region
from placing_perception.jit import kernel
from placing_perception.normals import NoiseEstimate
from placing_perception.regions import switch
from placing_perception.regions.config import RegionFilterConfig
from placing_perception.regions.labels import _moments, _near_pairs, _sort_by_label, _sum_by_label
from placing_perception.regions.merge import _held_shares, held_shares_numpy

__all__ = ['arch_numpy', 'bending_sums_numpy', 'surround_numpy']


# a pixel that continues a surface lies at least this share of a grid spacing from its
# neighbour horizontally (a wall's pixels lie above one another)
_MIN_RUN = 0.5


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
    if switch.NUMPY_ONLY:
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
    arch, arch_error = (arch_numpy if switch.NUMPY_ONLY else _arch)(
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
        held[row] = (held_shares_numpy if switch.NUMPY_ONLY else _held_shares)(*arguments)[0]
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
    sums = (surround_numpy if switch.NUMPY_ONLY else _surround)(*arguments)
    adjacent, continued, reached, below = sums.T
    reached_safe = np.maximum(reached, 1.0)
    sigma = diff / np.sqrt(2.0)
    error = sigma * np.sqrt(config.noise_pixels / reached_safe)
    depth_below = below / reached_safe
    out = (tested & (adjacent > 0) & (continued >= config.surround_share * adjacent)
           & (depth_below > config.surround_sigmas * error)
           & (depth_below > config.surround_depth_sigmas * sigma))
    return out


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
    tilt = max(stats.tilt[k], limits.slope[k])
    if tilt > limits.tilt[k]:
        return 'tilt'
    if (config.slack_arch_sigmas > 0 and tilt > config.max_tilt and limits.arch[k] > 0
            and limits.arch[k] >= config.slack_arch_sigmas * limits.arch_error[k]):
        # the noise slack is for a level piece that the noise tilts; an off-centre cut of a
        # convex top (a ball's cap, a lying can's strip) is tilted and falls away across it
        return 'arched'
    if limits.curvature[k] > config.max_curvature:
        return 'curvature'
    if limits.bend[k] > config.max_bend and limits.bend[k] > config.bend_sigmas * \
            limits.bend_error[k]:
        return 'bent'
    if limits.arch[k] > config.max_arch and limits.arch[k] > config.arch_sigmas * \
            limits.arch_error[k]:
        return 'arched'
    return ''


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
