# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The support check's release height and point counts for many placements at once (compiled).

SupportChecker.check refuses a face when a vertex or an edge point has fewer than min_points
support points within radius at the face's release height (SupportChecker.release_height).
BatchSupport runs those two steps for N faces in one compiled pass over a bucket grid of the
support cloud, so that the search refuses such placements before their exact check (IK,
collisions, the descent). It never refuses a face the exact check would let pass:

- the release is computed twice, once from a slightly smaller footprint and neighbourhood and
  once from a slightly larger one (by `SLACK` [m]): where the two differ the face is passed on
  undecided (the exact check decides);
- the counts are taken within radius + `SLACK`, so they are never below the exact ones.

The centre-of-mass test is left to the exact check.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ['BatchSupport', 'SLACK', 'load_kernels', 'xy_bounds']

SLACK = 1e-9  # [m] see the module docstring


def xy_bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the (2,) lowest and highest x, y of points (P, >= 2) [m]; zeros for no points.

    Column by column: numpy 2.2's axis-0 reduction of a (P, 2) or (P, 3) array is about ten
    times slower.
    """
    if not len(points):
        return np.zeros(2), np.zeros(2)
    return (np.array([points[:, 0].min(), points[:, 1].min()]),
            np.array([points[:, 0].max(), points[:, 1].max()]))


class BatchSupport:
    """
    Bucket grid of one scene's support points (P, 3) world frame [m].

    radius: the support radius r [m] (the buckets' width); min_points, edge_spacing,
    vertex_band: as SupportConfig.
    """

    def __init__(self, points: np.ndarray, radius: float, min_points: int, edge_spacing: float,
                 vertex_band: float) -> None:
        """Initialise; see the class docstring."""
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        self.radius = float(radius)
        self.min_points = int(min_points)
        self.edge_spacing = float(edge_spacing)
        self.vertex_band = float(vertex_band)
        self.low, high = xy_bounds(points)
        span = high - self.low
        self.shape = tuple(int(v) for v in np.floor(span / self.radius).astype(np.int64) + 1)
        self.points, self.starts = _bucket(points, self.low, self.radius, self.shape[0],
                                           self.shape[1])
        self._flags = None

    def under(self, face_xy: np.ndarray, surface_z: float, band: float) -> np.ndarray:
        """
        Return the points (M, 3) within band [m] of surface_z [m] that lie under a face.

        face_xy: (K, 2) convex polygon, either winding (world xy [m]); a point on its boundary
        (within 1e-12 m^2 of cross product) counts, as in the exact support check.
        """
        face = np.ascontiguousarray(face_xy, dtype=np.float64)
        if not len(self.points) or not len(face):
            return np.zeros((0, 3))
        return self.points[_rows_under(self.points, self.starts, self.low, self.radius,
                                       self.shape[0], self.shape[1], face, float(surface_z),
                                       float(band))]

    def carried_level(self, face_xy: np.ndarray, surface_z: float, reach: float) -> float:
        """
        Return the highest level [m] that min_points points within radius carry under a face.

        The points within reach of surface_z under face_xy (K, 2) count (BatchSupport.under);
        the level is the largest z of one of them with min_points - 1 others at least as high
        within radius horizontally (-inf: none): SupportChecker.release_height's level.
        """
        face = np.ascontiguousarray(face_xy, dtype=np.float64)
        if len(self.points) < self.min_points or not len(face):
            return -np.inf
        if self._flags is None:
            self._flags = np.zeros(len(self.points), dtype=np.int8)
        return float(_carried(self.points, self.starts, self.low, self.radius, self.shape[0],
                              self.shape[1], face, float(surface_z), float(reach),
                              self.min_points, self._flags))

    def counts(self, tests: np.ndarray, surface_z: float) -> np.ndarray:
        """
        Return (T,) how many points support each test point (T, 3) at surface_z [m].

        Within radius in 3-D or, with vertex_band > 0, within radius horizontally and
        vertex_band of surface_z (and within hypot(radius, vertex_band) in 3-D): as the exact
        support check counts them.
        """
        tests = np.ascontiguousarray(tests, dtype=np.float64).reshape(-1, 3)
        out = np.zeros(len(tests), dtype=np.int64)
        if len(tests) and len(self.points):
            _count_near(self.points, self.starts, self.low, self.radius, self.shape[0],
                        self.shape[1], tests, self.vertex_band, float(surface_z), out)
        return out

    def check(self, faces_xy: np.ndarray, surface_z: float, reach: float) -> np.ndarray:
        """
        Return (N,) bool: False where the exact support check certainly refuses the face.

        faces_xy: (N, K, 2) world xy of N convex placement faces [m]; surface_z: the region's
        height [m]; reach: the release's band (SupportChecker.release_height) [m].
        """
        faces = np.ascontiguousarray(faces_xy, dtype=np.float64)
        out = np.ones(len(faces), dtype=np.bool_)
        if not len(faces) or not len(self.points):
            return out
        _batch_check(self.points, self.starts, self.low, self.radius, self.shape[0],
                     self.shape[1], faces, float(surface_z), float(reach), self.min_points,
                     self.edge_spacing, self.vertex_band, out)
        return out


@numba.njit(cache=True, nogil=True)
def _bucket(points, low, width, rows, cols):
    """
    Return the points (P, 3) ordered by cell, stably, and (rows cols + 1,) each cell's first row.

    Cell (i, j) = floor(((x, y) - low) / width), numbered i cols + j, holds the rows starts[c] ..
    starts[c + 1] - 1 of the result, in their order in points; every point lies in the grid.
    """
    count = rows * cols
    cells = np.empty(points.shape[0], np.int64)
    for p in range(points.shape[0]):
        i = np.int64(np.floor((points[p, 0] - low[0]) / width))
        j = np.int64(np.floor((points[p, 1] - low[1]) / width))
        cells[p] = i * cols + j
    starts = np.zeros(count + 1, np.int64)
    for p in range(cells.shape[0]):
        starts[cells[p] + 1] += 1
    for c in range(count):
        starts[c + 1] += starts[c]
    filled = starts[:-1].copy()
    ordered = np.empty((cells.shape[0], 3))
    for p in range(cells.shape[0]):
        row = filled[cells[p]]
        filled[cells[p]] += 1
        for axis in range(3):
            ordered[row, axis] = points[p, axis]
    return ordered, starts


def load_kernels() -> None:
    """Load the compiled kernel (from numba's cache, else compile it) before a search."""
    support = BatchSupport(np.zeros((3, 3)), 0.015, 3, 0.015, 0.0)
    support.check(np.zeros((1, 3, 2)), 0.0, 0.02)
    support.under(np.zeros((3, 2)), 0.0, 0.02)
    support.counts(np.zeros((2, 3)), 0.0)
    support.carried_level(np.zeros((3, 2)), 0.0, 0.02)


@numba.njit(cache=True, nogil=True)
def _inside(face, x, y, tolerance):
    """Whether (x, y) lies in the convex polygon face (K, 2), either winding, within tolerance."""
    count = face.shape[0]
    above = True
    below = True
    for k in range(count):
        ax, ay = face[k, 0], face[k, 1]
        bx, by = face[(k + 1) % count, 0], face[(k + 1) % count, 1]
        cross = (bx - ax) * (y - ay) - (by - ay) * (x - ax)
        above = above and cross >= -tolerance
        below = below and cross <= tolerance
    return above or below


@numba.njit(cache=True, nogil=True)
def _face_cells(face, low, width, rows, cols):
    """Return the cell rows i0..i1 and columns j0..j1 that face (K, 2)'s box reaches."""
    x_low, y_low = face[:, 0].min(), face[:, 1].min()
    x_high, y_high = face[:, 0].max(), face[:, 1].max()
    margin = 1e-6
    i0, i1 = _cell_range(0.5 * (x_low + x_high), low[0], width, rows,
                         0.5 * (x_high - x_low) + margin)
    j0, j1 = _cell_range(0.5 * (y_low + y_high), low[1], width, cols,
                         0.5 * (y_high - y_low) + margin)
    return i0, i1, j0, j1


@numba.njit(cache=True, nogil=True)
def _rows_under(points, starts, low, width, rows, cols, face, surface_z, band):
    """Return the rows (M,) of the points with |z - surface_z| <= band inside face (K, 2)."""
    i0, i1, j0, j1 = _face_cells(face, low, width, rows, cols)
    chosen = []
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            cell = i * cols + j
            for p in range(starts[cell], starts[cell + 1]):
                if (abs(points[p, 2] - surface_z) <= band
                        and _inside(face, points[p, 0], points[p, 1], 1e-12)):
                    chosen.append(p)
    out = np.empty(len(chosen), np.int64)
    for k in range(len(chosen)):
        out[k] = chosen[k]
    return out


@numba.njit(cache=True, nogil=True)
def _carried(points, starts, low, width, rows, cols, face, surface_z, reach, need, flags):
    """Return BatchSupport.carried_level's level; flags: (P,) int8 scratch, all zero."""
    candidates = _rows_under(points, starts, low, width, rows, cols, face, surface_z, reach)
    for p in candidates:
        flags[p] = 1
    level = -np.inf
    if len(candidates) >= need:
        heights = np.empty(len(candidates))
        for k in range(len(candidates)):
            heights[k] = points[candidates[k], 2]
        for k in np.argsort(-heights):
            if _carries(points, starts, low, width, rows, cols, candidates[k], need, flags, 1,
                        width):
                level = heights[k]
                break
    for p in candidates:
        flags[p] = 0
    return level


@numba.njit(cache=True, nogil=True)
def _count_near(points, starts, low, width, rows, cols, tests, band, surface_z, out):
    """Write BatchSupport.counts of tests (T, 3) into out (T,); the radius is width [m]."""
    radius = width
    reach = math.hypot(radius, band) if band > 0 else radius
    for t in range(tests.shape[0]):
        x, y, z = tests[t, 0], tests[t, 1], tests[t, 2]
        i0, i1 = _cell_range(x, low[0], width, rows, reach + 1e-6)
        j0, j1 = _cell_range(y, low[1], width, cols, reach + 1e-6)
        count = 0
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                cell = i * cols + j
                for p in range(starts[cell], starts[cell + 1]):
                    dx = points[p, 0] - x
                    dy = points[p, 1] - y
                    dz = points[p, 2] - z
                    if dx * dx + dy * dy + dz * dz > reach * reach:
                        continue
                    if band > 0 and not (math.hypot(dx, dy) <= radius
                                         and abs(points[p, 2] - surface_z) <= band):
                        continue
                    count += 1
        out[t] = count


@numba.njit(cache=True, nogil=True)
def _cell_range(value, low, width, size, reach):
    first = int(np.floor((value - reach - low) / width))
    last = int(np.floor((value + reach - low) / width))
    return max(first, 0), min(last, size - 1)


@numba.njit(cache=True, nogil=True)
def _levels(points, starts, low, width, rows, cols, face, surface_z, reach, need, slack,
            flags):
    """
    Return (lower, upper) bounds of the level SupportChecker.release_height finds under face.

    As BatchSupport.carried_level on the points within reach of surface_z under face (K,
    2): the lower bound from the points inside it by slack (cross product [m^2]) and
    neighbours within radius - slack, the upper one from those inside it within slack and
    neighbours within radius + slack (-inf: no level). flags: (P,) int8 scratch, all zero.
    """
    i0, i1, j0, j1 = _face_cells(face, low, width, rows, cols)
    under = []
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            cell = i * cols + j
            for p in range(starts[cell], starts[cell + 1]):
                if not abs(points[p, 2] - surface_z) <= reach:
                    continue
                if _inside(face, points[p, 0], points[p, 1], -slack):
                    flags[p] = 2
                    under.append(p)
                elif _inside(face, points[p, 0], points[p, 1], slack):
                    flags[p] = 1
                    under.append(p)
    lower, upper = -np.inf, -np.inf
    if len(under) >= need:
        candidates = np.array(under)
        heights = np.empty(len(candidates))
        for k in range(len(candidates)):
            heights[k] = points[candidates[k], 2]
        order = np.argsort(-heights)
        for inner in (True, False):
            for k in range(len(order)):
                p = candidates[order[k]]
                if inner and flags[p] != 2:
                    continue
                if _carries(points, starts, low, width, rows, cols, p, need, flags,
                            2 if inner else 1, width - slack if inner else width + slack):
                    if inner:
                        lower = points[p, 2]
                    else:
                        upper = points[p, 2]
                    break
    for p in under:
        flags[p] = 0
    return lower, upper


@numba.njit(cache=True, nogil=True)
def _carries(points, starts, low, width, rows, cols, p, need, flags, least, radius):
    """Whether need flagged points (flags >= least) within radius of p lie as high or higher."""
    x, y, z = points[p, 0], points[p, 1], points[p, 2]
    i0, i1 = _cell_range(x, low[0], width, rows, radius)
    j0, j1 = _cell_range(y, low[1], width, cols, radius)
    limit = radius * radius
    found = 0
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            cell = i * cols + j
            for q in range(starts[cell], starts[cell + 1]):
                if flags[q] < least or points[q, 2] < z:
                    continue
                dx = points[q, 0] - x
                dy = points[q, 1] - y
                if dx * dx + dy * dy <= limit:
                    found += 1
                    if found >= need:
                        return True
    return False


@numba.njit(cache=True, nogil=True)
def _supported(points, starts, low, width, rows, cols, x, y, z, radius, need, band):
    """Whether at least need points lie within radius of (x, y, z) (band > 0: see module)."""
    i0, i1 = _cell_range(x, low[0], width, rows, radius)
    j0, j1 = _cell_range(y, low[1], width, cols, radius)
    limit = radius * radius
    found = 0
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            cell = i * cols + j
            for p in range(starts[cell], starts[cell + 1]):
                dx = points[p, 0] - x
                dy = points[p, 1] - y
                dz = points[p, 2] - z
                if band > 0.0:
                    near = dx * dx + dy * dy <= limit and abs(dz) <= band
                else:
                    near = dx * dx + dy * dy + dz * dz <= limit
                if near:
                    found += 1
                    if found >= need:
                        return True
    return False


@numba.njit(cache=True, nogil=True)
def _face_supported(points, starts, low, width, rows, cols, face, z, radius, need, spacing,
                    band):
    """Whether every vertex and edge point (edge_points) of face (K, 2) at z is supported."""
    count = face.shape[0]
    for k in range(count):
        if not _supported(points, starts, low, width, rows, cols, face[k, 0], face[k, 1], z,
                          radius, need, band):
            return False
    if spacing <= 0.0 or count < 2:
        return True
    for k in range(count):
        ax, ay = face[k, 0], face[k, 1]
        bx, by = face[(k + 1) % count, 0], face[(k + 1) % count, 1]
        ratio = np.sqrt((bx - ax) ** 2 + (by - ay) ** 2) / spacing
        if abs(ratio - np.rint(ratio)) < 1e-9:
            continue  # the exact check may place one point more or less here: leave it
        steps = int(np.ceil(ratio))
        for s in range(1, steps):
            t = s / steps
            if not _supported(points, starts, low, width, rows, cols, ax + t * (bx - ax),
                              ay + t * (by - ay), z, radius, need, band):
                return False
    return True


@numba.njit(cache=True, nogil=True)
def _batch_check(points, starts, low, width, rows, cols, faces, surface_z, reach, need,
                 spacing, band, out):
    """Fill out (N,) with BatchSupport.check's verdicts for faces (N, K, 2)."""
    slack = 1e-9
    flags = np.zeros(points.shape[0], dtype=np.int8)
    for n in range(faces.shape[0]):
        face = faces[n]
        lower, upper = _levels(points, starts, low, width, rows, cols, face, surface_z, reach,
                               need, slack, flags)
        if lower != upper:
            continue
        out[n] = _face_supported(points, starts, low, width, rows, cols, face,
                                 max(surface_z, upper), width + slack, need, spacing,
                                 band + slack if band > 0.0 else 0.0)
