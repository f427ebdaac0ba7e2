# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Support check: does the perceived surface carry the object's placement face.

Thesis 3.4: every vertex of the object's placement face needs at least n support-cloud points
within a radius r. Section 2.2 (Baumgartl et al., Haustein et al.): the centre of mass must also
project inside the support polygon, here the convex hull of the support points under the face
(within the radius of its plane), shrunk by a margin.

Choice of n and r: after the thesis's decimation by 4 a D435 at 848 x 480 samples about one point
every 4.5 mm at 0.5 m and 7.6 mm at 0.85 m (the container floor). A vertex over the inside of a
surface then sees 10-35 points within r = 15 mm, one on a surface's convex corner about a
quarter of that (3-8), one past an edge by more than r none. n = 3 keeps corner placements and
refuses an overhang beyond about r; a lone flying pixel (which the temporal filter mostly removes)
cannot carry a vertex. r = 15 mm is below the 2.5 cm radius of the can tops of thesis 4.1.2, so
a vertex between two cans still finds their tops.

Overhang: a vertex test alone lets a long edge hang over a gap or a curved side between two
supported corners. Points every edge_spacing along each edge of the face get the same test as
the vertices, which bounds the overhang at every edge to about r.

Release height: the object is let go above the highest support point under its footprint (not
the region's mean height), so that bumps of the surface never start inside the object. A
region's points are taken at its smoothed surface (placing_planner.surface, SupportConfig's
smoothing): the highest of hundreds of raw D435 points under a box lies two to three noise RMS
above the surface it measures. The
vertex and edge tests run there, at the face's real height: on a crest (the top of a soft bag)
the face rests on the highest points, and an edge whose surface falls away more than r below it
has no support within r, however many points the slope has lower down.

Screening (SupportMask): a conservative raster of the vertex test for many candidates at once:
the points within r in height of the face are binned on a 5 mm grid and counted over a disk of
r + 1.5 grid diagonals around each node, so a test point whose nearest node counts fewer than n
certainly fails the exact test. LevelRaster bounds the release height from below for many
candidates at once (the min_points-th highest point of each raster cell narrower than r, under
the face's inner points), so that the mask's height band can start that much higher: a face
on the crest of a bag is refused there, not by the exact test. BatchSupport (support_batch)
then gives the survivors the exact test's release height and vertex and edge counts, compiled
for many faces at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import functools
import math

import numba
import numpy as np
from placing_planner.errors import InputError
from placing_planner.support_batch import BatchSupport
from placing_planner.validation import check_int, check_number
from scipy.spatial import ConvexHull, QhullError

__all__ = ['SupportConfig', 'SupportResult', 'SupportChecker', 'SupportMask', 'LevelRaster',
           'edge_points']


@dataclass(frozen=True)
class SupportConfig:
    """
    Support check settings.

    radius: r around each face vertex [m]; min_points: n within it [1];
    com_margin: the centre of mass must lie this far inside the support polygon [m] (1 cm as
    Haustein et al.); band: support points count for the polygon within this height of the
    face plane [m] (0: use radius); edge_spacing: test points along every edge of the face at
    most this far apart get the vertex test, bounding the overhang at each edge [m] (0: the
    vertices only); mask_step: grid step of the screening raster [m]; vertex_band: a point
    supports a test point when it lies within radius of it horizontally and within this of the
    surface's height [m] (0: within radius in 3-D, the thesis's test); smoothing: a region's
    points are tested at their region's plane plus the mean residual of its points within
    this of them horizontally [m] (placing_planner.surface; 0: at their measured heights).
    """

    radius: float = 0.015
    min_points: int = 3
    com_margin: float = 0.01
    band: float = 0.0
    edge_spacing: float = 0.015
    mask_step: float = 0.005
    vertex_band: float = 0.0
    smoothing: float = 0.015

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'radius',
                           check_number('radius', self.radius, 0.0, 0.2, low_open=True))
        object.__setattr__(self, 'min_points', check_int('min_points', self.min_points, 1))
        object.__setattr__(self, 'com_margin',
                           check_number('com_margin', self.com_margin, 0.0, 0.2))
        object.__setattr__(self, 'band', check_number('band', self.band, 0.0, 0.2))
        object.__setattr__(self, 'edge_spacing',
                           check_number('edge_spacing', self.edge_spacing, 0.0, 1.0))
        object.__setattr__(self, 'mask_step', check_number('mask_step', self.mask_step, 0.0,
                                                           0.05, low_open=True))
        object.__setattr__(self, 'vertex_band',
                           check_number('vertex_band', self.vertex_band, 0.0, 0.2))
        object.__setattr__(self, 'smoothing',
                           check_number('smoothing', self.smoothing, 0.0, 0.2))


@dataclass(frozen=True, eq=False)
class SupportResult:
    """
    Outcome of a support check.

    stable: both tests passed; vertex_counts: (K,) points near each vertex; edge_counts: (E,)
    points near each edge point (support.edge_points);
    com_distance: centre of mass to the support polygon's boundary [m], + inside, -inf when
    there is no polygon; reason: '' or why it failed.
    """

    stable: bool
    vertex_counts: np.ndarray
    com_distance: float
    reason: str
    edge_counts: np.ndarray = field(default_factory=lambda: np.zeros(0, int))


class SupportChecker:
    """
    The exact support check over one scene's support cloud (P, 3) world frame [m].

    Its queries go to the cloud's bucket grid (BatchSupport, built at the first check).
    """

    def __init__(self, support_points: np.ndarray,
                 config: SupportConfig = SupportConfig()) -> None:
        """Initialise; see the class docstring."""
        points = np.asarray(support_points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise InputError(f'support points must be (P, 3), got {points.shape}')
        finite = np.isfinite(points)
        self.points = points if finite.all() else points[finite.all(axis=1)]
        self.config = config
        self.checks = 0
        self._batch = None

    @property
    def batch(self) -> BatchSupport:
        """Return the BatchSupport of these points (built on first use, then kept)."""
        if self._batch is None:
            config = self.config
            self._batch = BatchSupport(self.points, config.radius, config.min_points,
                                       config.edge_spacing, config.vertex_band)
        return self._batch

    def check(self, face: np.ndarray, com: np.ndarray, surface_z: float) -> SupportResult:
        """
        Check a placement face.

        face: (K, 3) vertices of the placement face in the world, a convex polygon (any
        orientation); com: (3,) world centre of mass; surface_z: height of the surface the face
        rests on [m] (the face is tested there, not at a release clearance above it).
        """
        self.checks += 1
        config = self.config
        face = np.array(face, dtype=np.float64).reshape(-1, 3)
        face[:, 2] += surface_z - face[:, 2].min()
        if not len(self.points):
            return SupportResult(False, np.zeros(len(face), int), -np.inf, 'no support points')
        tests = edge_points(face, config.edge_spacing)
        every = self.counts(tests, surface_z)
        counts, edges = every[:len(face)], every[len(face):]
        if np.any(every < config.min_points):
            worst = int(np.argmin(every))
            what = (f'vertex {worst}' if worst < len(face)
                    else f'edge point {worst - len(face)}')
            return SupportResult(False, counts, -np.inf,
                                 f'{what} has {int(every[worst])} support points within '
                                 f'{config.radius * 100:.1f} cm (needs {config.min_points})',
                                 edges)
        distance = self._com_distance(face, np.asarray(com, dtype=np.float64), surface_z)
        if distance < config.com_margin:
            return SupportResult(False, counts, distance,
                                 f'centre of mass {distance * 100:.1f} cm inside the support '
                                 f'polygon (needs {config.com_margin * 100:.1f} cm)', edges)
        return SupportResult(True, counts, distance, '', edges)

    def counts(self, tests: np.ndarray, surface_z: float) -> np.ndarray:
        """
        Return (T,) how many support points support each test point (T, 3) at surface_z [m].

        Within radius in 3-D, or (vertex_band > 0) within radius horizontally and vertex_band
        of surface_z vertically.
        """
        return self.batch.counts(tests, surface_z)

    def release_height(self, face_xy: np.ndarray, surface_z: float, reach: float) -> float:
        """
        Return the height of the highest level the support points carry under a footprint [m].

        face_xy: (K, 2) convex polygon (world xy); only points between surface_z - reach and
        surface_z + reach count (higher ones are obstacles for the collision check). The
        level is the largest z of a point with at least min_points - 1 others within radius
        of it horizontally that lie as high or higher: the support test's own notion of a
        surface under a vertex. A face resting on the points rests there; a lone noisy pixel
        above it (fewer than min_points in any disk) cannot hold it up. At least surface_z.
        """
        if not len(self.points):
            return float(surface_z)
        return float(max(surface_z, self.batch.carried_level(face_xy, surface_z, reach)))

    def _com_distance(self, face: np.ndarray, com: np.ndarray, surface_z: float) -> float:
        """Distance of com's xy to the boundary of the hull of the points under the face."""
        band = self.config.band or self.config.radius
        inside = self.batch.under(face[:, :2], surface_z, band)[:, :2]
        if len(inside) < 3:
            return -np.inf
        try:
            hull = ConvexHull(inside)
        except QhullError:
            return -np.inf
        # equations: n . x + d <= 0 inside; distance to the boundary is min(-(n . x + d)).
        return float(np.min(-(hull.equations[:, :2] @ com[:2] + hull.equations[:, 2])))


def edge_points(face: np.ndarray, spacing: float) -> np.ndarray:
    """
    Return the face's K vertices (K, 3) followed by points along its edges, spacing apart.

    face: (K, 3) closed polygon; spacing [m], 0 for the vertices only. Every edge longer than
    spacing gets ceil(length / spacing) - 1 evenly spaced interior points.
    """
    face = np.asarray(face, dtype=np.float64).reshape(-1, 3)
    if spacing <= 0 or len(face) < 2:
        return face
    out = [face]
    for a, b in zip(face, np.roll(face, -1, axis=0)):
        count = int(np.ceil(np.linalg.norm(b - a) / spacing))
        if count > 1:
            t = np.arange(1, count)[:, None] / count
            out.append(a + t * (b - a))
    return np.vstack(out)


class SupportMask:
    """
    Conservative raster of the vertex test at one height (screening many placements at once).

    checker: the scene's SupportChecker; height: the region's height [m]; rise: the face may
    be tested up to this much higher (at its release height) [m]; low, high: (2,) world xy
    corners of the raster [m]. Test points outside the raster pass (unknown).
    """

    def __init__(self, checker: SupportChecker, height: float, low: np.ndarray,
                 high: np.ndarray, rise: float = 0.0) -> None:
        """Initialise; see the class docstring."""
        config = checker.config
        step = config.mask_step
        self.step = step
        self.low = np.asarray(low, dtype=np.float64)
        shape = np.maximum(1, np.ceil((np.asarray(high) - self.low) / step).astype(int) + 1)
        self.shape = tuple(int(v) for v in shape)
        # A point within r of a test point lies within r of it in xy too and within r in z;
        # test point and point are each at most step / sqrt(2) from their grid nodes.
        band = config.vertex_band or config.radius
        reach = int(np.ceil((config.radius + np.sqrt(2.0) * step) / step))
        bins = _band_bins(checker.points, height - band, height + rise + band, self.low, step,
                          reach, self.shape[0] + 2 * reach, self.shape[1] + 2 * reach)
        self.mask = _disk_mask(bins, reach, config.radius + np.sqrt(2.0) * step + 1e-12, step,
                               config.min_points)

    def may_pass(self, points_xy: np.ndarray) -> np.ndarray:
        """
        Return (...) bool: False where a test point certainly has too few support points.

        points_xy: (..., T, 2) world xy of the test points of each placement [m].
        """
        index = np.rint((np.asarray(points_xy) - self.low) / self.step).astype(np.int64)
        inside = np.all((index >= 0) & (index < np.array(self.shape)), axis=-1)
        ix = np.clip(index[..., 0], 0, self.shape[0] - 1)
        iy = np.clip(index[..., 1], 0, self.shape[1] - 1)
        return np.all(self.mask[ix, iy] | ~inside, axis=-1)


def load_kernels() -> None:
    """Load the compiled kernels (from numba's cache, else compile them) before a search."""
    _span_mask(np.zeros((3, 3), dtype=np.int64), 1, np.zeros(3, dtype=np.int64), 1)
    _band_bins(np.zeros((1, 3)), 0.0, 1.0, np.zeros(2), 1.0, 0, 1, 1)
    _cell_levels(np.zeros((1, 3)), 0.0, 1.0, np.zeros(2), 1.0, 1, 1, 1)


@numba.njit(cache=True, nogil=True)
def _cell_levels(points, height, reach, low, cell, rows, cols, rank):
    """
    Return (rows, cols) the rank-th highest z [m] of the points (P, 3) in each cell.

    Only points with |z - height| <= reach count; cells are cell [m] wide from low (2,) [m];
    -inf where a cell holds fewer than rank points.
    """
    top = np.full((rows, cols, rank), -np.inf)
    for k in range(points.shape[0]):
        z = points[k, 2]
        if not abs(z - height) <= reach:
            continue
        i = int(np.floor((points[k, 0] - low[0]) / cell))
        j = int(np.floor((points[k, 1] - low[1]) / cell))
        if not (0 <= i < rows and 0 <= j < cols) or z <= top[i, j, rank - 1]:
            continue
        slot = rank - 1
        while slot > 0 and top[i, j, slot - 1] < z:
            top[i, j, slot] = top[i, j, slot - 1]
            slot -= 1
        top[i, j, slot] = z
    return top[:, :, rank - 1].copy()


@numba.njit(cache=True, nogil=True)
def _band_bins(points, low_z, high_z, low, step, reach, rows, cols):
    """
    Return (rows, cols) int64 counts of the points (P, 3) with low_z <= z <= high_z [m].

    Each point counts at its nearest node of the grid step [m] apart from low (2,) [m],
    shifted by reach nodes; points outside the grid are left out.
    """
    bins = np.zeros((rows, cols), dtype=np.int64)
    for k in range(points.shape[0]):
        z = points[k, 2]
        if z < low_z or z > high_z:
            continue
        i = int(np.rint((points[k, 0] - low[0]) / step)) + reach
        j = int(np.rint((points[k, 1] - low[1]) / step)) + reach
        if 0 <= i < rows and 0 <= j < cols:
            bins[i, j] += 1
    return bins


def _disk_mask(bins: np.ndarray, reach: int, radius: float, step: float, need: int
               ) -> np.ndarray:
    """
    Return (H, W) bool: whether bins (H + 2 reach, W + 2 reach) sum to need over a disk.

    The disk about inner cell (i, j) (bins[i + reach, j + reach]) holds the offsets (di, dj)
    within radius [m] (cells step [m] apart), |di|, |dj| <= reach.
    """
    halves = np.array(_disk_halves(int(reach), float(radius), float(step)), dtype=np.int64)
    return _span_mask(np.ascontiguousarray(bins, dtype=np.int64), reach, halves, int(need))


@functools.lru_cache(maxsize=64)
def _disk_halves(reach: int, radius: float, step: float) -> tuple:
    """Return each disk row's half width, rows di = -reach..reach [cells] (-1: no span)."""
    offsets = np.arange(reach + 1)
    return tuple(int(within[-1]) if len(within) else -1 for within in (
        np.flatnonzero(np.hypot(di, offsets) * step <= radius)
        for di in range(-reach, reach + 1)))


@numba.njit(cache=True, nogil=True)
def _span_mask(bins, reach, halves, need):
    """
    Return (H, W) whether bins' sum over the spans halves[di + reach] about a cell reaches need.

    Row di (-reach..reach) of cell (i, j)'s disk spans the columns j + reach +- halves[di +
    reach] of bins row i + reach + di (-1: no span). A cell whose square of side 2 reach + 1
    (a summed-area table) holds fewer than need is False at once; else the rows are summed
    from the middle outwards (row prefix sums) until they reach need.
    """
    rows, cols = bins.shape[0] - 2 * reach, bins.shape[1] - 2 * reach
    prefix = np.zeros((bins.shape[0], bins.shape[1] + 1), dtype=np.int64)
    area = np.zeros((bins.shape[0] + 1, bins.shape[1] + 1), dtype=np.int64)
    for i in range(bins.shape[0]):
        for j in range(bins.shape[1]):
            prefix[i, j + 1] = prefix[i, j] + bins[i, j]
            area[i + 1, j + 1] = area[i, j + 1] + prefix[i, j + 1]
    side = 2 * reach + 1
    out = np.zeros((rows, cols), dtype=np.bool_)
    for i in range(rows):
        for j in range(cols):
            if (area[i + side, j + side] - area[i, j + side] - area[i + side, j]
                    + area[i, j]) < need:
                continue
            count = 0
            for k in range(2 * reach + 1):
                d = reach + (k + 1) // 2 if k % 2 else reach - k // 2
                half = halves[d]
                if half < 0:
                    continue
                count += prefix[i + d, reach + half + 1 + j] - prefix[i + d, reach - half + j]
                if count >= need:
                    out[i, j] = True
                    break
    return out


class LevelRaster:
    """
    Lower bounds of the release height (SupportChecker.release_height) from a raster.

    checker: the scene's SupportChecker; height: the surface height [m]; reach: the release's
    band (points within reach of height count) [m]; low, high: (2,) world xy corners [m]. A
    cell is radius / sqrt(2) wide, so its points lie within radius of each other: its
    min_points-th highest point is a level they carry. A footprint that covers a whole cell
    is released at least that high.
    """

    def __init__(self, checker: SupportChecker, height: float, reach: float,
                 low: np.ndarray, high: np.ndarray) -> None:
        """Initialise; see the class docstring."""
        config = checker.config
        self.cell = config.radius / math.sqrt(2.0) * (1.0 - 1e-6)
        self.low = np.asarray(low, dtype=np.float64)
        shape = np.maximum(1, np.ceil((np.asarray(high) - self.low) / self.cell).astype(int))
        self.shape = tuple(int(v) for v in shape)
        self.level = _cell_levels(checker.points, height, reach, self.low, self.cell,
                                  self.shape[0], self.shape[1], config.min_points)

    def lower_bound(self, points_xy: np.ndarray) -> np.ndarray:
        """
        Return (...) the highest level of the cells holding points_xy (..., M, 2) [m].

        Every cell holding one of the M points must lie under the footprint (the points at
        least a cell's diagonal, radius, inside it); -inf where no cell carries a level.
        """
        index = np.floor((np.asarray(points_xy) - self.low) / self.cell).astype(np.int64)
        inside = np.all((index >= 0) & (index < np.array(self.shape)), axis=-1)
        ix = np.clip(index[..., 0], 0, self.shape[0] - 1)
        iy = np.clip(index[..., 1], 0, self.shape[1] - 1)
        return np.max(np.where(inside, self.level[ix, iy], -np.inf), axis=-1,
                      initial=-np.inf)
