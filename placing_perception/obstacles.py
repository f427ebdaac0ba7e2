# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Obstacle volume as axis-aligned cuboids (thesis Alg. 5), merged into few boxes.

Alg. 5: for every 2 x 2 quad of neighbouring grid pixels, the axis-aligned cuboid that holds the
quad's points, from the container floor (z = floor_height) up to the highest of them, with its
base inflated by k about its centre. The camera sees only top surfaces, so the space under them
is taken as occupied. Here a quad with one to three valid corners gets the cuboid of those (more
conservative than skipping it), and a quad whose top is not above the floor is left to the
container's floor box.

The ~10^4 quad cuboids are then merged without uncovering any volume: every quad cuboid is
rasterised onto a world xy grid (cell_size) as the highest top over each cell it touches, heights
rounded up to height_step; equal-height runs of cells along a grid row become one box, and runs
with the same extent and height in consecutive rows are stacked into one. Every cell covers the
full xy extent of each quad that touches it and at least its height, so the merged boxes contain
every quad cuboid (and so every point). The known container boxes are appended.

Free space (with region caps, the pipeline's default): a point of an accepted support region
raises no cell above its region's height plus a margin (region_caps: the noise of a level
surface would otherwise lift the floor's cells by a few standard deviations, and a cuboid of
the floor blocks the floor), and the shadow margin fills only the cells that no quad of valid
points touches (the stereo shadow, pixels without depth) with the highest cell within the
margin: observed cells keep their own height.

With the frame's noise (the pipeline's default) a cell takes its own points' heights, each
point standing for a square of one grid spacing (noise.pitch x depth) instead of the 8
neighbouring cells; valid points next to a region that its plane explains (absorb_sigmas
robust residual spreads, within absorb_pixels) are capped with it; a region's points stand at
their cap; the last point of a top before a step down carries the top one spacing towards the
step; short runs without depth left of an occluder (the stereo shadow, along a grid row) are
filled under the segment from the occluder's edge to the first point both imagers see (on a
wall: at its measured height); points beyond the container's inner faces raise nothing (its
walls are known boxes); a point outside every region is raised by own_slack_sigmas times the
noise RMS, scaled by the frame's noise ratio (region_caps_and_noise), and its square reaches
that noise slack times its ray's horizontal share farther out (the depth noise moves a point
along its ray, which beside the camera runs partly across the floor). Both functions run as a
few compiled passes over the grid (placing_perception.jit) without full-grid numpy
temporaries; their numpy versions
(region_caps_and_noise_numpy, estimate_obstacles_numpy) are kept as the reference that the
tests compare them to on the thesis bags and randomized scenes (_NUMPY_ONLY runs them).

Note for planning: the boxes reach the top of the measured surfaces plus up to one height_step,
so a placement resting on a surface touches them; collision checks of the placed object need a
clearance of at least height_step above the support.
"""

from __future__ import annotations

from dataclasses import dataclass
import functools

import numpy as np
from placing_common.cell import Container
from placing_perception.jit import kernel
from placing_perception.regions.labels import _label_sums
from placing_perception.regions.trim import (_group_median_deviation, _median_by_owner,
                                             group_median_numpy)
from placing_perception.validation import (check_flag, check_int, check_number, organized_mask,
                                           organized_planes)
from scipy.ndimage import maximum_filter, uniform_filter

__all__ = ['ObstacleConfig', 'ObstacleMap', 'quad_cuboids', 'estimate_obstacles',
           'points_inside_boxes', 'region_caps', 'region_caps_and_noise', 'load_kernels']

_GUARD = 1e-5  # [m] added to every extent before rasterising


@dataclass(frozen=True)
class ObstacleConfig:
    """
    Obstacle settings.

    inflation: k, factor on each quad cuboid's base edges [1] (thesis: 1.10);
    cell_size: merge grid cell edge [m]; height_step: heights are rounded up to multiples of
    this [m]; floor_height: bottom of every cuboid, the container floor's top [m];
    include_container: append the container's floor and wall boxes;
    quad_block: quads merged into their common bounding box before rasterising, per side
    (1 = every Alg. 5 quad on its own; 2 = 2 x 2 quads, a quarter of the work, boxes of about
    one 1 cm cell at 0.85 m; conservative either way);
    shadow_margin: the height grid is grown by this much in x and y (a max filter) [m]: beside
    a tall object the D435 measures nothing in a band of about baseline x step / depth (its
    stereo shadow, 2-2.5 cm for a 0.2 m step at 0.85 m), so the volume there is unknown (0.015:
    the smallest margin that leaves no ground-truth point of the seven scenes uncovered);
    region_margin: a region's points reach at most its plane plus this plus their locally
    averaged residual [m] (region_caps); fill_unobserved_only: the shadow
    margin fills only cells no quad touches (False: every cell grows by it);
    own_points: a cell that holds points takes the highest of them and of the blocks whose
    height span is at most edge_step [m] that touch it; only cells without points take the
    highest block that touches them (Alg. 5's fill between pixels, up to an occluder). False:
    every cell takes the highest block that touches it (Alg. 5 as is); own_slack: a point
    outside every region raises its cell this much above itself [m] (its measured height may
    be below the surface's by the noise), or own_slack_sigmas times the noise RMS at its
    depth when the pipeline passes the frame's NoiseEstimate (times its noise ratio, see
    region_caps_and_noise), whichever is larger [1]; observed_share: with the frame's noise
    and region caps, a cell within this share of the grid spacing (noise.pitch x depth) of a
    region point measured at or below its cap counts as observed: it takes its own points'
    heights, not the blocks or the shadow margin of its neighbours (a far floor's points lie
    more than a cell apart; a point above its cap, such as a plank's foot absorbed into the
    floor, observes nothing); 0 (the default): off. On dev, 0.25 (half the way to the next
    point) freed 1.2 points of the 848x480 free floor but left 42 more truth points uncovered at
    twice the noise (0.5: 76 more), so it stays off: a missed obstacle costs more than a lost
    placement [1];
    face_sigmas: with the frame's noise and the camera's position, a point inside the
    container whose ray meets a wall's inner face less than this many noise RMS (scaled by
    the noise ratio) beyond the point lies on that face, which the wall's known box holds: it
    raises nothing, as the points beyond the face (its square would block the floor before
    the face up to the wall's height), unless a 4-neighbour off the faces reaches within
    edge_step of its height (an object against the wall); 0: off [1]; such a point, and a
    point beyond a face, stands at the floor without own_slack (it marks its cells observed);
    face_depth: a face point lies at most this far inside its face [m] (the noise test binds
    first at the calibrated noise: 20 and 50 mm free the same floor); face_stretch: the faces
    are cut into stretches this long [m], each with a slab as deep as its deepest face point
    and as high as its highest (they stay covered; neighbouring equal slabs are one box);
    ray_slack: with the frame's noise and the camera's position, the square of a point
    outside every region reaches own_slack_sigmas noise RMS (scaled by the noise ratio) times
    the horizontal share of its unit ray farther out: the depth noise moves a point along its
    ray (on dev at 848x480 this covered 22 of the 39 truth points left out at object rims, for
    1 point more in 100 of blocked free floor).
    """

    inflation: float = 1.10
    cell_size: float = 0.01
    height_step: float = 0.01
    floor_height: float = 0.0
    include_container: bool = True
    quad_block: int = 2
    shadow_margin: float = 0.015
    region_margin: float = 0.005
    fill_unobserved_only: bool = True
    own_points: bool = True
    edge_step: float = 0.02
    own_slack: float = 0.005
    own_slack_sigmas: float = 2.0
    shadow_run: int = 16
    absorb_pixels: int = 2
    absorb_sigmas: float = 3.5
    observed_share: float = 0.0
    face_sigmas: float = 3.0
    face_depth: float = 0.02
    face_stretch: float = 0.02
    ray_slack: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, 'quad_block', check_int('quad_block', self.quad_block, 1, 8))
        object.__setattr__(self, 'inflation', check_number('inflation', self.inflation, 1.0, 10.0))
        object.__setattr__(self, 'cell_size',
                           check_number('cell_size', self.cell_size, 0.001, 1.0))
        object.__setattr__(self, 'height_step',
                           check_number('height_step', self.height_step, 0.0001, 1.0))
        object.__setattr__(self, 'floor_height',
                           check_number('floor_height', self.floor_height, -10.0, 10.0))
        object.__setattr__(self, 'include_container',
                           check_flag('include_container', self.include_container))
        object.__setattr__(self, 'shadow_margin',
                           check_number('shadow_margin', self.shadow_margin, 0.0, 0.5))
        object.__setattr__(self, 'region_margin',
                           check_number('region_margin', self.region_margin, 0.0, 0.5))
        object.__setattr__(self, 'fill_unobserved_only',
                           check_flag('fill_unobserved_only', self.fill_unobserved_only))
        object.__setattr__(self, 'own_points', check_flag('own_points', self.own_points))
        object.__setattr__(self, 'ray_slack', check_flag('ray_slack', self.ray_slack))
        object.__setattr__(self, 'edge_step', check_number('edge_step', self.edge_step, 0.0, 1.0))
        object.__setattr__(self, 'own_slack', check_number('own_slack', self.own_slack, 0.0, 0.5))
        object.__setattr__(self, 'absorb_pixels',
                           check_int('absorb_pixels', self.absorb_pixels, 0, 16))
        object.__setattr__(self, 'absorb_sigmas',
                           check_number('absorb_sigmas', self.absorb_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'shadow_run', check_int('shadow_run', self.shadow_run, 0, 256))
        object.__setattr__(self, 'observed_share',
                           check_number('observed_share', self.observed_share, 0.0, 1.0))
        object.__setattr__(self, 'own_slack_sigmas',
                           check_number('own_slack_sigmas', self.own_slack_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'face_sigmas',
                           check_number('face_sigmas', self.face_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'face_depth',
                           check_number('face_depth', self.face_depth, 0.0, 0.1))
        object.__setattr__(self, 'face_stretch',
                           check_number('face_stretch', self.face_stretch, 0.001, 10.0))


@dataclass(frozen=True, eq=False)
class ObstacleMap:
    """
    Obstacle boxes of one frame.

    centers, sizes: (N, 3) float64 box centres and full edge lengths, world frame [m];
    block_count: block cuboids (quad_block x quad_block Alg. 5 quads each) rasterised;
    merged_count: boxes from the merge (N minus the container's boxes).
    """

    centers: np.ndarray
    sizes: np.ndarray
    block_count: int
    merged_count: int


def _windows(values: np.ndarray, block: int, reduce) -> np.ndarray:
    """
    Reduce (H, W) values over (block + 1)-wide windows with stride block on both axes.

    values must have (H - 1) and (W - 1) divisible by block.
    """
    for axis in (0, 1):
        count = (values.shape[axis] - 1) // block
        take = [slice(None), slice(None)]
        take[axis] = slice(0, count * block, block)
        out = values[tuple(take)]
        for offset in range(1, block + 1):
            take[axis] = slice(offset, offset + count * block, block)
            out = reduce(out, values[tuple(take)])
        values = out
    return values


def _quad_extents(planes: np.ndarray, mask: np.ndarray, inflation: float, block: int = 1):
    """
    Per block of block x block quads: inflated (x0, x1, y0, y1), top z and a valid flag.

    A block's box is the bounding box of its (block + 1)^2 pixels; block 1 gives the Alg. 5 quad
    cuboids, (H - 1, W - 1) of them. The base is inflated by the factor inflation about its
    centre; a box holding another holds it inflated too, so blocks stay conservative.
    """
    height, width = mask.shape
    rows = -(-max(height - 1, 1) // block) * block + 1
    cols = -(-max(width - 1, 1) // block) * block + 1
    inf = np.float32(np.inf)

    def extent(values: np.ndarray, fill: np.float32, reduce) -> np.ndarray:
        filled = np.full((rows, cols), fill, np.float32)
        np.copyto(filled[:height, :width], values, where=mask)
        return _windows(filled, block, reduce)

    x, y, z = planes
    x0 = extent(x, inf, np.minimum)
    x1 = extent(x, -inf, np.maximum)
    y0 = extent(y, inf, np.minimum)
    y1 = extent(y, -inf, np.maximum)
    top = extent(z, -inf, np.maximum)
    padded = np.zeros((rows, cols), bool)
    padded[:height, :width] = mask
    valid = _windows(padded, block, np.logical_or)
    grow = np.float32((inflation - 1.0) / 2.0)
    dx = (x1 - x0) * grow
    dy = (y1 - y0) * grow
    return x0 - dx, x1 + dx, y0 - dy, y1 + dy, top, valid


def _block_bottom(z: np.ndarray, mask: np.ndarray, block: int) -> np.ndarray:
    """Return per block of _quad_extents the lowest z of its valid pixels (inf: none)."""
    height, width = mask.shape
    rows = -(-max(height - 1, 1) // block) * block + 1
    cols = -(-max(width - 1, 1) // block) * block + 1
    filled = np.full((rows, cols), np.inf, np.float32)
    np.copyto(filled[:height, :width], z, where=mask)
    return _windows(filled, block, np.minimum)


def _run_samples(planes, mask, cell: float, longest: int, min_step: float,
                 lowered=None) -> np.ndarray:
    """
    Return (3, S) points on the segments that bridge the short runs of pixels without depth.

    Along a grid row (the stereo baseline), a run of at most longest pixels without a point
    between two valid pixels whose right one is higher by more than min_step [m] (an
    occluder) is bridged by the straight segment between their points, sampled
    every quarter cell: in the stereo shadow beside a near object the hidden surface lies under
    the right imager's ray that grazes the occluder's edge (the run's near end) and meets the
    background at the first point both imagers see (its far end), so under that segment.
    lowered: optional (H, W) heights with the container's walls lowered to the floor; a run
    that rises by more than min_step on them is bridged too (from a wall higher than the
    occluder), the segment always between the points of planes.
    """
    width = mask.shape[1]
    valid = np.flatnonzero(mask.ravel())
    if len(valid) < 2 or longest < 1:
        return np.zeros((3, 0), np.float32)
    gap = np.diff(valid)
    same_row = (valid[1:] // width) == (valid[:-1] // width)
    bridge = np.flatnonzero(same_row & (gap > 1) & (gap <= longest + 1))
    flat = planes.reshape(3, -1)
    # the stereo shadow lies left of a near object (the right imager sits at +x, along the
    # row): the run's right end is the occluder, higher than its left end by a step
    step = flat[2, valid[bridge + 1]] - flat[2, valid[bridge]]
    rising = step > np.float32(min_step)
    if lowered is not None:
        # a run that rises to the occluder from a wall lowered to the floor is bridged too
        low = lowered.ravel()
        rising |= low[valid[bridge + 1]] - low[valid[bridge]] > np.float32(min_step)
    bridge = bridge[rising]
    if len(bridge) == 0:
        return np.zeros((3, 0), np.float32)
    start = flat[:, valid[bridge]].astype(np.float64)
    end = flat[:, valid[bridge + 1]].astype(np.float64)
    length = np.hypot(end[0] - start[0], end[1] - start[1])
    steps = np.ceil(length / (0.25 * cell)).astype(np.int64) + 1
    owner = np.repeat(np.arange(len(bridge)), steps)
    offset = np.arange(len(owner)) - np.repeat(np.cumsum(steps) - steps, steps)
    share = offset / np.maximum(steps[owner] - 1, 1)
    samples = start[:, owner] + (end - start)[:, owner] * share
    return samples.astype(np.float32)


def own_levels_numpy(planes, mask, origin_x: float, origin_y: float, cell: float,
                     grid_x: int, grid_y: int, config, extra=None, reach=None, across=None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the (GX, GY) highest level of the points in each cell and which cells hold one.

    extra: optional (3, S) further points (the bridged runs); reach: None (a point's level
    reaches the 8 neighbouring cells) or the (H, W) half edge of the square a point stands for
    [m] (one grid spacing at its depth: the surface between it and its neighbours), the extra
    points taking the median reach; across: None or (H, W) how much farther the points' own
    squares reach [m] (_ray_slack_numpy).
    """
    x, y, z = (planes[i][mask] for i in range(3))
    half = None if reach is None else reach[mask]
    if extra is not None and extra.shape[1]:
        x, y, z = (np.concatenate([a, b]) for a, b in zip((x, y, z), extra))
        if half is not None:
            fill = np.median(half) if len(half) else np.float32(cell)
            half = np.concatenate([half, np.full(extra.shape[1], fill, np.float32)])
    if half is not None and across is not None:
        half[:np.count_nonzero(mask)] += across[mask]
    scale = np.float32(1.0 / cell)
    i = np.floor((x - np.float32(origin_x)) * scale).astype(np.int64)
    j = np.floor((y - np.float32(origin_y)) * scale).astype(np.int64)
    inside = (i >= 0) & (i < grid_x) & (j >= 0) & (j < grid_y)
    flat = i[inside] * grid_y + j[inside]
    level = np.ceil((z[inside] + np.float32(_GUARD) - np.float32(config.floor_height))
                    * np.float32(1.0 / config.height_step)).astype(np.int32)
    np.maximum(level, 0, out=level)
    has = np.zeros(grid_x * grid_y, bool)
    has[flat] = True
    if half is None:
        own = np.zeros(grid_x * grid_y, np.int32)
        np.maximum.at(own, flat, level)
        own = maximum_filter(own.reshape(grid_x, grid_y), size=3, mode='constant')
        return own, has.reshape(grid_x, grid_y)
    x, y, half = x[inside], y[inside], half[inside]
    i0 = np.floor((x - half - np.float32(origin_x)) * scale).astype(np.int32)
    i1 = np.floor((x + half - np.float32(origin_x)) * scale).astype(np.int32)
    j0 = np.floor((y - half - np.float32(origin_y)) * scale).astype(np.int32)
    j1 = np.floor((y + half - np.float32(origin_y)) * scale).astype(np.int32)
    np.clip(i0, 0, grid_x - 1, out=i0)
    np.clip(i1, 0, grid_x - 1, out=i1)
    np.clip(j0, 0, grid_y - 1, out=j0)
    np.clip(j1, 0, grid_y - 1, out=j1)
    own = rasterise_numpy(i0, i1, j0, j1, level, grid_x, grid_y)
    return own, has.reshape(grid_x, grid_y)


def _ray_slack_numpy(planes, free, viewpoint, noisy) -> np.ndarray:
    """
    Return (H, W) float32: how much farther out a free point's square reaches [m].

    planes: (3, H, W) world points [m]; free: (H, W) bool, points outside every region and
    off the walls (the others get 0); viewpoint: (3,) camera origin [m]; noisy: (H, W) the
    slack from the noise [m]. The depth noise moves a point along its ray: the slack's
    horizontal part is the slack times the ray's horizontal share.
    """
    camera = np.asarray(viewpoint, np.float32).reshape(3)
    dx, dy, dz = (planes[k] - camera[k] for k in range(3))
    across = np.sqrt(dx * dx + dy * dy)
    share = across / np.maximum(np.sqrt(dx * dx + dy * dy + dz * dz), np.float32(1e-6))
    return np.where(free, np.asarray(noisy, np.float32) * share, np.float32(0.0))


def observed_cells_numpy(planes, mask, reach, share: float, origin_x: float, origin_y: float,
                         cell: float, grid_x: int, grid_y: int) -> np.ndarray:
    """
    Return the (GX, GY) cells under the square of share x reach about each masked point.

    planes: (3, H, W) world points [m]; mask: (H, W) the points (a region's points at or
    below their caps); reach: (H, W)
    half edge of a point's square, one grid spacing [m]. Half a spacing about a point is
    nearer to it than to any neighbour: the surface there is the point's, observed.
    """
    x, y = planes[0][mask], planes[1][mask]
    half = reach[mask] * np.float32(share)
    scale = np.float32(1.0 / cell)
    i = np.floor((x - np.float32(origin_x)) * scale)
    j = np.floor((y - np.float32(origin_y)) * scale)
    inside = (i >= 0) & (i < grid_x) & (j >= 0) & (j < grid_y)
    x, y, half = x[inside], y[inside], half[inside]
    bounds = []
    for values, origin, count in ((x, origin_x, grid_x), (y, origin_y, grid_y)):
        for sign in (-1, 1):
            index = np.floor((values + sign * half - np.float32(origin)) * scale)
            bounds.append(np.clip(index.astype(np.int32), 0, count - 1))
    i0, i1, j0, j1 = bounds
    ones = np.ones(len(x), np.int32)
    return rasterise_numpy(i0, i1, j0, j1, ones, grid_x, grid_y) > 0


def edge_samples_numpy(planes, mask, reach, step: float) -> np.ndarray:
    """
    Return (3, S) points that carry the top of a step edge one grid spacing towards the step.

    A valid pixel with a valid 4-neighbour lower by more than step is the last point of its
    top: the top's edge lies somewhere before the next point, up to one spacing (reach, (H, W)
    [m]) beyond it. The points lie at the top's height at a half and a whole spacing towards
    the lower neighbour (never beyond it).
    """
    out = []
    x, y, z = planes
    for axis in (0, 1):
        for forward in (True, False):
            a = [slice(None), slice(None)]
            b = [slice(None), slice(None)]
            a[axis], b[axis] = (slice(None, -1), slice(1, None)) if forward else \
                (slice(1, None), slice(None, -1))
            a, b = tuple(a), tuple(b)
            edge = mask[a] & mask[b] & (z[a] - z[b] > np.float32(step))
            if not edge.any():
                continue
            top = np.stack([x[a][edge], y[a][edge], z[a][edge]])
            dx, dy = x[b][edge] - top[0], y[b][edge] - top[1]
            scale = np.minimum(1.0, reach[a][edge] / np.maximum(np.hypot(dx, dy), 1e-6))
            for share in (0.5, 1.0):
                out.append(np.stack([top[0] + share * scale * dx, top[1] + share * scale * dy,
                                     top[2]]))
    if not out:
        return np.zeros((3, 0), np.float32)
    return np.concatenate(out, axis=1).astype(np.float32)


def _full_blocks(mask: np.ndarray, block: int) -> np.ndarray:
    """Return per block of _quad_extents: all of its pixels are valid (and inside the image)."""
    height, width = mask.shape
    rows = -(-max(height - 1, 1) // block) * block + 1
    cols = -(-max(width - 1, 1) // block) * block + 1
    padded = np.zeros((rows, cols), bool)
    padded[:height, :width] = mask
    return _windows(padded, block, np.logical_and)


def quad_cuboids(planes, mask, config: ObstacleConfig | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the unmerged Alg. 5 cuboids: (Q, 3) centres and (Q, 3) sizes [m].

    planes: (3, H, W) world x, y, z [m]; mask: (H, W) bool. Quads whose top is not above
    floor_height are left out.
    """
    config = config if config is not None else ObstacleConfig()
    planes = organized_planes(planes)
    mask = organized_mask(mask, planes.shape[1:], 'mask')
    x0, x1, y0, y1, top, valid = _quad_extents(planes, mask, config.inflation)
    keep = valid & (top > np.float32(config.floor_height))
    low = np.stack([x0[keep], y0[keep], np.full(int(keep.sum()), config.floor_height)], axis=1)
    high = np.stack([x1[keep], y1[keep], top[keep]], axis=1).astype(np.float64)
    return (low + high) / 2, high - low


_NUMPY_ONLY = False  # the kernels' tests switch to the numpy versions


def rasterise_numpy(i0, i1, j0, j1, level, grid_x: int, grid_y: int) -> np.ndarray:
    """
    Compute _cell_levels' rasterisation of blocks with numpy (its reference in the tests).

    Most quads touch at most 2 x 2 cells: those go in four scatter passes; larger ones
    (at occlusion edges) are expanded cell by cell.
    """
    levels = np.zeros(grid_x * grid_y, np.int32)
    # the second row / column of a quad's 2 x 2 cells, or its first when it has only one
    i_next = np.minimum(i1, i0 + 1) * grid_y
    j_next = np.minimum(j1, j0 + 1)
    i_first = i0 * grid_y
    for cells in (i_first + j0, i_first + j_next, i_next + j0, i_next + j_next):
        np.maximum.at(levels, cells, level)
    large = np.flatnonzero((i1 - i0 > 1) | (j1 - j0 > 1))
    if len(large):
        span_i = (i1[large] - i0[large] + 1).astype(np.int64)
        span_j = (j1[large] - j0[large] + 1).astype(np.int64)
        per_quad = span_i * span_j
        owner = np.repeat(np.arange(len(large)), per_quad)
        offset = np.arange(len(owner)) - np.repeat(np.cumsum(per_quad) - per_quad, per_quad)
        row, col = np.divmod(offset, span_j[owner])
        cells = (i0[large][owner] + row) * grid_y + j0[large][owner] + col
        np.maximum.at(levels, cells, level[large][owner])
    return levels.reshape(grid_x, grid_y)


def _runs_to_boxes(levels: np.ndarray) -> tuple[np.ndarray, ...]:
    """
    Greedy merge of a (GX, GY) integer height grid; 0 = empty.

    Return per box: first and last row, first and last column (inclusive) and level.
    """
    rows, cols = levels.shape
    starts = np.ones((rows, cols), bool)
    starts[:, 1:] = levels[:, 1:] != levels[:, :-1]
    row_of, col_of = np.nonzero(starts)
    run_level = levels[row_of, col_of]
    flat_start = row_of * cols + col_of
    run_end = np.empty_like(flat_start)
    run_end[:-1] = flat_start[1:] - 1
    run_end[-1] = rows * cols - 1
    end_col = np.minimum(run_end, row_of * cols + cols - 1) - row_of * cols
    keep = run_level > 0
    row_of, col_of, end_col, run_level = row_of[keep], col_of[keep], end_col[keep], \
        run_level[keep]
    if len(row_of) == 0:
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, empty, empty
    order = np.lexsort((row_of, run_level, end_col, col_of))
    row_of, col_of, end_col, run_level = (row_of[order], col_of[order], end_col[order],
                                          run_level[order])
    new_box = np.ones(len(row_of), bool)
    new_box[1:] = ((col_of[1:] != col_of[:-1]) | (end_col[1:] != end_col[:-1])
                   | (run_level[1:] != run_level[:-1]) | (row_of[1:] != row_of[:-1] + 1))
    first = np.flatnonzero(new_box)
    last = np.empty_like(first)
    last[:-1] = first[1:] - 1
    last[-1] = len(row_of) - 1
    return row_of[first], row_of[last], col_of[first], end_col[first], run_level[first]


@kernel
def _merge_runs(levels):
    """
    Compute _runs_to_boxes, compiled: the same boxes in the same order.

    The runs' order of its lexsort (first column, last column, level, row) is that of one
    int64 key per run, which is unique (a row holds one run per first column).
    """
    rows, cols = levels.shape
    count = 0
    for r in range(rows):
        for c in range(cols):
            if levels[r, c] > 0 and (c == 0 or levels[r, c] != levels[r, c - 1]):
                count += 1
    row_of = np.empty(count, np.int64)
    col_of = np.empty(count, np.int64)
    end_col = np.empty(count, np.int64)
    run_level = np.empty(count, np.int64)
    n = 0
    top = 0
    for r in range(rows):
        c = 0
        while c < cols:
            end = c
            while end + 1 < cols and levels[r, end + 1] == levels[r, c]:
                end += 1
            if levels[r, c] > 0:
                row_of[n], col_of[n], end_col[n], run_level[n] = r, c, end, levels[r, c]
                top = max(top, run_level[n])
                n += 1
            c = end + 1
    key = ((col_of * cols + end_col) * (top + 1) + run_level) * rows + row_of
    order = np.argsort(key)
    starts = np.empty(count, np.bool_)
    for m in range(count):
        q, p = order[m], order[m - 1]
        starts[m] = m == 0 or col_of[q] != col_of[p] or end_col[q] != end_col[p] \
            or run_level[q] != run_level[p] or row_of[q] != row_of[p] + 1
    boxes = np.count_nonzero(starts)
    first_i = np.empty(boxes, np.int64)
    last_i = np.empty(boxes, np.int64)
    first_j = np.empty(boxes, np.int64)
    last_j = np.empty(boxes, np.int64)
    box_level = np.empty(boxes, np.int64)
    b = -1
    for m in range(count):
        q = order[m]
        if starts[m]:
            b += 1
            first_i[b], first_j[b], last_j[b] = row_of[q], col_of[q], end_col[q]
            box_level[b] = run_level[q]
        last_i[b] = row_of[q]
    return first_i, last_i, first_j, last_j, box_level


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
    when it is positive: the noise of one point averages out, a bump or a dome of a soft top
    wider than the window stays covered; with depth ((H, W) optical z [m]) and the frame's
    NoiseEstimate, pixels whose window mean rises above the plane by more than two standard
    errors of the noise get no cap (the region is not level there). Compiled passes
    (_absorb_near, _window_means, _cap_levels) compute region_caps_and_noise_numpy's values.
    """
    if _NUMPY_ONLY or np.asarray(planes).dtype != np.float32:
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
                          if noisy else 0.0, float(smoothing)])
    cap, level = _cap_levels(mask.shape, pixel, who, plane, local, window, depth_flat, bound,
                             noisy, constants)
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
def _cap_levels(shape, pixel, who, plane, local, window, depth, spread, noisy, constants):
    """
    Return region_caps_and_noise_numpy's (H, W) float32 caps and plane levels (compiled).

    constants: region_margin [m], the noise's float32 diff_per_z2 [1/m], the window size.
    """
    cap = np.full(shape, np.inf, np.float32).ravel()
    level = np.full(shape, -np.inf, np.float32).ravel()
    margin, per_z2, size = constants[0], np.float32(constants[1]), constants[2]
    for m in range(len(pixel)):
        p = pixel[m]
        value = np.float32(plane[m] + margin + max(local[m], 0.0))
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
    coefs = plane_fits_numpy(owner, x, y, z, len(regions))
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
    cap[inside] = plane_inside + config.region_margin + np.maximum(local_inside, 0.0)
    if noise is not None and depth is not None:
        # where the region rises above its plane by more than the window mean's noise (two
        # standard errors), it is not level there (a ramp's foot, a bump): no cap
        sigma = noise.diff_rms(np.asarray(depth)[inside]).astype(np.float64) / np.sqrt(2.0)
        error = sigma * np.sqrt(4.0 / np.maximum(count_inside * smoothing * smoothing, 1.0))
        # spatially correlated noise moves window means more than independent samples would:
        # the region's own spread of its window means (robust: 1.4826 x their median
        # absolute deviation) bounds what its noise explains
        owner_inside = owner.reshape(shape)[inside]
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
    if _NUMPY_ONLY:
        return plane_fits_numpy(owner, x, y, z, count)
    moments, origin = _label_sums(np.stack([x, y, z]), np.ascontiguousarray(owner, np.int64),
                                  int(count))
    sums = np.vstack([np.zeros((1, moments.shape[1])), moments])
    n, su, sv, sw, suu, suv, suw, svv, svw = sums.T[:9]
    return _solve_planes(n, su, sv, sw, suu, suv, svv, suw, svw, origin)


def _solve_planes(n, su, sv, sw, suu, suv, svv, suw, svw, origin) -> np.ndarray:
    """Return _plane_fits' (K + 1, 3) planes from the per-owner sums about origin (3,)."""
    normal = np.empty((len(n), 3, 3))
    normal[:, 0] = np.stack([n, su, sv], axis=1)
    normal[:, 1] = np.stack([su, suu, suv], axis=1)
    normal[:, 2] = np.stack([sv, suv, svv], axis=1)
    rhs = np.stack([sw, suw, svw], axis=1)
    normal += np.eye(3) * 1e-12
    normal[n < 3] = np.eye(3)
    rhs[n < 3] = 0.0
    local = np.linalg.solve(normal, rhs[:, :, None])[:, :, 0]
    coefs = np.stack([local[:, 0] + origin[2] - local[:, 1] * origin[0]
                      - local[:, 2] * origin[1], local[:, 1], local[:, 2]], axis=1)
    coefs[0] = 0.0
    return coefs


def plane_fits_numpy(owner: np.ndarray, x, y, z, count: int) -> np.ndarray:
    """Compute _plane_fits with numpy bincounts (its reference in the tests)."""
    chosen = np.flatnonzero(owner)
    who = owner[chosen]
    origin = np.array([x[chosen[0]], y[chosen[0]], z[chosen[0]]], np.float64)
    u, v, w = (np.asarray(a[chosen], np.float64) - o for a, o in zip((x, y, z), origin))

    def total(weights=None):
        return np.bincount(who, weights=weights, minlength=count + 1)

    n = total().astype(np.float64)
    return _solve_planes(n, total(u), total(v), total(w), total(u * u), total(u * v),
                         total(v * v), total(u * w), total(v * w), origin)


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


def estimate_obstacles(planes, mask, container: Container | None = None,
                       config: ObstacleConfig | None = None, cap=None, depth=None,
                       noise=None, noise_ratio: float = 1.0, plane=None,
                       viewpoint=None) -> ObstacleMap:
    """
    Return the merged obstacle boxes of an organized world cloud.

    planes: (3, H, W) float32 world x, y, z [m]; mask: (H, W) bool, points to use;
    container: appended as known boxes when config.include_container (None: no container);
    cap: optional (H, W) highest height a pixel raises its cuboids to [m] (region_caps);
    depth, noise: optional (H, W) optical z [m] and the frame's NoiseEstimate (own_slack_sigmas);
    noise_ratio: the noise RMS over the neighbour differences' prediction [1]; plane: optional
    (H, W) region plane height per capped pixel [m] (both from region_caps_and_noise);
    viewpoint: optional (3,) camera origin, world [m] (face_sigmas; None: no face points).
    Two compiled passes (_block_extents over the pixels, _cell_levels over blocks, pixels and
    cells) compute estimate_obstacles_numpy's boxes in its float32 arithmetic.
    """
    config = config if config is not None else ObstacleConfig()
    planes = organized_planes(planes)
    mask = organized_mask(mask, planes.shape[1:], 'mask')
    float32_caps = all(a is None or np.asarray(a).dtype == np.float32 for a in (cap, plane))
    if _NUMPY_ONLY or not float32_caps:
        return estimate_obstacles_numpy(planes, mask, container, config, cap, depth, noise,
                                        noise_ratio, plane, viewpoint)
    centers, sizes = [], []
    merged = blocks = 0
    if mask.any():
        x, y, z = (np.ascontiguousarray(planes[i]) for i in range(3))
        mask = np.ascontiguousarray(mask)
        no_grid = np.zeros((1, 1), np.float32)
        cap_grid = no_grid if cap is None else np.ascontiguousarray(cap)
        plane_grid = no_grid if cap is None or plane is None else np.ascontiguousarray(plane)
        walls = config.own_points and config.include_container and container is not None
        half_x, half_y = ((np.float32(v / 2) for v in container.inner_size) if walls
                          else (np.float32(np.inf),) * 2)
        surface = np.array([cap is not None, cap is not None and plane is not None, walls])
        face = _face_constants(config, walls, depth, noise, noise_ratio, viewpoint)
        bounds = np.concatenate([np.array([half_x, half_y, np.float32(config.floor_height),
                                           np.float32((config.inflation - 1.0) / 2.0),
                                           np.float32(config.edge_step)], np.float32), face])
        face_depth = (np.ascontiguousarray(depth, np.float32) if face[2] > 0
                      else np.zeros((1, 1), np.float32))
        slabs = _empty_slabs(face, half_x, half_y)
        extents, full_block, smooth, heights, measured, observer = _block_extents(
            x, y, z, mask, cap_grid, plane_grid, surface, bounds, config.quad_block,
            face_depth, slabs)
        blocks = extents.shape[1]
        _append_slabs(centers, sizes, slabs, container, config)
    if blocks:
        cell = config.cell_size
        # the guard keeps float32 rounding from uncovering a point
        origin_x = np.floor((float(extents[0].min()) - _GUARD) / cell) * cell
        origin_y = np.floor((float(extents[2].min()) - _GUARD) / cell) * cell
        grow = int(np.ceil(config.shadow_margin / cell - 1e-9))
        levels = _levels_compiled(x, y, heights, measured, mask, cap_grid, observer, surface,
                                  extents, full_block, smooth, origin_x, origin_y, grow, config,
                                  depth, noise, noise_ratio, viewpoint)
        origin_x -= grow * cell
        origin_y -= grow * cell
        low, high = _level_boxes(levels, origin_x, origin_y, cell, config, _merge_runs)
        centers.append((low + high) / 2)
        sizes.append(high - low)
        merged = len(low)
    return _with_container(centers, sizes, container, config, blocks, merged)


def _face_constants(config: ObstacleConfig, walls: bool, depth, noise, noise_ratio: float,
                    viewpoint) -> np.ndarray:
    """
    Return (6,) float32: camera x, y, face_sigmas x ratio / sqrt(2), diff_per_z2 and more.

    The last two: face_depth, face_stretch. The noise RMS at optical depth d is the fourth
    times d^2 times the third over face_sigmas; all 0 (no face points) without walls, noise,
    depth or viewpoint.
    """
    if not (walls and noise is not None and depth is not None and viewpoint is not None
            and config.face_sigmas > 0 and noise.diff_per_z2 > 0):
        return np.zeros(6, np.float32)
    camera = np.asarray(viewpoint, np.float64).reshape(-1)
    return np.array([camera[0], camera[1], config.face_sigmas * noise_ratio / np.sqrt(2.0),
                     noise.diff_per_z2, config.face_depth, config.face_stretch], np.float32)


def _empty_slabs(face: np.ndarray, half_x: float, half_y: float) -> np.ndarray:
    """
    Return (4, B, 2) float32 -inf: the slabs of each wall face's stretches, to be filled.

    Per face +x, -x, +y, -y and stretch of face_stretch along it (from its -y or -x end) the
    slab's depth and height, raised by the face points; B covers the longer face (1 without
    face points).
    """
    if not face[2] > 0:
        return np.full((4, 1, 2), -np.inf, np.float32)
    longest = 2.0 * max(float(half_x), float(half_y))
    return np.full((4, int(np.ceil(longest / float(face[5]))) + 1, 2), -np.inf, np.float32)


@kernel
def _stretch(along, half, length, count):
    """Return the stretch of a face point at along [m] (float64; within 0 .. count - 1)."""
    index = int(np.floor((np.float64(along) + np.float64(half)) / np.float64(length)))
    return min(max(index, 0), count - 1)


def _face_sides_numpy(planes, mask, depth, half_x, half_y, face) -> tuple:
    """Return (H, W) _face_side per point (0: none) and its (H, W) float32 offset [m]."""
    x, y = planes[0], planes[1]
    depth = np.asarray(depth, np.float32)
    noise = face[2] * (face[3] * depth * depth)
    beyond = (np.abs(x) > half_x) | (np.abs(y) > half_y)
    sides, offsets = [], []
    for axis, values, half, camera in ((0, x, half_x, face[0]), (1, y, half_y, face[1])):
        side = np.zeros(mask.shape, np.int64)
        offset = np.zeros(mask.shape, np.float32)
        plus = (values > 0) & (values > camera) & ((half - values) * depth
                                                   <= noise * (values - camera))
        plus &= half - values <= face[4]
        minus = (values < 0) & (values < camera) & ((half + values) * depth
                                                    <= noise * (camera - values))
        minus &= half + values <= face[4]
        side[plus], offset[plus] = 2 * axis + 1, (half - values)[plus]
        side[minus], offset[minus] = 2 * axis + 2, (half + values)[minus]
        sides.append(side)
        offsets.append(offset)
    first = (sides[0] > 0) & ((sides[1] == 0) | (offsets[0] <= offsets[1]))
    side = np.where(first, sides[0], sides[1])
    offset = np.where(first, offsets[0], offsets[1])
    inside = mask & ~beyond
    return np.where(inside, side, 0), offset


def face_points_numpy(planes, mask, depth, half_x, half_y, face, step) -> tuple:
    """
    Return (H, W) bool: the points that lie on a container wall's inner face (face_sigmas).

    planes: (3, H, W) float32 world points, capped (not lowered) [m]; half_x, half_y: the
    inner half extents [m] (float32); face: _face_constants; step: edge_step [m]. Also the
    (4, B, 2) float32 face slabs (_empty_slabs, _lower_face_points'). The numpy version of
    _block_extents' face points.
    """
    x, y, z = planes
    side, offset = _face_sides_numpy(planes, mask, depth, half_x, half_y, face)
    on = side > 0
    beyond = (np.abs(x) > half_x) | (np.abs(y) > half_y)
    other = mask & ~beyond & ~on
    held = np.zeros(mask.shape, bool)
    floor = z - np.float32(step)
    height, width = mask.shape
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        rows = slice(max(-dr, 0), height - max(dr, 0))
        cols = slice(max(-dc, 0), width - max(dc, 0))
        near = (slice(max(dr, 0), height + min(dr, 0)), slice(max(dc, 0), width + min(dc, 0)))
        held[rows, cols] |= other[near] & (z[near] >= floor[rows, cols])
    lowered = on & ~held
    slabs = _empty_slabs(face, half_x, half_y)
    count = slabs.shape[1]
    for k in range(4):
        chosen = lowered & (side == k + 1)
        if not chosen.any():
            continue
        along, half = (y, half_y) if k < 2 else (x, half_x)
        index = np.floor((along[chosen].astype(np.float64) + np.float64(half))
                         / np.float64(face[5])).astype(np.int64)
        index = np.clip(index, 0, count - 1)
        np.maximum.at(slabs[k, :, 0], index, offset[chosen])
        np.maximum.at(slabs[k, :, 1], index, z[chosen])
    return lowered, slabs


def _append_slabs(centers: list, sizes: list, slabs: np.ndarray, container: Container | None,
                  config: ObstacleConfig) -> None:
    """
    Append boxes along the wall faces whose points were lowered: they stay covered.

    slabs: (4, B, 2) per face +x, -x, +y, -y and stretch of face_stretch along it the largest
    offset of those points inside the face and their highest height [m] (_empty_slabs). A
    stretch's box reaches from the face that offset (plus _GUARD, rounded up to _SLAB_DEPTH)
    over the stretch, from the floor to the height rounded up to height_step; neighbouring
    stretches of the same depth and height are one box (_slab_boxes, compiled).
    """
    if container is None or not np.isfinite(slabs[:, :, 0]).any():
        return
    half_x, half_y = (v / 2 for v in container.inner_size)
    center, size = _slab_boxes(slabs, np.array([half_x, half_y, config.floor_height,
                                                config.height_step, config.face_stretch,
                                                _GUARD, _SLAB_DEPTH]))
    centers.append(center)
    sizes.append(size)


def load_kernels() -> None:
    """
    Compile (or load from numba's cache) the kernels a warm-up frame leaves out.

    The wall-face slabs are built only where points lie on a container wall's inner face,
    which the pipeline's synthetic warm-up frame has none of.
    """
    slabs = np.full((4, 1, 2), -np.inf, np.float32)
    slabs[0, 0] = 0.001, 0.1
    _slab_boxes(slabs, np.array([0.3, 0.2, 0.0, 0.01, 0.02, _GUARD, _SLAB_DEPTH]))


@kernel
def _slab_boxes(slabs, constants):
    """
    Return the (M, 3) centres and sizes of _append_slabs' boxes (float64).

    constants: inner half x, half y, floor, height_step, face_stretch, _GUARD, _SLAB_DEPTH.
    """
    half_x, half_y, floor, step, length, guard, unit = (
        constants[0], constants[1], constants[2], constants[3], constants[4], constants[5],
        constants[6])
    count = slabs.shape[1]
    center = np.empty((4 * count, 3))
    size = np.empty((4 * count, 3))
    boxes = 0
    for k in range(4):
        b = 0
        while b < count:
            if not np.isfinite(slabs[k, b, 0]):
                b += 1
                continue
            depth = np.ceil((np.float64(slabs[k, b, 0]) + guard) / unit) * unit
            top = floor + max(np.ceil((np.float64(slabs[k, b, 1]) + guard - floor) / step),
                              1.0) * step
            last = b
            while last + 1 < count and np.isfinite(slabs[k, last + 1, 0]):
                after = np.ceil((np.float64(slabs[k, last + 1, 0]) + guard) / unit) * unit
                above = floor + max(np.ceil((np.float64(slabs[k, last + 1, 1]) + guard - floor)
                                            / step), 1.0) * step
                if after != depth or above != top:
                    break
                last += 1
            half_along = half_y if k < 2 else half_x
            low = b * length - half_along - guard
            high = (last + 1) * length - half_along + guard
            sign = 1.0 if k % 2 == 0 else -1.0
            inner = sign * ((half_x if k < 2 else half_y) - depth / 2)
            across, along = (0, 1) if k < 2 else (1, 0)
            center[boxes, across], center[boxes, along] = inner, (low + high) / 2
            size[boxes, across], size[boxes, along] = depth, high - low
            center[boxes, 2], size[boxes, 2] = (floor + top) / 2, top - floor
            boxes += 1
            b = last + 1
    return center[:boxes].copy(), size[:boxes].copy()


_SLAB_DEPTH = 0.0001  # [m] a stretch's slab depth is rounded up to this (fewer boxes)


def _levels_compiled(x, y, z, measured, mask, cap, observer, surface, extents, full_block,
                     smooth, origin_x: float, origin_y: float, grow: int,
                     config: ObstacleConfig, depth, noise, noise_ratio: float,
                     viewpoint=None) -> np.ndarray:
    """Return the (GX + 2 grow, GY + 2 grow) int32 merge grid of estimate_obstacles_numpy."""
    cell = config.cell_size
    reached = noise is not None and depth is not None and noise.pitch > 0
    sigmas = (config.own_points and noise is not None and depth is not None
              and config.own_slack_sigmas > 0)
    depth_grid = (np.ascontiguousarray(depth, np.float32) if reached or sigmas
                  else np.zeros((1, 1), np.float32))
    along_ray = config.ray_slack and viewpoint is not None
    options = np.array([config.own_points, reached, sigmas, config.fill_unobserved_only,
                        grow, config.shadow_run, surface[0], along_ray], np.int64)
    camera = (np.asarray(viewpoint, np.float32).reshape(3) if along_ray
              else np.zeros(3, np.float32))
    constants = np.array([
        np.float32(origin_x + _GUARD), np.float32(origin_x - _GUARD),
        np.float32(origin_y + _GUARD), np.float32(origin_y - _GUARD),
        np.float32(origin_x), np.float32(origin_y), np.float32(1.0 / cell), np.float32(_GUARD),
        np.float32(config.floor_height), np.float32(1.0 / config.height_step),
        np.float32(config.own_slack),
        np.float32(config.own_slack_sigmas * noise_ratio / np.sqrt(2.0)) if sigmas else 0.0,
        np.float32(noise.diff_per_z2) if noise is not None else 0.0,
        np.float32(noise.pitch) if noise is not None else 0.0,
        np.float32(config.edge_step), np.float32(cell), np.float32(config.observed_share),
        camera[0], camera[1], camera[2]], np.float32)
    return _cell_levels(x, y, z, measured, mask, cap, observer, depth_grid, extents,
                        full_block, smooth, options, constants, float(cell))


@kernel
def _surface_height(height, limit, plane, px, py, capped, planed, walls, half_x, half_y,
                    floor):
    """
    Return a pixel's height as estimate_obstacles_numpy raises and lowers it (float32).

    Capped at its cap limit (capped), at its cap where its plane height is finite (planed),
    at the floor beyond the container's inner half extents (walls); the flags are scalars
    (an array passed to a per-pixel helper costs more than the helper's work).
    """
    if capped:
        if limit < height:
            height = limit
        if planed and np.isfinite(plane):
            height = limit
    if walls and (abs(px) > half_x or abs(py) > half_y):
        if floor < height:
            height = floor
    return height


@kernel
def _block_extents(x, y, z, mask, cap, plane, surface, bounds, block, depth, slabs):
    """
    Return the kept blocks of _quad_extents: (5, B) float32 inflated x0, x1, y0, y1 and top.

    Also (B,) bool: all of the block's pixels are valid (_full_blocks), and its height span is
    at most bounds[4] (edge_step), in row-major block order; kept: valid with the top above
    the floor bounds[2]; bounds[3]: the inflation's half growth (k - 1) / 2; bounds[5:10]:
    _face_constants (bounds[7] 0: no face points, then depth may be (1, 1); face points are
    lowered as the points beyond the walls). Last the (H, W)
    heights of _surface_height (valid pixels only) that the later passes use, and the same
    without the walls lowered (the bridged runs' ends: a grazing ray meets a wall where it is);
    and (H, W) bool: the pixel has a finite cap at or above its z (observed_cells_numpy's);
    slabs: the (4, B, 2) face slabs of _empty_slabs, filled by _lower_face_points.
    """
    height, width = mask.shape
    rows = (max(height - 1, 1) + block - 1) // block
    cols = (max(width - 1, 1) + block - 1) // block
    extents = np.empty((5, rows * cols), np.float32)
    full = np.empty(rows * cols, np.bool_)
    smooth = np.empty(rows * cols, np.bool_)
    heights = np.empty((height, width), np.float32)
    measured = np.empty((height, width), np.float32)
    observer = np.zeros((height, width), np.bool_)
    inf = np.float32(np.inf)
    capped, planed, walls = surface[0], surface[1], surface[2]
    for r in range(height):
        for c in range(width):
            if mask[r, c]:
                observer[r, c] = capped and np.isfinite(cap[r, c]) and z[r, c] <= cap[r, c]
                limit = cap[r, c] if capped else inf
                level = plane[r, c] if planed else inf
                heights[r, c] = _surface_height(z[r, c], limit, level, x[r, c], y[r, c],
                                                capped, planed, walls, bounds[0], bounds[1],
                                                bounds[2])
                measured[r, c] = _surface_height(z[r, c], limit, level, x[r, c], y[r, c],
                                                 capped, planed, walls, inf, inf, bounds[2])
    if bounds[7] > 0:
        _lower_face_points(x, y, mask, depth, heights, measured, bounds, slabs)
    kept = 0
    for row in range(rows):
        first_r = row * block
        end_r = min(first_r + block + 1, height)
        for col in range(cols):
            first_c = col * block
            end_c = min(first_c + block + 1, width)
            x0, x1, y0, y1, top, bottom = inf, -inf, inf, -inf, -inf, inf
            seen = False
            whole = end_r - first_r == block + 1 and end_c - first_c == block + 1
            for r in range(first_r, end_r):
                for c in range(first_c, end_c):
                    if not mask[r, c]:
                        whole = False
                        continue
                    seen = True
                    x0, x1 = min(x0, x[r, c]), max(x1, x[r, c])
                    y0, y1 = min(y0, y[r, c]), max(y1, y[r, c])
                    top, bottom = max(top, heights[r, c]), min(bottom, heights[r, c])
            if not seen or not top > bounds[2]:
                continue
            dx = (x1 - x0) * bounds[3]
            dy = (y1 - y0) * bounds[3]
            extents[0, kept], extents[1, kept] = x0 - dx, x1 + dx
            extents[2, kept], extents[3, kept] = y0 - dy, y1 + dy
            extents[4, kept] = top
            full[kept] = whole
            smooth[kept] = (top - bottom) <= bounds[4]
            kept += 1
    return (extents[:, :kept].copy(), full[:kept].copy(), smooth[:kept].copy(), heights,
            measured, observer)


@kernel
def _face_side(px, py, d, half_x, half_y, camera_x, camera_y, sigmas, per_z2, deepest):
    """
    Return the face a point inside the walls lies on (_face_points_numpy) and its offset.

    1, 2: the +x and -x faces, 3, 4: the +y and -y faces, 0: none; on two, the nearer (x when
    equal). The arguments after d: _block_extents' bounds[0], [1], [5:10].
    """
    noise = sigmas * (per_z2 * d * d)
    side_x, offset_x = _axis_face(px, half_x, camera_x, d, noise, deepest)
    side_y, offset_y = _axis_face(py, half_y, camera_y, d, noise, deepest)
    if side_x > 0 and (side_y == 0 or offset_x <= offset_y):
        return side_x, offset_x
    if side_y > 0:
        return side_y + 2, offset_y
    return 0, offset_y


@kernel
def _axis_face(value, half, camera, d, noise, deepest):
    """
    Return 1 (+ face), 2 (- face) or 0 along one axis, and the offset inside the face.

    deepest: the largest offset of a face point [m].
    """
    if value > 0 and value > camera and (half - value) * d <= noise * (value - camera) \
            and half - value <= deepest:
        return 1, half - value
    if value < 0 and value < camera and (half + value) * d <= noise * (camera - value) \
            and half + value <= deepest:
        return 2, half + value
    return 0, np.float32(0.0)


@kernel
def _lower_face_points(x, y, mask, depth, heights, measured, bounds, slabs):
    """
    Lower _face_points_numpy's points in heights to the floor bounds[2] (in place).

    slabs: (4, B, 2) float32 per face 1-4 (_face_side) and stretch of bounds[10] along it
    the largest offset inside it and the highest measured height of its lowered points,
    raised in place (face_points_numpy's). Only the points within bounds[9] (face_depth)
    of a face can lie on it: the others skip _face_side.
    """
    height, width = mask.shape
    # per pixel: 0 not a point inside the walls, 1 a point off the faces, 2-5 on face 1-4
    state = np.zeros((height, width), np.int8)
    rows = np.empty(height * width, np.int64)
    cols = np.empty(height * width, np.int64)
    offset = np.empty(height * width, np.float32)
    found = 0
    for r in range(height):
        for c in range(width):
            if not (mask[r, c] and abs(x[r, c]) <= bounds[0] and abs(y[r, c]) <= bounds[1]):
                continue
            state[r, c] = 1
            if bounds[0] - abs(x[r, c]) > bounds[9] and bounds[1] - abs(y[r, c]) > bounds[9]:
                continue
            on, off = _face_side(x[r, c], y[r, c], depth[r, c], bounds[0], bounds[1], bounds[5],
                                 bounds[6], bounds[7], bounds[8], bounds[9])
            if on > 0:
                state[r, c] = on + 1
                rows[found], cols[found], offset[found] = r, c, off
                found += 1
    for m in range(found):
        r, c = rows[m], cols[m]
        low = measured[r, c] - bounds[4]
        if (r + 1 < height and state[r + 1, c] == 1 and measured[r + 1, c] >= low) \
                or (r > 0 and state[r - 1, c] == 1 and measured[r - 1, c] >= low) \
                or (c + 1 < width and state[r, c + 1] == 1 and measured[r, c + 1] >= low) \
                or (c > 0 and state[r, c - 1] == 1 and measured[r, c - 1] >= low):
            continue
        if bounds[2] < heights[r, c]:
            heights[r, c] = bounds[2]
        k = state[r, c] - 2
        if k < 2:
            b = _stretch(y[r, c], bounds[1], bounds[10], slabs.shape[1])
        else:
            b = _stretch(x[r, c], bounds[0], bounds[10], slabs.shape[1])
        slabs[k, b, 0] = max(slabs[k, b, 0], offset[m])
        slabs[k, b, 1] = max(slabs[k, b, 1], measured[r, c])


@kernel
def _cell_levels(x, y, z, measured, mask, cap, observer, depth, extents, full, smooth,
                 options, constants, cell):
    """
    Return estimate_obstacles_numpy's merge grid from the blocks of _block_extents.

    z, measured: the heights of _surface_height with and without the walls lowered; options:
    own_points, reach from the noise, slack from the noise, fill_unobserved_only, the shadow
    growth [cells], shadow_run, capped; constants: see _levels_compiled.
    """
    own_points, fill_unobserved, grow = options[0] != 0, options[3] != 0, options[4]
    count = extents.shape[1]
    i0 = np.empty(count, np.int64)
    i1 = np.empty(count, np.int64)
    j0 = np.empty(count, np.int64)
    j1 = np.empty(count, np.int64)
    block_level = np.empty(count, np.int32)
    scale = constants[6]
    grid_x = grid_y = 0
    for q in range(count):
        i0[q] = max(np.int32(np.floor((extents[0, q] - constants[0]) * scale)), 0)
        i1[q] = np.int32(np.floor((extents[1, q] - constants[1]) * scale))
        j0[q] = max(np.int32(np.floor((extents[2, q] - constants[2]) * scale)), 0)
        j1[q] = np.int32(np.floor((extents[3, q] - constants[3]) * scale))
        block_level[q] = max(np.int32(np.ceil((extents[4, q] + constants[7] - constants[8])
                                              * constants[9])), 1)
        grid_x, grid_y = max(grid_x, i1[q] + 1), max(grid_y, j1[q] + 1)
    levels = np.zeros((grid_x, grid_y), np.int32)
    smooth_levels = np.zeros((grid_x, grid_y), np.int32)
    touched = np.zeros((grid_x, grid_y), np.int32)
    for q in range(count):
        kind = 1 if full[q] else 2
        for a in range(i0[q], min(i1[q], grid_x - 1) + 1):
            for b in range(j0[q], min(j1[q], grid_y - 1) + 1):
                levels[a, b] = max(levels[a, b], block_level[q])
                touched[a, b] = max(touched[a, b], kind)
                if smooth[q]:
                    smooth_levels[a, b] = max(smooth_levels[a, b], block_level[q])
    has = np.zeros((grid_x, grid_y), np.bool_)
    if own_points:
        own = _own_cells(x, y, z, measured, mask, cap, observer, depth, has, options,
                         constants, cell)
        for a in range(grid_x):
            for b in range(grid_y):
                if has[a, b]:
                    levels[a, b] = max(own[a, b], smooth_levels[a, b])
    if grow == 0:
        return levels
    out = np.zeros((grid_x + 2 * grow, grid_y + 2 * grow), np.int32)
    for a in range(-grow, grid_x + grow):
        for b in range(-grow, grid_y + grow):
            inside = 0 <= a < grid_x and 0 <= b < grid_y
            if fill_unobserved and inside and (touched[a, b] == 1 or has[a, b]):
                out[a + grow, b + grow] = levels[a, b]
                continue
            highest = 0
            for c in range(max(a - grow, 0), min(a + grow, grid_x - 1) + 1):
                for d in range(max(b - grow, 0), min(b + grow, grid_y - 1) + 1):
                    highest = max(highest, levels[c, d])
            out[a + grow, b + grow] = highest
    return out


@kernel
def _own_cells(x, y, z, measured, mask, cap, observer, depth, has, options, constants, cell):
    """
    Return own_levels_numpy's (GX, GY) own levels and fill has (the grid's shape).

    From the valid points (raised by their slack when outside every region), the bridged runs
    (_run_samples, float64 segments, float32 points) and, with reach, the step edges
    (edge_samples_numpy's float32 points) in one pass over the pixels: each pixel raises its
    own point, then the samples of the run that ends at it and of its edges (levels are
    maxima: the order does not matter). The extra points' reach, the median reach, is found
    when the first of them is.
    """
    reached, sigmas, longest, capped = options[1] != 0, options[2] != 0, options[5], \
        options[6] != 0
    along_ray = options[7] != 0
    observing = reached and capped and constants[16] > 0
    grid_x, grid_y = has.shape
    own = np.zeros((grid_x, grid_y), np.int32)
    height, width = mask.shape
    fill = constants[15]
    fill_known = not reached
    origin_x, origin_y, scale, step = constants[4], constants[5], constants[6], constants[14]
    guard, floor, per_step = constants[7], constants[8], constants[9]
    slack_floor, slack_sigmas, per_z2 = constants[10], constants[11], constants[12]
    pitch, share = constants[13], constants[16]
    for r in range(height):
        last = -1
        for c in range(width):
            if not mask[r, c]:
                continue
            pz = z[r, c]
            px, py = x[r, c], y[r, c]
            reach = pitch * depth[r, c] + guard if reached else fill
            square = reach  # the point's own square; the extra samples keep the plain reach
            # a point lowered onto the floor for lying on a wall stands at the floor: the wall's
            # box holds it, no slack
            if (not capped or np.isinf(cap[r, c])) and not pz < measured[r, c]:
                slack = slack_floor
                if sigmas:
                    d = depth[r, c]
                    noisy = slack_sigmas * (per_z2 * d * d)
                    slack = max(slack, noisy)
                    if along_ray and reached:
                        square = reach + noisy * _horizontal_share(px, py, pz, constants)
                pz = pz + slack
            i = int(np.floor((px - origin_x) * scale))
            j = int(np.floor((py - origin_y) * scale))
            if 0 <= i < grid_x and 0 <= j < grid_y:
                has[i, j] = True
                if observing and observer[r, c]:
                    _mark_square(has, px, py, reach * share, origin_x, origin_y, scale)
                level = _point_level(pz, guard, floor, per_step)
                # _raise_square by hand: a per-pixel helper taking an array costs more
                a0, a1, b0, b1 = _square_cells(px, py, square, origin_x, origin_y, scale, grid_x,
                                               grid_y)
                if not reached:
                    own[i, j] = max(own[i, j], level)
                elif a1 - a0 <= 1 and b1 - b0 <= 1:
                    own[a0, b0] = max(own[a0, b0], level)
                    own[a0, b1] = max(own[a0, b1], level)
                    own[a1, b0] = max(own[a1, b0], level)
                    own[a1, b1] = max(own[a1, b1], level)
                else:
                    _raise_square(own, px, py, square, level, origin_x, origin_y, scale)
            if longest >= 1 and last >= 0 and 1 < c - last <= longest + 1 \
                    and (measured[r, c] - measured[r, last] > step
                         or z[r, c] - z[r, last] > step):
                if not fill_known:
                    fill, fill_known = _median_reach(mask, depth, constants), True
                _raise_run(own, has, x, y, measured, r, last, c, fill, reached, constants, cell)
            last = c
    if reached:
        _raise_edges(own, has, x, y, z, mask, depth, fill, fill_known, constants)
        return own
    grown = np.zeros((grid_x, grid_y), np.int32)  # scipy's 3 x 3 maximum_filter, zeros outside
    for a in range(grid_x):
        for b in range(grid_y):
            for c in range(max(a - 1, 0), min(a + 1, grid_x - 1) + 1):
                for d in range(max(b - 1, 0), min(b + 1, grid_y - 1) + 1):
                    grown[a, b] = max(grown[a, b], own[c, d])
    return grown


@kernel
def _point_level(pz, guard, floor, per_step):
    """Return the merge grid level of a point at height pz [m] (at least 0, int32)."""
    return np.int32(max(int(np.ceil((pz + guard - floor) * per_step)), 0))


@kernel
def _horizontal_share(px, py, pz, constants):
    """Return the horizontal part of the unit ray from the viewpoint (constants 17..19)."""
    dx, dy, dz = px - constants[17], py - constants[18], pz - constants[19]
    across = np.float32(np.sqrt(dx * dx + dy * dy))
    return across / max(np.float32(np.sqrt(dx * dx + dy * dy + dz * dz)), np.float32(1e-6))


@kernel
def _raise_point(own, has, px, py, pz, half, reached, constants):
    """Raise own by an extra point (a run's or an edge's sample) and mark its cell in has."""
    grid_x, grid_y = has.shape
    origin_x, origin_y, scale = constants[4], constants[5], constants[6]
    i = int(np.floor((px - origin_x) * scale))
    j = int(np.floor((py - origin_y) * scale))
    if i < 0 or i >= grid_x or j < 0 or j >= grid_y:
        return
    has[i, j] = True
    level = _point_level(pz, constants[7], constants[8], constants[9])
    if reached:
        _raise_square(own, px, py, half, level, origin_x, origin_y, scale)
    else:
        own[i, j] = max(own[i, j], level)


@kernel
def _raise_run(own, has, x, y, measured, r, last, c, fill, reached, constants, cell):
    """Raise own by the samples of the bridged run from (r, last) to (r, c) (_run_samples')."""
    sx, sy, sz = np.float64(x[r, last]), np.float64(y[r, last]), np.float64(measured[r, last])
    ex, ey, ez = np.float64(x[r, c]), np.float64(y[r, c]), np.float64(measured[r, c])
    steps = np.int64(np.ceil(np.hypot(ex - sx, ey - sy) / (0.25 * cell))) + 1
    for k in range(steps):
        share = k / max(steps - 1, 1)
        _raise_point(own, has, np.float32(sx + (ex - sx) * share),
                     np.float32(sy + (ey - sy) * share), np.float32(sz + (ez - sz) * share),
                     fill, reached, constants)


@kernel
def _raise_edges(own, has, x, y, z, mask, depth, fill, fill_known, constants):
    """
    Raise own by the step edges: from each valid pixel down to its valid 4-neighbours.

    Every pair of neighbours is looked at once (a - b > step is b - a < -step exactly); the
    median reach fill is found at the first edge unless fill_known.
    """
    height, width = mask.shape
    step = constants[14]
    for r in range(height):
        for c in range(width):
            if not mask[r, c]:
                continue
            for rr, cc in ((r + 1, c), (r, c + 1)):
                if rr >= height or cc >= width or not mask[rr, cc]:
                    continue
                drop = z[r, c] - z[rr, cc]
                if not (drop > step or drop < -step):
                    continue
                if not fill_known:
                    fill, fill_known = _median_reach(mask, depth, constants), True
                if drop > step:
                    _raise_edge(own, has, x, y, z, depth, r, c, rr, cc, fill, constants)
                else:
                    _raise_edge(own, has, x, y, z, depth, rr, cc, r, c, fill, constants)


@kernel
def _raise_edge(own, has, x, y, z, depth, r, c, rr, cc, fill, constants):
    """Raise own by the two samples of the step edge from (r, c) towards (rr, cc)."""
    reach = constants[13] * depth[r, c] + constants[7]
    dx, dy = x[rr, cc] - x[r, c], y[rr, cc] - y[r, c]
    toward = min(np.float32(1.0), reach / max(
        np.float32(np.sqrt(dx * dx + dy * dy)), np.float32(1e-6)))
    for k in range(2):
        share = np.float32(0.5) if k == 0 else np.float32(1.0)
        _raise_point(own, has, x[r, c] + share * toward * dx, y[r, c] + share * toward * dy,
                     z[r, c], fill, True, constants)


@kernel
def _mark_square(has, px, py, half, origin_x, origin_y, scale):
    """Set has over the cells of the square of half edge half about (px, py) (clipped)."""
    grid_x, grid_y = has.shape
    a0, a1, b0, b1 = _square_cells(px, py, half, origin_x, origin_y, scale, grid_x, grid_y)
    for a in range(a0, a1 + 1):
        for b in range(b0, b1 + 1):
            has[a, b] = True


@kernel
def _raise_square(own, px, py, half, level, origin_x, origin_y, scale):
    """
    Raise own to level over the cells of the square of half edge half about (px, py).

    A square within one cell per axis (a point's square at the usual reach) touches at most
    2 x 2 cells: their four maxima go without loops (a cell met twice takes the same level).
    """
    grid_x, grid_y = own.shape
    a0, a1, b0, b1 = _square_cells(px, py, half, origin_x, origin_y, scale, grid_x, grid_y)
    if a1 - a0 <= 1 and b1 - b0 <= 1:
        own[a0, b0] = max(own[a0, b0], level)
        own[a0, b1] = max(own[a0, b1], level)
        own[a1, b0] = max(own[a1, b0], level)
        own[a1, b1] = max(own[a1, b1], level)
        return
    for a in range(a0, a1 + 1):
        for b in range(b0, b1 + 1):
            own[a, b] = max(own[a, b], level)


@kernel
def _square_cells(px, py, half, origin_x, origin_y, scale, grid_x, grid_y):
    """Return the first and last cells (a0, a1, b0, b1) of the square of half edge half."""
    a0 = min(max(int(np.floor((px - half - origin_x) * scale)), 0), grid_x - 1)
    a1 = min(max(int(np.floor((px + half - origin_x) * scale)), 0), grid_x - 1)
    b0 = min(max(int(np.floor((py - half - origin_y) * scale)), 0), grid_y - 1)
    b1 = min(max(int(np.floor((py + half - origin_y) * scale)), 0), grid_y - 1)
    return a0, a1, b0, b1


@kernel
def _median_reach(mask, depth, constants):
    """
    Return np.median of the valid pixels' reach pitch x depth + guard (float32).

    Selected by the reaches' bit patterns (ordered as the values, for positive floats): a
    histogram of their leading bits finds the bins of the middle ranks, and only the values in
    those are sorted; numpy's (numba's) median where a reach is not a positive finite float.
    """
    height, width = mask.shape
    values = np.empty(height * width, np.float32)
    n = 0
    positive = True
    for r in range(height):
        for c in range(width):
            if mask[r, c]:
                value = constants[13] * depth[r, c] + constants[7]
                values[n] = value
                positive = positive and value > 0 and value < np.inf
                n += 1
    if n == 0:
        return constants[15]
    if not positive:
        return np.float32(np.median(values[:n]))
    keys = values[:n].view(np.int32) >> _MEDIAN_SHIFT
    first, last = keys.min(), keys.max()
    if last - first >= _MEDIAN_BINS:
        return np.float32(np.median(values[:n]))
    counts = np.zeros(last - first + 1, np.int64)
    for m in range(n):
        counts[keys[m] - first] += 1
    half = n >> 1
    low_rank = half - 1 if n % 2 == 0 else half
    low_bin = high_bin = -1
    before = below = 0
    for b in range(len(counts)):
        if low_bin < 0 and before + counts[b] > low_rank:
            low_bin, below = b, before
        if before + counts[b] > half:
            high_bin = b
            break
        before += counts[b]
    chosen = np.empty(before + counts[high_bin] - below, np.float32)
    k = 0
    for m in range(n):
        if low_bin <= keys[m] - first <= high_bin:
            chosen[k] = values[m]
            k += 1
    chosen.sort()
    if n % 2 == 1:
        return chosen[half - below]
    return np.float32((chosen[half - 1 - below] + chosen[half - below]) / 2)


_MEDIAN_SHIFT = 15  # _median_reach's bins: float32 bit patterns without their 15 lowest bits
_MEDIAN_BINS = 1 << 16


def estimate_obstacles_numpy(planes, mask, container: Container | None = None,
                             config: ObstacleConfig | None = None, cap=None, depth=None,
                             noise=None, noise_ratio: float = 1.0, plane=None, viewpoint=None
                             ) -> ObstacleMap:
    """
    Return the merged obstacle boxes of an organized world cloud.

    planes: (3, H, W) float32 world x, y, z [m]; mask: (H, W) bool, points to use;
    container: appended as known boxes when config.include_container (None: no container);
    cap: optional (H, W) highest height a pixel raises its cuboids to [m] (region_caps);
    depth, noise: optional (H, W) optical z [m] and the frame's NoiseEstimate (own_slack_sigmas);
    noise_ratio: the noise RMS over the neighbour differences' prediction [1]; plane: optional
    (H, W) region plane height per capped pixel [m] (both from region_caps_and_noise);
    viewpoint: optional (3,) camera origin, world [m] (face_sigmas).
    """
    config = config if config is not None else ObstacleConfig()
    planes = organized_planes(planes)
    mask = organized_mask(mask, planes.shape[1:], 'mask')
    below_cap = mask if cap is None else mask & (planes[2] <= cap)
    if cap is not None:
        # a region's point stands for its level surface: its cap, the region's plane plus
        # the margin (a point measured low by the noise would otherwise leave the surface
        # above it free)
        raised = np.minimum(planes[2], cap)
        if plane is not None:
            # the region's plane plus the margin, whatever the point's own noise
            raised = np.where(np.isfinite(plane), cap, raised)
        planes = np.stack([planes[0], planes[1], raised])
    measured = planes
    slabs = None
    on_wall = np.zeros(mask.shape, bool)
    if config.own_points and config.include_container and container is not None:
        # points beyond the container's inner faces lie on its walls, which are known boxes:
        # they raise nothing (kept as points: a hole would be bridged or filled)
        half_x, half_y = (np.float32(v / 2) for v in container.inner_size)
        beyond = (np.abs(planes[0]) > half_x) | (np.abs(planes[1]) > half_y)
        face = _face_constants(config, True, depth, noise, noise_ratio, viewpoint)
        if face[2] > 0:
            # points on a wall's inner face within the noise lie on the wall too
            lowered, slabs = face_points_numpy(planes, mask, depth, half_x, half_y, face,
                                               np.float32(config.edge_step))
            beyond |= lowered
        floor = np.float32(config.floor_height)
        on_wall = beyond & (planes[2] > floor)
        planes = np.stack([planes[0], planes[1],
                           np.where(beyond, np.minimum(planes[2], floor), planes[2])])
    centers, sizes = [], []
    if slabs is not None and mask.any():
        _append_slabs(centers, sizes, slabs, container, config)
    merged = blocks = 0
    if mask.any():
        extents = _quad_extents(planes, mask, config.inflation, config.quad_block)
        x0, x1, y0, y1, top, valid = extents
        keep = valid & (top > np.float32(config.floor_height))
        blocks = int(np.count_nonzero(keep))
    if blocks:
        full_block = _full_blocks(mask, config.quad_block)[keep]
        if config.own_points:
            bottom = _block_bottom(planes[2], mask, config.quad_block)[keep]
            smooth = (top[keep] - bottom) <= np.float32(config.edge_step)
        x0, x1, y0, y1, top = (values[keep] for values in (x0, x1, y0, y1, top))
        cell = config.cell_size
        # the guard keeps float32 rounding from uncovering a point
        origin_x = np.floor((float(x0.min()) - _GUARD) / cell) * cell
        origin_y = np.floor((float(y0.min()) - _GUARD) / cell) * cell
        scale = np.float32(1.0 / cell)
        guard = np.float32(_GUARD)
        i0 = np.floor((x0 - np.float32(origin_x + _GUARD)) * scale).astype(np.int32)
        i1 = np.floor((x1 - np.float32(origin_x - _GUARD)) * scale).astype(np.int32)
        j0 = np.floor((y0 - np.float32(origin_y + _GUARD)) * scale).astype(np.int32)
        j1 = np.floor((y1 - np.float32(origin_y - _GUARD)) * scale).astype(np.int32)
        np.maximum(i0, 0, out=i0)
        np.maximum(j0, 0, out=j0)
        level = np.ceil((top + guard - np.float32(config.floor_height))
                        * np.float32(1.0 / config.height_step)).astype(np.int32)
        np.maximum(level, 1, out=level)
        grid_x, grid_y = int(i1.max()) + 1, int(j1.max()) + 1
        levels = rasterise_numpy(i0, i1, j0, j1, level, grid_x, grid_y)
        has_own = None
        if config.own_points:
            raised = planes
            slack = np.float32(config.own_slack)
            noisy = None  # the slack from the noise [m], (H, W)
            if noise is not None and depth is not None and config.own_slack_sigmas > 0:
                noisy = np.float32(config.own_slack_sigmas * noise_ratio
                                   / np.sqrt(2.0)) * noise.diff_rms(depth)
                slack = np.maximum(slack, noisy)
            free = np.isinf(cap) if cap is not None else np.ones(mask.shape, bool)
            free &= ~on_wall
            if np.any(slack > 0):
                raised = np.stack([planes[0], planes[1],
                                   planes[2] + np.where(free, slack, np.float32(0.0))])
            bridged = _run_samples(measured, mask, cell, config.shadow_run, config.edge_step,
                                   planes[2])
            reach = across = None
            if noise is not None and depth is not None and noise.pitch > 0:
                reach = np.float32(noise.pitch) * np.asarray(depth, np.float32) + guard
                bridged = np.concatenate(
                    [bridged, edge_samples_numpy(planes, mask, reach, config.edge_step)], axis=1)
                if config.ray_slack and viewpoint is not None and noisy is not None:
                    across = _ray_slack_numpy(planes, free, viewpoint, noisy)
            own, has_own = own_levels_numpy(raised, mask, origin_x, origin_y, cell, grid_x,
                                            grid_y, config, bridged, reach, across)
            if reach is not None and cap is not None and config.observed_share > 0:
                has_own |= observed_cells_numpy(planes, below_cap & np.isfinite(cap), reach,
                                                config.observed_share, origin_x, origin_y,
                                                cell, grid_x, grid_y)
            smooth_levels = rasterise_numpy(i0[smooth], i1[smooth], j0[smooth], j1[smooth],
                                            level[smooth], grid_x, grid_y)
            levels = np.where(has_own, np.maximum(own, smooth_levels), levels)
        grow = int(np.ceil(config.shadow_margin / cell - 1e-9))
        if grow:
            grown = maximum_filter(np.pad(levels, grow), size=2 * grow + 1, mode='constant')
            if config.fill_unobserved_only:
                # observed: touched by a block whose pixels are all valid and by no block
                # with a pixel without depth (those border a shadow or a hole)
                # 1: only full blocks touch the cell, 2: some block with a hole does
                touched = np.where(full_block, 1, 2).astype(np.int32)
                observed = rasterise_numpy(i0, i1, j0, j1, touched, grid_x, grid_y) == 1
                if has_own is not None:
                    observed |= has_own
                observed = np.pad(observed, grow)
                levels = np.where(observed, np.pad(levels, grow), grown)
            else:
                levels = grown
            origin_x -= grow * cell
            origin_y -= grow * cell
        low, high = _level_boxes(levels, origin_x, origin_y, cell, config)
        centers.append((low + high) / 2)
        sizes.append(high - low)
        merged = len(low)
    return _with_container(centers, sizes, container, config, blocks, merged)


def _level_boxes(levels, origin_x: float, origin_y: float, cell: float,
                 config: ObstacleConfig, merge=_runs_to_boxes) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the (M, 3) low and high corners [m, world] of the cuboids of a level grid.

    merge: _runs_to_boxes (numpy) or _merge_runs (compiled, the same boxes).
    """
    first_i, last_i, first_j, last_j, box_level = merge(levels)
    low = np.stack([origin_x + first_i * cell, origin_y + first_j * cell,
                    np.full(len(first_i), config.floor_height)], axis=1)
    high = np.stack([origin_x + (last_i + 1) * cell, origin_y + (last_j + 1) * cell,
                     config.floor_height + box_level * config.height_step], axis=1)
    return low, high


def _with_container(centers: list, sizes: list, container: Container | None,
                    config: ObstacleConfig, blocks: int, merged: int) -> ObstacleMap:
    """Return the map of the cuboids found, with the container's own boxes if configured."""
    if config.include_container and container is not None:
        known_centers, known_sizes = container.boxes()
        centers.append(known_centers)
        sizes.append(known_sizes)
    if not centers:
        return ObstacleMap(np.zeros((0, 3)), np.zeros((0, 3)), 0, 0)
    return ObstacleMap(np.concatenate(centers), np.concatenate(sizes), blocks, merged)


def points_inside_boxes(points, centers, sizes, tolerance: float = 1e-6) -> np.ndarray:
    """
    Return (P,) bool: which (P, 3) points lie inside at least one (N, 3) box (+ tolerance).

    For checks and tests; boxes are axis-aligned, centres and full edge lengths [m].
    """
    points = np.asarray(points, np.float64).reshape(-1, 3)
    centers = np.asarray(centers, np.float64).reshape(-1, 3)
    half = np.asarray(sizes, np.float64).reshape(-1, 3) / 2 + tolerance
    order = np.argsort(points[:, 0], kind='stable')
    xs = points[order, 0]
    low = np.searchsorted(xs, centers[:, 0] - half[:, 0], side='left')
    high = np.searchsorted(xs, centers[:, 0] + half[:, 0], side='right')
    inside = np.zeros(len(points), bool)
    for box in range(len(centers)):
        if high[box] <= low[box]:
            continue
        chosen = order[low[box]:high[box]]
        gap = np.abs(points[chosen, 1:] - centers[box, 1:]) <= half[box, 1:]
        inside[chosen[gap.all(axis=1)]] = True
    return inside
