# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
An Open3D baseline for the benchmark: the unorganized route the thesis compares against.

Steps (Dong et al.'s pre-processing, thesis Table 3.2): camera -> world and the same crop;
a 1 cm voxel filter; normals from a kd-tree neighbourhood (radius search), turned towards the
camera; points whose normal is within theta_max of +z; planes found one after another by RANSAC
and kept when horizontal (least-squares tilt within max_tilt), each split into connected patches
by DBSCAN; the patches are described and post-filtered as in placing_perception.regions. The
obstacle map is a voxel grid (obstacle_voxel, the indexing of open3d's VoxelGrid done in numpy:
its Python voxel objects cost 0.5 s a frame) of the cropped points: one box per occupied xy
column from the floor to its highest voxel, plus the container.

Open3D is imported when a BaselineOpen3D is made, so the rest of the package does not need it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import time

import numpy as np
import open3d
from placing_common.cell import Cell
from placing_common.scene import Scene
from placing_perception.pipeline import PerceptionResult, PerceptionStatus
from placing_perception.regions import describe_regions, RegionFilterConfig
from placing_perception.transform import to_world, WorkingVolumeConfig
from placing_perception.validation import check_int, check_number, organized_xyz

__all__ = ['Open3DBaselineConfig', 'BaselineOpen3D', 'BASELINE_STAGES']

BASELINE_STAGES = ('crop', 'voxel', 'normals', 'planes', 'regions', 'obstacles')


@dataclass(frozen=True)
class Open3DBaselineConfig:
    """
    Settings of the Open3D baseline.

    voxel_size [m]; normal_radius [m] and normal_max_nn for the kd-tree normals;
    theta_max [rad]; plane_distance: RANSAC inlier distance [m]; ransac_iterations;
    max_planes; min_plane_points; cluster_eps [m] and cluster_min_points for DBSCAN;
    obstacle_voxel [m]; volume and regions as in the pipeline.
    """

    voxel_size: float = 0.01
    normal_radius: float = 0.03
    normal_max_nn: int = 30
    theta_max: float = 0.531
    plane_distance: float = 0.005
    ransac_iterations: int = 200
    max_planes: int = 12
    min_plane_points: int = 30
    cluster_eps: float = 0.02
    cluster_min_points: int = 5
    obstacle_voxel: float = 0.02
    volume: WorkingVolumeConfig = field(default_factory=WorkingVolumeConfig)
    regions: RegionFilterConfig = field(default_factory=RegionFilterConfig)

    def __post_init__(self) -> None:
        for name in ('voxel_size', 'normal_radius', 'plane_distance', 'cluster_eps',
                     'obstacle_voxel'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 1.0,
                                                        low_open=True))
        object.__setattr__(self, 'theta_max',
                           check_number('theta_max', self.theta_max, 0.0, math.pi / 2))
        for name in ('normal_max_nn', 'ransac_iterations', 'max_planes', 'min_plane_points',
                     'cluster_min_points'):
            object.__setattr__(self, name, check_int(name, getattr(self, name), 1))


class BaselineOpen3D:
    """process() has the same signature and result type as PerceptionPipeline.process()."""

    def __init__(self, config: Open3DBaselineConfig | None = None, cell: Cell | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self._o3d = open3d
        self.config = config if config is not None else Open3DBaselineConfig()
        self.cell = cell if cell is not None else Cell()
        self.rng = rng if rng is not None else np.random.default_rng(0)

    def process(self, xyz, valid=None, stamp_ns: int = 0, frame_id: str = '') -> PerceptionResult:
        """Process one organized (H, W, 3) cloud in the camera optical frame."""
        o3d = self._o3d
        config = self.config
        timings: dict = {}
        start = tick = time.perf_counter_ns()

        def lap(name: str) -> None:
            nonlocal tick
            now = time.perf_counter_ns()
            timings[name] = (now - tick) / 1e6
            tick = now

        xyz = organized_xyz(xyz)
        planes = np.ascontiguousarray(xyz.transpose(2, 0, 1))
        if valid is None:
            valid = np.isfinite(planes[2]) & (planes[2] > 0)
        np.nan_to_num(planes, copy=False)
        cloud = to_world(planes, valid, self.cell.camera_pose, self.cell.container, config.volume)
        points = np.stack([cloud.planes[i][cloud.mask] for i in range(3)], axis=1)
        lap('crop')
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64)))
        pcd = pcd.voxel_down_sample(config.voxel_size)
        lap('voxel')
        regions, candidates = (), ()
        if len(pcd.points) >= 3:
            pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(
                radius=config.normal_radius, max_nn=config.normal_max_nn))
            pcd.orient_normals_towards_camera_location(cloud.viewpoint)
        lap('normals')
        patches = []
        if len(pcd.points) >= 3:
            normals = np.asarray(pcd.normals)
            horizontal = np.flatnonzero(normals[:, 2] >= math.cos(config.theta_max))
            rest = pcd.select_by_index(horizontal)
            o3d.utility.random.seed(int(self.rng.integers(2 ** 31)))
            for _ in range(config.max_planes):
                if len(rest.points) < config.min_plane_points:
                    break
                model, inliers = rest.segment_plane(config.plane_distance, 3,
                                                    config.ransac_iterations)
                if len(inliers) < config.min_plane_points:
                    break
                plane = rest.select_by_index(inliers)
                rest = rest.select_by_index(inliers, invert=True)
                tilt = math.acos(min(1.0, abs(model[2]) / np.linalg.norm(model[:3])))
                if tilt > config.regions.max_tilt:
                    continue
                labels = np.asarray(plane.cluster_dbscan(config.cluster_eps,
                                                         config.cluster_min_points))
                plane_points = np.asarray(plane.points)
                for label in range(int(labels.max()) + 1 if len(labels) else 0):
                    patch = plane_points[labels == label]
                    if len(patch) >= config.min_plane_points:
                        patches.append(patch)
        lap('planes')
        support = (np.concatenate(patches) if patches else np.zeros((0, 3))).astype(np.float32)
        if patches:
            sizes = [len(p) for p in patches]
            labels = np.repeat(np.arange(1, len(patches) + 1), sizes).reshape(1, -1)
            flat = np.ascontiguousarray(support.T.reshape(3, 1, -1))
            index = np.arange(len(support)).reshape(1, -1)
            regions, candidates = describe_regions(flat, labels, index, config.regions)
        lap('regions')
        centers, box_sizes = self._voxel_boxes(points)
        lap('obstacles')
        timings['total'] = (time.perf_counter_ns() - start) / 1e6
        scene = Scene(frame_id=self.cell.world_frame, stamp_ns=stamp_ns,
                      source_frame_id=frame_id or self.cell.camera_frame,
                      obstacle_centers=centers, obstacle_sizes=box_sizes, regions=regions,
                      support_points=support, processing_time=timings['total'] / 1e3)
        status = PerceptionStatus.OK if len(points) else PerceptionStatus.EMPTY
        return PerceptionResult(scene, status, '' if len(points) else 'no point in the volume',
                                timings, candidates, len(points))

    def _voxel_boxes(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Return one box per occupied xy voxel column, floor to its highest voxel's top.

        points: (N, 3) cropped points before the voxel filter, so that every one is covered.
        """
        known_centers, known_sizes = self.cell.container.boxes()
        size = self.config.obstacle_voxel
        points = points[points[:, 2] > 0]
        if len(points) == 0:
            return known_centers, known_sizes
        origin = points.min(axis=0)
        index = np.floor((points - origin) / size).astype(np.int64)
        key = index[:, 0] * (int(index[:, 1].max()) + 1) + index[:, 1]
        order = np.lexsort((index[:, 2], key))
        last = np.flatnonzero(np.diff(key[order], append=-1))
        top = index[order][last]
        low = np.column_stack([origin[0] + top[:, 0] * size, origin[1] + top[:, 1] * size,
                               np.zeros(len(top))])
        high = np.column_stack([low[:, 0] + size, low[:, 1] + size,
                                origin[2] + (top[:, 2] + 1) * size])
        return (np.concatenate([(low + high) / 2, known_centers]),
                np.concatenate([high - low, known_sizes]))
