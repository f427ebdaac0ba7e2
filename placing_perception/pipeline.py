# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The perception pipeline: organized D435 cloud -> placing_common.scene.Scene.

Order: decimate (thesis Eq. 3.1), temporal filter (per pixel, so it commutes with plain
subsampling: filtering after decimation costs 1/d^2), camera -> world and crop, then on the
smallest grid window that holds the working volume: obstacle boxes, normals, HoPE regions and the
post-filter. Between stages an organized cloud travels as (3, H, W) float32 coordinate planes
with an (H, W) mask: per-plane operations on contiguous memory are several times faster than on
interleaved (H, W, 3) arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import enum
import time

import numpy as np
from placing_common.cell import Cell
from placing_common.geometry import Pose
from placing_common.scene import Scene
from placing_perception.decimation import decimate_to_planes, DecimationConfig
from placing_perception.errors import ConfigError
from placing_perception.hope import grow_regions, HopeConfig
from placing_perception.jit import kernel
from placing_perception.normals import estimate_noise, estimate_normals, NormalConfig
from placing_perception.obstacles import (estimate_obstacles, ObstacleConfig,
                                          region_caps_and_noise)
from placing_perception.obstacles import load_kernels as load_obstacle_kernels
from placing_perception.regions import (describe_regions, load_kernels, refine_labels,
                                        RegionFilterConfig)
from placing_perception.temporal_filter import TemporalFilter, TemporalFilterConfig
from placing_perception.transform import to_world_window, WorkingVolumeConfig
from placing_perception.validation import organized_mask, organized_xyz

__all__ = ['PerceptionConfig', 'PerceptionStatus', 'PerceptionResult', 'PerceptionPipeline',
           'STAGES', 'warm_up_frame']

STAGES = ('decimate', 'temporal', 'transform', 'obstacles', 'normals', 'hope', 'regions')


@dataclass(frozen=True)
class PerceptionConfig:
    """All stage settings; each stage's config documents its units and thesis defaults."""

    decimation: DecimationConfig = field(default_factory=DecimationConfig)
    temporal: TemporalFilterConfig = field(default_factory=TemporalFilterConfig)
    volume: WorkingVolumeConfig = field(default_factory=WorkingVolumeConfig)
    obstacles: ObstacleConfig = field(default_factory=ObstacleConfig)
    normals: NormalConfig = field(default_factory=NormalConfig)
    hope: HopeConfig = field(default_factory=HopeConfig)
    regions: RegionFilterConfig = field(default_factory=RegionFilterConfig)

    def __post_init__(self) -> None:
        kinds = {'decimation': DecimationConfig, 'temporal': TemporalFilterConfig,
                 'volume': WorkingVolumeConfig, 'obstacles': ObstacleConfig,
                 'normals': NormalConfig, 'hope': HopeConfig, 'regions': RegionFilterConfig}
        for name, kind in kinds.items():
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(f'PerceptionConfig.{name} must be a {kind.__name__}')


class PerceptionStatus(enum.IntEnum):
    """Outcome of one frame."""

    OK = 0
    EMPTY = 1
    FRAME_MISMATCH = 2


@dataclass(frozen=True, eq=False)
class PerceptionResult:
    """
    One processed frame.

    scene: the processed frame (obstacles always include the known container);
    status, reason: why a scene is empty; timings_ms: wall time per stage of STAGES and
    'total' [ms]; candidates: the post-filter's verdict on each HoPE region;
    points_in_volume: points left after the crop; labels: (H, W) int32 the refined regions on
    the grid window of the working volume, numbered as the candidates' `label` (0: none);
    planes: (3, H, W) float32 world x, y, z [m] of that window (both None when no point is
    in the volume).
    """

    scene: Scene
    status: PerceptionStatus
    reason: str
    timings_ms: dict
    candidates: tuple = ()
    points_in_volume: int = 0
    labels: np.ndarray | None = None
    planes: np.ndarray | None = None


def warm_up_frame(cell: Cell, rng: np.random.Generator, shape: tuple = (96, 128),
                  pitch: float = 0.004) -> np.ndarray:
    """
    Return a small synthetic organized cloud for warming the kernels up.

    A shape (H, W) grid of floor points pitch [m] apart around the container's centre with
    1 mm of height noise, and a box 4 cm high on one side, in the cell camera's optical frame,
    as (H, W, 3) float32 [m]: enough of a frame for every stage to run (a region, a noise
    estimate, an obstacle).
    """
    rows, cols = shape
    y, x = np.mgrid[:rows, :cols].astype(np.float64) * pitch
    x -= x.mean()
    y -= y.mean()
    z = rng.normal(0.0, 0.001, shape) + np.where(x > x.max() / 2, 0.04, 0.0)
    world = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    matrix = cell.camera_pose.matrix()
    optical = (world - matrix[:3, 3]) @ matrix[:3, :3]
    return optical.reshape(rows, cols, 3).astype(np.float32)


@kernel
def _support_cloud(planes, mask):
    """
    Return the (N, 3) float32 points of the (H, W) mask in row-major order, from (3, H, W).

    Also (H, W) int64 each pixel's row in them: the count of masked pixels up to and
    including it, less one (np.cumsum's, -1 before the first).
    """
    height, width = mask.shape
    total = 0
    for r in range(height):
        for c in range(width):
            if mask[r, c]:
                total += 1
    points = np.empty((total, 3), np.float32)
    index = np.empty((height, width), np.int64)
    n = 0
    for r in range(height):
        for c in range(width):
            if mask[r, c]:
                points[n, 0] = planes[0, r, c]
                points[n, 1] = planes[1, r, c]
                points[n, 2] = planes[2, r, c]
                n += 1
            index[r, c] = n - 1
    return points, index


class PerceptionPipeline:
    """
    Stateful (the temporal filter) pipeline for one camera in one cell.

    warm_up: run a small synthetic frame (warm_up_frame) through a throwaway copy when built,
    so that the compiled kernels are loaded (or compiled, the first time) before the first
    real frame.
    """

    def __init__(self, config: PerceptionConfig | None = None, cell: Cell | None = None,
                 warm_up: bool = True) -> None:
        self.config = config if config is not None else PerceptionConfig()
        self.cell = cell if cell is not None else Cell()
        self.temporal = TemporalFilter(self.config.temporal)
        if warm_up:
            self.warm_up()

    def warm_up(self) -> PerceptionResult:
        """Process two synthetic frames on a throwaway pipeline (this one keeps no state)."""
        load_kernels()
        load_obstacle_kernels()
        spare = PerceptionPipeline(self.config, self.cell, warm_up=False)
        xyz = warm_up_frame(self.cell, np.random.default_rng(0))
        spare.process(xyz)
        return spare.process(xyz, np.isfinite(xyz[..., 2]))

    def reset(self) -> None:
        """Forget the temporal history (call when the camera moved)."""
        self.temporal.reset()

    def _empty(self, status: PerceptionStatus, reason: str, stamp_ns: int, frame_id: str,
               timings: dict, start: int, count: int = 0) -> PerceptionResult:
        centers, sizes = ((self.cell.container.boxes()) if self.config.obstacles.include_container
                          else (np.zeros((0, 3)), np.zeros((0, 3))))
        for stage in STAGES:
            timings.setdefault(stage, 0.0)
        timings['total'] = (time.perf_counter_ns() - start) / 1e6
        scene = Scene(frame_id=self.cell.world_frame, stamp_ns=stamp_ns,
                      source_frame_id=frame_id, obstacle_centers=centers, obstacle_sizes=sizes,
                      processing_time=timings['total'] / 1e3)
        return PerceptionResult(scene, status, reason, timings, (), count)

    def process(self, xyz, valid=None, stamp_ns: int = 0, frame_id: str = '',
                world_T_optical: Pose | None = None) -> PerceptionResult:
        """
        Process one organized cloud.

        xyz: (H, W, 3) float32 [m] in the camera optical frame; valid: (H, W) bool or None
        (then z > 0 and finite); stamp_ns: the cloud's stamp [ns]; frame_id: its frame ('' =
        the cell's camera frame); world_T_optical: camera pose for this frame (None: the cell's
        calibrated pose, which requires frame_id to be the cell's camera frame or '').
        """
        start = time.perf_counter_ns()
        timings: dict = {}
        frame_id = frame_id or self.cell.camera_frame
        if world_T_optical is None:
            if frame_id != self.cell.camera_frame:
                return self._empty(PerceptionStatus.FRAME_MISMATCH,
                                   f'cloud in frame {frame_id!r}, the cell calibrates '
                                   f'{self.cell.camera_frame!r}', stamp_ns, frame_id, timings,
                                   start)
            world_T_optical = self.cell.camera_pose
        xyz = organized_xyz(xyz)
        if valid is not None:
            valid = organized_mask(valid, xyz.shape[:2])
        config = self.config

        tick = time.perf_counter_ns()
        planes, small_valid = decimate_to_planes(xyz, valid, config.decimation)
        tick = self._lap(timings, 'decimate', tick)

        planes, small_valid = self.temporal.apply_planes(planes, small_valid)
        tick = self._lap(timings, 'temporal', tick)

        cloud = to_world_window(planes, small_valid, world_T_optical, self.cell.container,
                                config.volume)
        count = cloud.count
        tick = self._lap(timings, 'transform', tick)
        if count == 0:
            return self._empty(PerceptionStatus.EMPTY, 'no valid point inside the working volume',
                               stamp_ns, frame_id, timings, start)

        noise = None
        if config.hope.noise_adaptive:
            noise = estimate_noise(cloud.planes, cloud.depth, cloud.mask)
        normals = estimate_normals(cloud.planes, cloud.mask, cloud.depth, cloud.viewpoint,
                                   config.normals, noise)
        tick = self._lap(timings, 'normals', tick)

        hope = grow_regions(cloud.planes, normals, config.hope, noise, cloud.depth, cloud.mask)
        labels = hope.labels
        if noise is not None:
            labels = refine_labels(cloud.planes, labels, cloud.depth, noise, config.regions,
                                   config.hope.min_points, cloud.mask, cloud.viewpoint)
        tick = self._lap(timings, 'hope', tick)

        support, point_index = _support_cloud(cloud.planes, cloud.mask)
        inner = np.asarray(self.cell.container.inner_size, np.float64) / 2
        regions, candidates = describe_regions(cloud.planes, labels, point_index,
                                               config.regions, noise, cloud.depth, inner)
        tick = self._lap(timings, 'regions', tick)

        cap, ratio, plane = None, 1.0, None
        if noise is not None and regions:
            cap, ratio, plane = region_caps_and_noise(cloud.planes, cloud.mask, regions,
                                                      cloud.depth, noise, config.obstacles)
        obstacles = estimate_obstacles(cloud.planes, cloud.mask, self.cell.container,
                                       config.obstacles, cap, cloud.depth, noise, ratio, plane,
                                       cloud.viewpoint)
        self._lap(timings, 'obstacles', tick)

        timings['total'] = (time.perf_counter_ns() - start) / 1e6
        scene = Scene(frame_id=self.cell.world_frame, stamp_ns=stamp_ns,
                      source_frame_id=frame_id, obstacle_centers=obstacles.centers,
                      obstacle_sizes=obstacles.sizes, regions=regions, support_points=support,
                      processing_time=timings['total'] / 1e3)
        status, reason = PerceptionStatus.OK, ''
        if not regions:
            reason = f'{len(candidates)} candidate regions, none passed the post-filter'
        return PerceptionResult(scene, status, reason, timings, candidates, count, labels,
                                cloud.planes)

    @staticmethod
    def _lap(timings: dict, stage: str, tick: int) -> int:
        now = time.perf_counter_ns()
        timings[stage] = (now - tick) / 1e6
        return now
