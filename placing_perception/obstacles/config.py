# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The obstacle map's settings and its result."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_perception.validation import check_flag, check_int, check_number

__all__ = ['ObstacleConfig', 'ObstacleMap']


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
    averaged residual [m] (region_caps); cap_sigmas: the caps reach at least this many
    standard errors of the region plane's height above it (the region's robust residual
    spread times the square root of the least-squares fit's leverage at the pixel): a small or
    far region's fitted plane tilts with the noise and may pass under the surface at its rim,
    where correlated noise can also pull the window mean down (on dev at 848x480 this covered
    127 truth points of a 100-point carton top seen from 1.1 m); 0: off [1];
    fill_unobserved_only: the shadow margin fills only cells no quad touches (False: every
    cell grows by it);
    own_points: a cell that holds points takes the highest of them and of the blocks whose
    height span is at most edge_step [m] that touch it; only cells without points take the
    highest block that touches them (Alg. 5's fill between pixels, up to an occluder) and,
    with the frame's noise, the highest square of a point that reaches them. False:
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
    cap_sigmas: float = 3.0
    fill_unobserved_only: bool = True
    own_points: bool = True
    edge_step: float = 0.02
    own_slack: float = 0.005
    own_slack_sigmas: float = 2.0
    shadow_run: int = 16
    absorb_pixels: int = 4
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
        object.__setattr__(self, 'cap_sigmas',
                           check_number('cap_sigmas', self.cap_sigmas, 0.0, 100.0))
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
