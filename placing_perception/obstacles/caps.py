# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Region caps and the frame's noise ratio (region_caps_and_noise).

The height each pixel of an accepted region may raise, the plane under it, and how much more
the surfaces scatter than the neighbour differences predict; compiled, each with a numpy twin
(switch.NUMPY_ONLY runs the twins).
"""

from __future__ import annotations

import functools

import numpy as np
from placing_perception.jit import kernel
from placing_perception.obstacles import switch
from placing_perception.obstacles.config import ObstacleConfig
from placing_perception.regions.labels import _label_sums
from placing_perception.regions.trim import (_group_median_deviation, _median_by_owner,
                                             group_median_numpy)
from scipy.ndimage import uniform_filter

__all__ = ['region_caps', 'region_caps_and_noise', 'region_caps_and_noise_numpy',
           'plane_fits_numpy', 'plane_heights_numpy', 'owned_residuals_numpy',
           'nearest_owner_numpy']


def region_caps(planes, mask, regions, point_index=None, depth=None, noise=None,
                config: ObstacleConfig | None = None, smoothing: int = 5) -> np.ndarray:
    """Return the (H, W) float32 caps of region_caps_and_noise (its first value)."""
    return region_caps_and_noise(planes, mask, regions, depth, noise, config, smoothing)[0]


def region_caps_and_noise(planes, mask, regions, depth=None, noise=None,
                          config: ObstacleConfig | None = None, smoothing: int = 5
                          ) -> tuple[np.ndarray, float, np.ndarray]:
    """
    Return the (H, W) float32 highest obstacle height each pixel may raise [m] (inf: any).

    Also returned: the (H, W) float32 plane height under each capped pixel [m] (-inf
    elsewhere; estimate_obstacles raises a capped point measured below its plane to it), and
    the frame's noise ratio [1], the median over regions of at least
    _RATIO_POINTS points of their robust residual spread over the noise the neighbour
    differences predict at their depth (at least 1; 1 without depth and noise): spatially
    correlated noise makes neighbours differ less than the surface scatters.

    planes: (3, H, W) world points [m]; mask: (H, W) bool; regions: placing_common Regions
    whose point_indices index the masked points in row-major order. A region's pixel gets
    the region's least-squares plane at the pixel, plus region_margin, plus the pixel's
    residual to that plane averaged over a smoothing x smoothing window of the region's pixels
    when it is positive, or config.cap_sigmas standard errors of the plane's height at the
    pixel when that is more: the noise of one point averages out, a bump or a dome of a soft
    top wider than the window stays covered, and so does a rim under which a small region's
    plane tilts; with depth ((H, W) optical z [m]) and the frame's
    NoiseEstimate, pixels whose window mean rises above the plane by more than two standard
    errors of the noise get no cap (the region is not level there). Compiled passes
    (_absorb_near, _window_means, _cap_levels) compute region_caps_and_noise_numpy's values.
    """
    if switch.NUMPY_ONLY or np.asarray(planes).dtype != np.float32:
        return region_caps_and_noise_numpy(planes, mask, regions, depth, noise, config,
                                           smoothing)
    config = config if config is not None else ObstacleConfig()
    mask = np.ascontiguousarray(mask, bool)
    owner = _region_owner(mask, regions)
    if not owner.any():
        return (np.full(mask.shape, np.inf, np.float32), 1.0,
                np.full(mask.shape, -np.inf, np.float32))
    coords = np.ascontiguousarray(planes, np.float32).reshape(3, -1)
    x, y, z = coords
    count = len(regions)
    moments, origin = _label_sums(coords, owner, count)
    sums = np.vstack([np.zeros((1, moments.shape[1])), moments])
    n, su, sv, sw, suu, suv, suw, svv, svw = sums.T[:9]
    coefs = _solve_planes(n, su, sv, sw, suu, suv, svv, suw, svw, origin)
    inverse = _normal_inverses(n, su, sv, suu, suv, svv)
    residual, owned = _owned_residuals(owner, x, y, z, coefs)
    spread = np.zeros(count + 1)
    spread[1:] = 1.4826 * _median_by_owner(residual, owned - 1, count)
    if config.absorb_pixels >= 1:
        _absorb_near(owner, mask, x, y, z, coefs, spread,
                     _window_offsets(int(config.absorb_pixels)), float(config.absorb_sigmas))
    ratio = 1.0
    if noise is not None and depth is not None and noise.diff_per_z2 > 0:
        sizes, depth_sum = _owner_depths(owner, np.ascontiguousarray(depth).ravel(), count)
        ratio = _ratio_from_sums(sizes, depth_sum, spread, noise)
    pixel, plane, local, window = _window_means(owner.reshape(mask.shape), x, y, z, coefs,
                                                int(smoothing))
    who = owner[pixel]
    noisy = noise is not None and depth is not None
    bound = np.zeros(0)
    if noisy:
        middle, deviation = _group_median_deviation(np.ascontiguousarray(local, np.float64),
                                                    (who - 1).astype(np.int64), count)
        bound = np.zeros(count + 1)
        bound[1:] = 1.4826 * deviation
    depth_flat = (np.ascontiguousarray(depth, np.float32).ravel() if noisy
                  else np.zeros(1, np.float32))
    constants = np.array([config.region_margin, float(np.float32(noise.diff_per_z2))
                          if noisy else 0.0, float(smoothing), config.cap_sigmas,
                          origin[0], origin[1]])
    cap, level = _cap_levels(mask.shape, pixel, who, plane, local, window, depth_flat, bound,
                             noisy, constants, x, y, inverse, spread)
    return cap, ratio, level


def _region_owner(mask: np.ndarray, regions) -> np.ndarray:
    """Return (H * W,) int64 region number 1..K per pixel (0: none) of region_caps_and_noise."""
    pixels = np.flatnonzero(mask.ravel())
    owner = np.zeros(mask.size, np.int64)
    for number, region in enumerate(regions, start=1):
        owner[pixels[np.asarray(region.point_indices, np.int64)]] = number
    return owner


def _ratio_from_sums(sizes: np.ndarray, depth_sum: np.ndarray, spread: np.ndarray,
                     noise) -> float:
    """Return _noise_ratio's ratio from per owner 0..K point counts and depth sums."""
    big = np.flatnonzero(sizes >= _RATIO_POINTS)
    big = big[big > 0]
    if len(big) == 0:
        return 1.0
    expected = noise.diff_rms(depth_sum[big] / sizes[big]).astype(np.float64) / np.sqrt(2.0)
    return float(max(np.median(spread[big] / np.maximum(expected, 1e-9)), 1.0))


@kernel
def _absorb_near(owner, mask, x, y, z, coefs, spread, offsets, sigmas):
    """
    Compute _absorb_numpy's joins in place on the (H * W,) owner (compiled).

    The nearest owned pixel (offsets in order) of every valid unowned pixel is found on the
    owner as it was, then the pixels within sigmas x spread of that owner's plane join it.
    Only pixels with an owned pixel in the square that holds the offsets are searched: a
    running count of the owned pixels per column over the square's rows, summed along the row.
    """
    height, width = mask.shape
    radius = 0
    for m in range(offsets.shape[0]):
        radius = max(radius, abs(offsets[m, 0]), abs(offsets[m, 1]))
    chosen = np.empty(height * width, np.int64)
    nearest = np.empty(height * width, np.int64)
    column = np.zeros(width, np.int64)  # owned pixels of rows r - radius .. r + radius
    line = np.zeros(width + 1, np.int64)  # their running sum along the row
    for rr in range(min(radius, height)):
        for c in range(width):
            column[c] += owner[rr * width + c] > 0
    found = 0
    for r in range(height):
        enter, leave = r + radius, r - radius - 1
        for c in range(width):
            if enter < height:
                column[c] += owner[enter * width + c] > 0
            if leave >= 0:
                column[c] -= owner[leave * width + c] > 0
            line[c + 1] = line[c] + column[c]
        for c in range(width):
            p = r * width + c
            if not mask[r, c] or owner[p] != 0:
                continue
            if line[min(c + radius + 1, width)] == line[max(c - radius, 0)]:
                continue
            for m in range(offsets.shape[0]):
                rr, cc = r + offsets[m, 0], c + offsets[m, 1]
                if 0 <= rr < height and 0 <= cc < width and owner[rr * width + cc] > 0:
                    k = owner[rr * width + cc]
                    off = abs(np.float64(z[p]) - coefs[k, 0] - coefs[k, 1] * np.float64(x[p])
                              - coefs[k, 2] * np.float64(y[p]))
                    if off <= sigmas * spread[k]:
                        chosen[found] = p
                        nearest[found] = k
                        found += 1
                    break
    for m in range(found):
        owner[chosen[m]] = nearest[m]


@kernel
def _owner_depths(owner, depth, count):
    """Return per owner 0..count the point count and the float64 depth sum (np.bincount's)."""
    sizes = np.zeros(count + 1, np.int64)
    sums = np.zeros(count + 1, np.float64)
    for p in range(len(owner)):
        k = owner[p]
        sizes[k] += 1
        sums[k] += np.float64(depth[p])
    return sizes, sums


@kernel
def _window_means(owner, x, y, z, coefs, size):
    """
    Return per owned pixel (row-major): its flat index, plane height, window mean residual.

    Last its window's share of owned pixels: scipy's uniform_filter (mode 'constant', its
    running sums along the rows, then along the columns) of the residual z - plane (0 where
    unowned) and of the owned mask, row by row; float64, as region_caps_and_noise_numpy.
    """
    height, width = owner.shape
    before = size // 2
    owned = 0
    for r in range(height):
        for c in range(width):
            if owner[r, c] > 0:
                owned += 1
    pixel = np.empty(owned, np.int64)
    plane = np.empty(owned, np.float64)
    local = np.empty(owned, np.float64)
    window = np.empty(owned, np.float64)
    residual = np.zeros((height, width), np.float64)
    for r in range(height):
        for c in range(width):
            k = owner[r, c]
            if k > 0:
                p = r * width + c
                height_at = coefs[k, 0] + coefs[k, 1] * np.float64(x[p]) \
                    + coefs[k, 2] * np.float64(y[p])
                residual[r, c] = np.float64(z[p]) - height_at
    column_sum = np.zeros(width, np.float64)
    column_count = np.zeros(width, np.float64)
    row_sum = np.empty(width, np.float64)
    row_count = np.empty(width, np.float64)
    line_sum = np.empty(width + size - 1, np.float64)
    line_count = np.empty(width + size - 1, np.float64)
    m = 0
    for r in range(height):
        for c in range(width):
            if r == 0:
                total = 0.0
                members = 0.0
                for t in range(size):
                    rr = t - before
                    if 0 <= rr < height:
                        total += residual[rr, c]
                        members += 1.0 if owner[rr, c] > 0 else 0.0
                    else:
                        total += 0.0
                        members += 0.0
                column_sum[c], column_count[c] = total, members
            else:
                new, old = r + size - 1 - before, r - 1 - before
                new_sum = residual[new, c] if new < height else 0.0
                old_sum = residual[old, c] if old >= 0 else 0.0
                new_count = (1.0 if owner[new, c] > 0 else 0.0) if new < height else 0.0
                old_count = (1.0 if owner[old, c] > 0 else 0.0) if old >= 0 else 0.0
                column_sum[c] += new_sum - old_sum
                column_count[c] += new_count - old_count
            row_sum[c] = column_sum[c] / size
            row_count[c] = column_count[c] / size
            if size == 1:  # scipy leaves an axis of size 1 as it is
                row_sum[c] = residual[r, c]
                row_count[c] = 1.0 if owner[r, c] > 0 else 0.0
        for t in range(width + size - 1):
            cc = t - before
            inside = 0 <= cc < width
            line_sum[t] = row_sum[cc] if inside else 0.0
            line_count[t] = row_count[cc] if inside else 0.0
        total = 0.0
        members = 0.0
        for t in range(size):
            total += line_sum[t]
            members += line_count[t]
        for c in range(width):
            if c > 0:
                total += line_sum[c + size - 1] - line_sum[c - 1]
                members += line_count[c + size - 1] - line_count[c - 1]
            k = owner[r, c]
            if k > 0:
                mean_sum, mean_count = total / size, members / size
                if size == 1:
                    mean_sum, mean_count = row_sum[c], row_count[c]
                pixel[m] = r * width + c
                plane[m] = coefs[k, 0] + coefs[k, 1] * np.float64(x[pixel[m]]) \
                    + coefs[k, 2] * np.float64(y[pixel[m]])
                local[m] = mean_sum / max(mean_count, 1e-12)
                window[m] = mean_count
                m += 1
    return pixel, plane, local, window


@kernel
def _cap_levels(shape, pixel, who, plane, local, window, depth, spread, noisy, constants,
                x, y, inverse, residual_spread):
    """
    Return region_caps_and_noise_numpy's (H, W) float32 caps and plane levels (compiled).

    constants: region_margin [m], the noise's float32 diff_per_z2 [1/m], the window size,
    cap_sigmas [1], the x and y [m] of the origin of the plane fits' sums; inverse: (K + 1,
    3, 3) _normal_inverses; residual_spread: (K + 1,) the regions' robust residual spreads.
    """
    cap = np.full(shape, np.inf, np.float32).ravel()
    level = np.full(shape, -np.inf, np.float32).ravel()
    margin, per_z2, size = constants[0], np.float32(constants[1]), constants[2]
    sigmas, origin_x, origin_y = constants[3], constants[4], constants[5]
    for m in range(len(pixel)):
        p = pixel[m]
        k = who[m]
        rise = max(local[m], 0.0)
        if sigmas > 0:
            u, v = np.float64(x[p]) - origin_x, np.float64(y[p]) - origin_y
            g = inverse[k]
            leverage = (g[0, 0] + g[0, 1] * u + g[0, 2] * v) \
                + (g[1, 0] + g[1, 1] * u + g[1, 2] * v) * u \
                + (g[2, 0] + g[2, 1] * u + g[2, 2] * v) * v
            rise = max(rise, sigmas * residual_spread[k] * np.sqrt(max(leverage, 0.0)))
        value = np.float32(plane[m] + margin + rise)
        if noisy:
            d = depth[p]
            sigma = np.float64(per_z2 * d * d) / np.sqrt(2.0)
            error = sigma * np.sqrt(4.0 / max(window[m] * size * size, 1.0))
            if local[m] > max(2.0 * error, 3.0 * spread[who[m]]):
                value = np.float32(np.inf)
        cap[p] = value
        if np.isfinite(value):
            level[p] = np.float32(plane[m])
    return cap.reshape(shape), level.reshape(shape)


def region_caps_and_noise_numpy(planes, mask, regions, depth=None, noise=None,
                                config: ObstacleConfig | None = None, smoothing: int = 5
                                ) -> tuple[np.ndarray, float, np.ndarray]:
    """
    Compute region_caps_and_noise with numpy (its reference in the tests).

    Arguments and results as region_caps_and_noise.
    """
    config = config if config is not None else ObstacleConfig()
    mask = np.asarray(mask, bool)
    cap = np.full(mask.shape, np.inf, np.float32)
    pixels = np.flatnonzero(mask.ravel())
    # float32 views: every use takes them into float64 arithmetic, converted exactly
    x, y, z = (planes[i].ravel() for i in range(3))
    owner = np.zeros(mask.size, np.int64)
    for number, region in enumerate(regions, start=1):
        owner[pixels[np.asarray(region.point_indices, np.int64)]] = number
    if not owner.any():
        return cap, 1.0, np.full(mask.shape, -np.inf, np.float32)
    sums, origin = _plane_sums_numpy(owner, x, y, z, len(regions))
    coefs = _solve_planes(*sums, origin)
    n, su, sv, _, suu, suv, svv, _, _ = sums
    inverse = _normal_inverses(n, su, sv, suu, suv, svv)
    residual_spread = _absorb_numpy(owner, mask, x, y, z, coefs, config)
    ratio = _noise_ratio(owner, residual_spread, depth, noise)
    member = (owner > 0).astype(np.float64)
    plane, residual = plane_heights_numpy(owner, x, y, z, coefs)
    shape = mask.shape
    total = uniform_filter(residual.reshape(shape), smoothing, mode='constant')
    count = uniform_filter(member.reshape(shape), smoothing, mode='constant')
    inside = member.reshape(shape) > 0
    count_inside = count[inside]
    local_inside = total[inside] / np.maximum(count_inside, 1e-12)
    plane_inside = plane.reshape(shape)[inside]
    owner_inside = owner.reshape(shape)[inside]
    rise = np.maximum(local_inside, 0.0)
    if config.cap_sigmas > 0:
        u = x.reshape(shape)[inside] - origin[0]
        v = y.reshape(shape)[inside] - origin[1]
        g = inverse[owner_inside]
        leverage = (g[:, 0, 0] + g[:, 0, 1] * u + g[:, 0, 2] * v) \
            + (g[:, 1, 0] + g[:, 1, 1] * u + g[:, 1, 2] * v) * u \
            + (g[:, 2, 0] + g[:, 2, 1] * u + g[:, 2, 2] * v) * v
        rise = np.maximum(rise, config.cap_sigmas * residual_spread[owner_inside]
                          * np.sqrt(np.maximum(leverage, 0.0)))
    cap[inside] = plane_inside + config.region_margin + rise
    if noise is not None and depth is not None:
        # where the region rises above its plane by more than the window mean's noise (two
        # standard errors), it is not level there (a ramp's foot, a bump): no cap
        sigma = noise.diff_rms(np.asarray(depth)[inside]).astype(np.float64) / np.sqrt(2.0)
        error = sigma * np.sqrt(4.0 / np.maximum(count_inside * smoothing * smoothing, 1.0))
        # spatially correlated noise moves window means more than independent samples would:
        # the region's own spread of its window means (robust: 1.4826 x their median
        # absolute deviation) bounds what its noise explains
        spread = _robust_spread(local_inside, owner_inside, len(regions), group_median_numpy)
        bound = np.maximum(2.0 * error, 3.0 * spread[owner_inside])
        cap[inside] = np.where(local_inside > bound, np.float32(np.inf), cap[inside])
    level = np.full(mask.shape, -np.inf, np.float32)
    level[inside] = np.where(np.isfinite(cap[inside]), plane_inside, np.float32(-np.inf))
    return cap, ratio, level


_RATIO_POINTS = 200


def _plane_fits(owner: np.ndarray, x, y, z, count: int) -> np.ndarray:
    """
    Return (count + 1, 3) least-squares planes z = c0 + c1 x + c2 y per owner 1..count.

    owner: (N,) int (0: none); x, y, z: (N,) float [m]. From the owners' moments, about
    the first owned point (row 0 stays zero), summed in one compiled pass (regions' per-label
    moments, plane_fits_numpy's sums in its order).
    """
    if switch.NUMPY_ONLY:
        return plane_fits_numpy(owner, x, y, z, count)
    moments, origin = _label_sums(np.stack([x, y, z]), np.ascontiguousarray(owner, np.int64),
                                  int(count))
    sums = np.vstack([np.zeros((1, moments.shape[1])), moments])
    n, su, sv, sw, suu, suv, suw, svv, svw = sums.T[:9]
    return _solve_planes(n, su, sv, sw, suu, suv, svv, suw, svw, origin)


def _solve_planes(n, su, sv, sw, suu, suv, svv, suw, svw, origin) -> np.ndarray:
    """Return _plane_fits' (K + 1, 3) planes from the per-owner sums about origin (3,)."""
    normal = _normal_matrices(n, su, sv, suu, suv, svv)
    rhs = np.stack([sw, suw, svw], axis=1)
    rhs[n < 3] = 0.0
    local = np.linalg.solve(normal, rhs[:, :, None])[:, :, 0]
    coefs = np.stack([local[:, 0] + origin[2] - local[:, 1] * origin[0]
                      - local[:, 2] * origin[1], local[:, 1], local[:, 2]], axis=1)
    coefs[0] = 0.0
    return coefs


def _normal_inverses(n, su, sv, suu, suv, svv) -> np.ndarray:
    """
    Return (K + 1, 3, 3) the inverse normal matrices of _solve_planes' fits.

    x0^T inverse x0 with x0 = (1, u, v), (u, v) a point's x, y about the sums' origin [m], is
    the leverage of the fit at the point: its height's variance over the residuals'.
    """
    inverse = np.linalg.inv(_normal_matrices(n, su, sv, suu, suv, svv))
    inverse[n < 3] = 0.0
    return inverse


def _normal_matrices(n, su, sv, suu, suv, svv) -> np.ndarray:
    """Return (K + 1, 3, 3) the fits' normal matrices X^T X (identity below 3 points)."""
    normal = np.empty((len(n), 3, 3))
    normal[:, 0] = np.stack([n, su, sv], axis=1)
    normal[:, 1] = np.stack([su, suu, suv], axis=1)
    normal[:, 2] = np.stack([sv, suv, svv], axis=1)
    normal += np.eye(3) * 1e-12
    normal[n < 3] = np.eye(3)
    return normal


def plane_fits_numpy(owner: np.ndarray, x, y, z, count: int) -> np.ndarray:
    """Compute _plane_fits with numpy bincounts (its reference in the tests)."""
    sums, origin = _plane_sums_numpy(owner, x, y, z, count)
    return _solve_planes(*sums, origin)


def _plane_sums_numpy(owner: np.ndarray, x, y, z, count: int) -> tuple:
    """Return plane_fits_numpy's per-owner sums (n, su, sv, sw, suu, ..., svw) and origin."""
    chosen = np.flatnonzero(owner)
    who = owner[chosen]
    origin = np.array([x[chosen[0]], y[chosen[0]], z[chosen[0]]], np.float64)
    u, v, w = (np.asarray(a[chosen], np.float64) - o for a, o in zip((x, y, z), origin))

    def total(weights=None):
        return np.bincount(who, weights=weights, minlength=count + 1)

    n = total().astype(np.float64)
    return (n, total(u), total(v), total(w), total(u * u), total(u * v), total(v * v),
            total(u * w), total(v * w)), origin


def _noise_ratio(owner: np.ndarray, spread: np.ndarray, depth, noise) -> float:
    """Return the frame's noise ratio (see region_caps_and_noise)."""
    if noise is None or depth is None or not noise.diff_per_z2 > 0:
        return 1.0
    count = len(spread) - 1
    sizes = np.bincount(owner, minlength=count + 1)
    depth_sum = np.bincount(owner, weights=np.asarray(depth, np.float64).ravel(),
                            minlength=count + 1)
    big = np.flatnonzero(sizes >= _RATIO_POINTS)
    big = big[big > 0]
    if len(big) == 0:
        return 1.0
    expected = noise.diff_rms(depth_sum[big] / sizes[big]).astype(np.float64) / np.sqrt(2.0)
    return float(max(np.median(spread[big] / np.maximum(expected, 1e-9)), 1.0))


def _absorb_numpy(owner: np.ndarray, mask: np.ndarray, x, y, z, coefs: np.ndarray,
                  config: ObstacleConfig) -> np.ndarray:
    """
    Give the valid pixels near a region that its noise explains to that region (in place).

    Return per region number the robust residual spread of its plane [m] (0 for none).

    owner: (H * W,) region number per pixel (0: none); x, y, z: (H * W,) world points [m];
    coefs: (K + 1, 3) plane z = c0 + c1 x + c2 y per region number. A pixel outside every
    region joins the region of its nearest region pixel when that is at most absorb_pixels
    away and the pixel lies within absorb_sigmas robust residual spreads (1.4826 x the
    median |residual|, all of the noise, spatially correlated or not) of the region's plane:
    HoPE's normal gate leaves a level surface's noisiest points out, and on their own they
    would raise their cells by the noise.
    """
    shape = mask.shape
    residual, owned = owned_residuals_numpy(owner, x, y, z, coefs)
    spread = 1.4826 * _robust_spread_median(residual, owned, len(coefs) - 1, group_median_numpy)
    if config.absorb_pixels < 1:
        return spread
    offsets = _window_offsets(int(config.absorb_pixels))
    near = nearest_owner_numpy(owner.reshape(shape), mask, offsets)
    chosen = np.flatnonzero((near > 0).ravel())
    nearest = near.ravel()[chosen]
    off = np.abs(z[chosen] - coefs[nearest, 0] - coefs[nearest, 1] * x[chosen]
                 - coefs[nearest, 2] * y[chosen])
    join = off <= config.absorb_sigmas * spread[nearest]
    owner[chosen[join]] = nearest[join]
    return spread


def plane_heights_numpy(owner: np.ndarray, x, y, z, coefs: np.ndarray) -> tuple:
    """
    Return (N,) the plane height c0 + c1 x + c2 y of every point's owner, and (N,) z - it.

    The residual is 0 where owner is 0; owner (N,) int, x, y, z (N,) [m], coefs (K + 1, 3).
    The numpy version of _window_means' plane heights and residuals.
    """
    plane = coefs[owner, 0] + coefs[owner, 1] * x + coefs[owner, 2] * y
    return plane, np.where(owner > 0, z - plane, 0.0)


def owned_residuals_numpy(owner: np.ndarray, x, y, z, coefs: np.ndarray) -> tuple:
    """
    Return (M,) |z - c0 - c1 x - c2 y| of the M owned points and (M,) their owners.

    In row-major order; owner (N,) int (0: none), x, y, z (N,) [m], coefs (K + 1, 3). The
    numpy version of _owned_residuals.
    """
    residual = np.abs(z - coefs[owner, 0] - coefs[owner, 1] * x - coefs[owner, 2] * y)
    inside = owner > 0
    return residual[inside], owner[inside]


@kernel
def _owned_residuals(owner, x, y, z, coefs):
    """Compute owned_residuals_numpy, compiled (float64 residuals, int64 owners)."""
    owned = 0
    for p in range(len(owner)):
        if owner[p] > 0:
            owned += 1
    residual = np.empty(owned, np.float64)
    who = np.empty(owned, np.int64)
    m = 0
    for p in range(len(owner)):
        k = owner[p]
        if k > 0:
            residual[m] = abs(z[p] - coefs[k, 0] - coefs[k, 1] * x[p] - coefs[k, 2] * y[p])
            who[m] = k
            m += 1
    return residual, who


@functools.lru_cache(maxsize=None)
def _window_offsets(radius: int) -> np.ndarray:
    """
    Return (M, 2) int64 offsets (du, dv) within radius, nearest first (then du, dv).

    One read-only array per radius (every frame asks for the same).
    """
    span = np.arange(-radius, radius + 1)
    du, dv = (a.ravel() for a in np.meshgrid(span, span, indexing='ij'))
    keep = (du * du + dv * dv <= radius * radius) & ((du != 0) | (dv != 0))
    du, dv = du[keep], dv[keep]
    order = np.lexsort((dv, du, du * du + dv * dv))
    offsets = np.ascontiguousarray(np.stack([du[order], dv[order]], axis=1), np.int64)
    offsets.flags.writeable = False
    return offsets


def nearest_owner_numpy(owner: np.ndarray, mask: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """
    Return (H, W) the owner of the nearest owned pixel of every valid unowned pixel (0: none).

    owner: (H, W) int region numbers (0: none); offsets: _window_offsets, searched in order.
    The numpy version of _absorb_near's search.
    """
    height, width = owner.shape
    out = np.zeros(owner.shape, np.int64)
    open_ = mask & (owner == 0)
    for du, dv in offsets.tolist():
        shifted = np.zeros(owner.shape, np.int64)
        rows = slice(max(-du, 0), height - max(du, 0))
        cols = slice(max(-dv, 0), width - max(dv, 0))
        shifted[rows, cols] = owner[max(du, 0):height + min(du, 0),
                                    max(dv, 0):width + min(dv, 0)]
        take = open_ & (out == 0) & (shifted > 0)
        out[take] = shifted[take]
    return out


def _robust_spread_median(values: np.ndarray, owner: np.ndarray, count: int,
                          median) -> np.ndarray:
    """Return per owner 0..count the median of values (0 when none; owners >= 1 used)."""
    out = np.zeros(count + 1)
    used = owner > 0
    out[1:] = median(values[used], owner[used] - 1, count)
    return out


def _robust_spread(values: np.ndarray, owner: np.ndarray, count: int, median) -> np.ndarray:
    """Return per owner 0..count 1.4826 x the median absolute deviation of its values."""
    center = _robust_spread_median(values, owner, count, median)
    return 1.4826 * _robust_spread_median(np.abs(values - center[owner]), owner, count,
                                          median)
