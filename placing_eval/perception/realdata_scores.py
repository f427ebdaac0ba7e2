# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The pipeline on the real captures: the TUM desk frame and the PCL table cloud.

Their regions, and the share of a plane's inliers (and of its largest piece) one region holds.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import open3d
from placing_common.cell import Cell, Container
from placing_eval.perception.realdata import level_pose, load_pcl_table, load_tum_desk
from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline

__all__ = ['evaluate_realdata', 'plane_coverage', 'piece_coverage', 'realdata_coverage']


def _real_config(config: PerceptionConfig, max_depth: float) -> PerceptionConfig:
    return replace(config,
                   volume=replace(config.volume, max_depth=max_depth, floor_tolerance=1.0),
                   obstacles=replace(config.obstacles, include_container=False))


def _real_regions(result) -> list:
    return [{'id': r.id, 'height': round(r.height, 4), 'area': round(r.area, 4),
             'points': len(r.point_indices), 'tilt': round(r.tilt, 4),
             'curvature': round(r.curvature, 4)}
            for r in sorted(result.scene.regions, key=lambda r: -len(r.point_indices))]


def evaluate_realdata(config: PerceptionConfig | None = None, root=None,
                      rng: np.random.Generator | None = None) -> dict:
    """
    Run the pipeline on the TUM desk frame and the PCL table cloud; return their regions.

    The cell's container is 20 m wide (nothing is cropped in x, y), depth up to the sensor's
    range, points kept down to 1 m below z = 0, no container boxes. TUM: the camera pose of
    the TUM ground truth, with config and again with dz_max >= 20 mm (HoPE's launch file; the
    Kinect's depth steps); the largest region above 0.3 m is reported as the desk, the largest
    below as the floor. PCL: realdata.level_pose (dominant plane = z = 0, normal = up).
    """
    config = config if config is not None else PerceptionConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    big = Container(inner_size=(20.0, 20.0))
    out = {}
    tum = load_tum_desk(root)
    cell = Cell(container=big, camera_pose=tum.world_T_optical)
    # the Kinect's depth steps at 2-3 m (disparity quantisation, ~2 cm) split the floor at
    # the default dz_max; HoPE's own launch file grows regions with 20 mm
    kinect = replace(config, hope=replace(config.hope, dz_max=max(config.hope.dz_max, 0.02)))
    for key, chosen in (('tum_fr1_desk', config), ('tum_fr1_desk_dz_max_20mm', kinect)):
        result = PerceptionPipeline(_real_config(chosen, 3.5), cell).process(tum.xyz, tum.valid)
        regions = _real_regions(result)
        desk = [r for r in regions if r['height'] > 0.3]
        floor = [r for r in regions if r['height'] <= 0.3]
        out[key] = {
            'dz_max': chosen.hope.dz_max, 'valid_fraction': tum.valid_fraction,
            'camera_height_m': float(tum.world_T_optical.position[2]),
            'points_in_volume': result.points_in_volume, 'ms': result.timings_ms['total'],
            'rejected': [(c.reason, c.points) for c in result.candidates if not c.accepted],
            'desk_height_m': desk[0]['height'] if desk else None,
            'floor_height_m': floor[0]['height'] if floor else None, 'regions': regions}
    pcl = load_pcl_table(root)
    pose, normal, share = level_pose(pcl.xyz, pcl.valid, rng)
    pcl_config = _real_config(config, 3.0)
    result = PerceptionPipeline(pcl_config, Cell(container=big, camera_pose=pose)).process(
        pcl.xyz, pcl.valid)
    out['pcl_table_scene_mug_stereo'] = {
        'valid_fraction': pcl.valid_fraction, 'up_in_camera_frame': normal.round(4).tolist(),
        'plane_inlier_share': share, 'camera_height_above_table_m': float(pose.position[2]),
        'points_in_volume': result.points_in_volume, 'ms': result.timings_ms['total'],
        'rejected': [(c.reason, c.points) for c in result.candidates if not c.accepted],
        'regions': _real_regions(result)}
    return out


def _print_realdata(data: dict) -> None:
    for key in ('tum_fr1_desk', 'tum_fr1_desk_dz_max_20mm', 'pcl_table_scene_mug_stereo'):
        item = data[key]
        if key.startswith('tum'):
            print(f'TUM fr1 desk, dz_max {item["dz_max"] * 1e3:g} mm: '
                  f'{item["valid_fraction"]:.1%} valid, {item["points_in_volume"]} points after '
                  f'decimation, {item["ms"]:.1f} ms; the pose puts the camera '
                  f'{item["camera_height_m"]:.3f} m above world z = 0; largest region above '
                  f'0.3 m (desk) at {item["desk_height_m"]} m, below (floor) at '
                  f'{item["floor_height_m"]} m')
        else:
            print(f'PCL table: {item["valid_fraction"]:.1%} valid, up = '
                  f'{item["up_in_camera_frame"]} (optical frame; '
                  f'{item["plane_inlier_share"]:.0%} RANSAC inliers), camera '
                  f'{item["camera_height_above_table_m"]:.3f} m above the table, '
                  f'{item["ms"]:.1f} ms')
        for region in item['regions']:
            print(f'  region {region["id"]}: height {region["height"]:.3f} m, area '
                  f'{region["area"]:.3f} m^2, {region["points"]} points, tilt '
                  f'{region["tilt"]:.3f} rad, curvature {region["curvature"]:.4f}')
        print(f'  rejected candidates (reason, points): {item["rejected"]}')


def _plane_inliers(result, low: float, high: float, seed: int = 1) -> np.ndarray:
    """Return the support-point rows of the RANSAC plane (1 cm) of world z in (low, high)."""
    points = result.scene.support_points.astype(np.float64)
    chosen = np.flatnonzero((points[:, 2] > low) & (points[:, 2] < high))
    if len(chosen) < 3:
        return np.zeros(0, np.int64)
    cloud = open3d.geometry.PointCloud(open3d.utility.Vector3dVector(points[chosen]))
    open3d.utility.random.seed(seed)
    _, inliers = cloud.segment_plane(0.01, 3, 1000)
    return chosen[np.asarray(inliers)]


def _best_share(result, rows: np.ndarray) -> float:
    """Return the largest share of rows (support-point indices) that one region holds."""
    if not len(rows):
        return 0.0
    return max((float(np.isin(rows, r.point_indices).mean()) for r in result.scene.regions),
               default=0.0)


def plane_coverage(result, low: float, high: float, seed: int = 1) -> tuple[float, int]:
    """
    Return the share of a plane's inliers that its best region holds, and the inlier count.

    The plane: Open3D RANSAC (1 cm) on the frame's points with world z in (low, high) [m].
    """
    inliers = _plane_inliers(result, low, high, seed)
    return _best_share(result, inliers), len(inliers)


def piece_coverage(result, low: float, high: float, gap: float = 0.02, seed: int = 1
                   ) -> tuple[float, int]:
    """
    Return plane_coverage of the largest connected piece of the plane's inliers, and its size.

    Pieces: Open3D DBSCAN of the inliers with gap [m] (10 points each at least); two surfaces
    of one height that do not touch, such as two desks, are two pieces.
    """
    inliers = _plane_inliers(result, low, high, seed)
    if not len(inliers):
        return 0.0, 0
    points = result.scene.support_points.astype(np.float64)[inliers]
    cloud = open3d.geometry.PointCloud(open3d.utility.Vector3dVector(points))
    labels = np.asarray(cloud.cluster_dbscan(gap, 10))
    if not np.any(labels >= 0):
        return 0.0, 0
    largest = np.bincount(labels[labels >= 0]).argmax()
    piece = inliers[labels == largest]
    return _best_share(result, piece), len(piece)


def realdata_coverage(config: PerceptionConfig | None = None, root=None) -> dict:
    """Return the PCL table's and the TUM desk top's coverage by one region (plane_coverage)."""
    config = config if config is not None else PerceptionConfig()
    big = Container(inner_size=(20.0, 20.0))
    tum = load_tum_desk(root)
    result = PerceptionPipeline(_real_config(config, 3.5),
                                Cell(container=big, camera_pose=tum.world_T_optical)).process(
        tum.xyz, tum.valid)
    tum_share, tum_count = plane_coverage(result, 0.5, 1.0)
    piece_share, piece_count = piece_coverage(result, 0.5, 1.0)
    pcl = load_pcl_table(root)
    pose, _, _ = level_pose(pcl.xyz, pcl.valid, np.random.default_rng(0))
    result = PerceptionPipeline(_real_config(config, 3.0), Cell(container=big, camera_pose=pose)
                                ).process(pcl.xyz, pcl.valid)
    pcl_share, pcl_count = plane_coverage(result, -0.05, 0.05)
    return {'pcl_table_coverage': pcl_share, 'pcl_table_inliers': pcl_count,
            'tum_desk_coverage': tum_share, 'tum_desk_inliers': tum_count,
            'tum_desk_piece_coverage': piece_share, 'tum_desk_piece_inliers': piece_count}
