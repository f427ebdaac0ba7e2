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
neighbouring cells (a square raises the cells it reaches that hold no point too, and the grid
reaches beyond the blocks as far as the squares do: the pixels between the grid's last row or
column and the image's edge); valid points next to a region that its plane explains
(absorb_sigmas robust residual spreads, within absorb_pixels) are capped with it; a region's
points stand at their cap; the last point of a top before a step down (to its neighbour, or
across one pixel without a point) carries the top one spacing towards the step; short runs
without depth left of an occluder (the stereo shadow, along a grid row) are filled under the
segment from the occluder's edge to the first point both imagers see (on a wall: at its
measured height); points beyond the container's inner faces raise nothing (its walls are known
boxes); a point outside every region is raised by own_slack_sigmas times the noise RMS, scaled
by the frame's noise ratio (region_caps_and_noise), and its square reaches that noise slack
times its ray's horizontal share farther out (the depth noise moves a point along its ray,
which beside the camera runs partly across the floor). Both functions run as a few compiled
passes over the grid (placing_perception.jit) without full-grid numpy temporaries; their numpy
versions (region_caps_and_noise_numpy, estimate_obstacles_numpy) are kept as the reference that
the tests compare them to on the thesis bags and randomized scenes (switch.NUMPY_ONLY runs
them).

Note for planning: the boxes reach the top of the measured surfaces plus up to one height_step,
so a placement resting on a surface touches them; collision checks of the placed object need a
clearance of at least height_step above the support.
"""

from __future__ import annotations

import numpy as np
from placing_common.cell import Container
from placing_perception.obstacles import switch
from placing_perception.obstacles.boxes import (_append_slabs, _empty_slabs, _face_constants,
                                                _level_boxes, _merge_runs, _slab_boxes,
                                                _SLAB_DEPTH, _square_pad, _with_container,
                                                points_inside_boxes)
from placing_perception.obstacles.caps import region_caps, region_caps_and_noise
from placing_perception.obstacles.cells import _block_extents, _levels_compiled
from placing_perception.obstacles.config import _GUARD, ObstacleConfig, ObstacleMap
from placing_perception.obstacles.reference import estimate_obstacles_numpy, quad_cuboids
from placing_perception.validation import organized_mask, organized_planes

__all__ = ['ObstacleConfig', 'ObstacleMap', 'quad_cuboids', 'estimate_obstacles',
           'points_inside_boxes', 'region_caps', 'region_caps_and_noise', 'load_kernels']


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
    if switch.NUMPY_ONLY or not float32_caps:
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
        pad = _square_pad(config, mask, depth, noise, noise_ratio, viewpoint)
        origin_x = (np.floor((float(extents[0].min()) - _GUARD) / cell) - pad) * cell
        origin_y = (np.floor((float(extents[2].min()) - _GUARD) / cell) - pad) * cell
        grow = int(np.ceil(config.shadow_margin / cell - 1e-9))
        levels = _levels_compiled(x, y, heights, measured, mask, cap_grid, observer, surface,
                                  extents, full_block, smooth, origin_x, origin_y, grow, config,
                                  depth, noise, noise_ratio, viewpoint, pad)
        origin_x -= grow * cell
        origin_y -= grow * cell
        low, high = _level_boxes(levels, origin_x, origin_y, cell, config, _merge_runs)
        centers.append((low + high) / 2)
        sizes.append(high - low)
        merged = len(low)
    return _with_container(centers, sizes, container, config, blocks, merged)


def load_kernels() -> None:
    """
    Compile (or load from numba's cache) the kernels a warm-up frame leaves out.

    The wall-face slabs are built only where points lie on a container wall's inner face,
    which the pipeline's synthetic warm-up frame has none of.
    """
    slabs = np.full((4, 1, 2), -np.inf, np.float32)
    slabs[0, 0] = 0.001, 0.1
    _slab_boxes(slabs, np.array([0.3, 0.2, 0.0, 0.01, 0.02, _GUARD, _SLAB_DEPTH]))
