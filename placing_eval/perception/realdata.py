# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Loaders for the two real captures in test/data/realdata (see its PROVENANCE.md).

- TUM RGB-D fr1 desk (Kinect v1): a 640 x 480 16-bit depth PNG (metres = value / 5000,
  0 = no depth) back-projected with the TUM fr1 intrinsics, and the camera pose of the TUM
  ground truth (world +z up).
- PCL table_scene_mug_stereo_textured (textured-light stereo): an organized 640 x 480 PCD,
  DATA binary_compressed; Open3D's reader keeps the organized layout when it is told not to
  drop NaN points (checked: x / z and y / z of the points are linear in the column and row
  index, the pinhole layout, to 3e-6). There is no pose: level_pose() takes the dominant plane
  (RANSAC) as the horizontal.

Both give a RealFrame: an organized cloud in the camera optical frame (x right, y down, z
forward) as the pipeline takes it.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import pathlib

import numpy as np
import open3d
from placing_common.geometry import Pose
from placing_common.resources import data_root
from placing_perception.errors import PerceptionError

__all__ = ['REALDATA_DIR', 'TUM_DEPTH_FILE', 'PCL_TABLE_FILE', 'TUM_DEPTH_SCALE',
           'TUM_FR1_INTRINSICS', 'TUM_DESK_POSE', 'PinholeIntrinsics', 'RealFrame',
           'depth_to_xyz', 'load_tum_desk', 'load_pcl_table', 'read_organized_pcd',
           'level_pose']

REALDATA_DIR = data_root() / 'test' / 'data' / 'realdata'
TUM_DEPTH_FILE = 'tum_fr1_desk/depth_1305031459.274941.png'
PCL_TABLE_FILE = 'pcl_table_scene_mug_stereo/table_scene_mug_stereo_textured.pcd'
TUM_DEPTH_SCALE = 5000.0  # [depth units per m] of the TUM RGB-D benchmark


@dataclass(frozen=True)
class PinholeIntrinsics:
    """fx, fy: focal lengths [px]; cx, cy: principal point [px]; width, height [px]."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int


TUM_FR1_INTRINSICS = PinholeIntrinsics(517.3, 516.5, 318.6, 255.3, 640, 480)
# world_T_optical of the TUM ground truth for this frame, quaternion (x, y, z, w)
TUM_DESK_POSE = Pose([-0.2171, -0.0799, 1.3959], [-0.8445, -0.0451, 0.0954, 0.5251])


@dataclass(frozen=True, eq=False)
class RealFrame:
    """
    One real capture.

    name: short name; xyz: (H, W, 3) float32 optical frame [m], (0, 0, 0) where invalid;
    valid: (H, W) bool; rgb: (H, W, 3) uint8 or None; world_T_optical: the camera pose or
    None (not known); intrinsics: PinholeIntrinsics or None; source: the file read.
    """

    name: str
    xyz: np.ndarray
    valid: np.ndarray
    rgb: np.ndarray | None
    world_T_optical: Pose | None
    intrinsics: PinholeIntrinsics | None
    source: pathlib.Path

    @property
    def valid_fraction(self) -> float:
        """Return the share of pixels with a point."""
        return float(self.valid.mean())


def depth_to_xyz(depth_m: np.ndarray, intrinsics: PinholeIntrinsics) -> np.ndarray:
    """
    Back-project an (H, W) depth image [m] (0 = none) to (H, W, 3) float32 optical points.

    Pixel (u, v) at depth z is ((u - cx) z / fx, (v - cy) z / fy, z).
    """
    depth = np.asarray(depth_m, dtype=np.float32)
    if depth.ndim != 2:
        raise PerceptionError(f'a depth image is H x W, got shape {depth.shape}')
    height, width = depth.shape
    a = ((np.arange(width) - intrinsics.cx) / intrinsics.fx).astype(np.float32)
    b = ((np.arange(height) - intrinsics.cy) / intrinsics.fy).astype(np.float32)
    xyz = np.empty((height, width, 3), np.float32)
    xyz[..., 0] = depth * a[None, :]
    xyz[..., 1] = depth * b[:, None]
    xyz[..., 2] = depth
    return xyz


def _root(root) -> pathlib.Path:
    return pathlib.Path(root) if root is not None else REALDATA_DIR


def load_tum_desk(root: str | pathlib.Path | None = None) -> RealFrame:
    """Read the TUM fr1 desk depth frame from root (default REALDATA_DIR)."""
    path = _root(root) / TUM_DEPTH_FILE
    if not path.is_file():
        raise PerceptionError(f'no TUM depth image at {path}')
    raw = np.asarray(open3d.io.read_image(str(path)))
    if raw.dtype != np.uint16 or raw.ndim != 2:
        raise PerceptionError(f'{path}: expected a 16-bit single-channel PNG, got {raw.dtype} '
                              f'{raw.shape}')
    depth = raw.astype(np.float32) / np.float32(TUM_DEPTH_SCALE)
    intrinsics = TUM_FR1_INTRINSICS
    if raw.shape != (intrinsics.height, intrinsics.width):
        raise PerceptionError(f'{path}: {raw.shape[1]} x {raw.shape[0]}, the fr1 intrinsics are '
                              f'for {intrinsics.width} x {intrinsics.height}')
    return RealFrame('tum_fr1_desk', depth_to_xyz(depth, intrinsics), raw > 0, None,
                     TUM_DESK_POSE, intrinsics, path)


def _pcd_header(path: pathlib.Path) -> dict:
    header = {}
    with open(path, 'rb') as stream:
        for _ in range(32):
            line = stream.readline().decode('ascii', 'replace').strip()
            if not line or line.startswith('#'):
                continue
            key, _, value = line.partition(' ')
            header[key.upper()] = value.split()
            if key.upper() == 'DATA':
                break
    return header


def read_organized_pcd(path: str | pathlib.Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Read an organized PCD (any DATA encoding Open3D reads, binary_compressed included).

    Return (H, W, 3) float32 xyz with NaN points set to 0, (H, W) bool valid and
    (H, W, 3) uint8 rgb (zeros when the file has no colour).
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise PerceptionError(f'no PCD file at {path}')
    header = _pcd_header(path)
    try:
        width, height = int(header['WIDTH'][0]), int(header['HEIGHT'][0])
    except (KeyError, IndexError, ValueError) as err:
        raise PerceptionError(f'{path}: no WIDTH / HEIGHT in the PCD header') from err
    if height < 2:
        raise PerceptionError(f'{path}: the cloud is not organized (HEIGHT {height})')
    cloud = open3d.io.read_point_cloud(str(path), remove_nan_points=False,
                                       remove_infinite_points=False)
    points = np.asarray(cloud.points)
    if points.shape != (width * height, 3):
        raise PerceptionError(f'{path}: read {len(points)} points, the header says '
                              f'{width} x {height}')
    xyz = points.reshape(height, width, 3).astype(np.float32)
    valid = np.isfinite(xyz).all(axis=2) & (xyz[..., 2] > 0)
    xyz[~valid] = 0.0
    rgb = np.zeros((height, width, 3), np.uint8)
    if cloud.has_colors():
        colours = np.asarray(cloud.colors).reshape(height, width, 3)
        rgb = np.clip(np.rint(colours * 255.0), 0, 255).astype(np.uint8)
    return xyz, valid, rgb


def load_pcl_table(root: str | pathlib.Path | None = None) -> RealFrame:
    """Read PCL's table_scene_mug_stereo_textured cloud from root (default REALDATA_DIR)."""
    path = _root(root) / PCL_TABLE_FILE
    xyz, valid, rgb = read_organized_pcd(path)
    return RealFrame('pcl_table_scene_mug_stereo', xyz, valid, rgb, None, None, path)


def level_pose(xyz: np.ndarray, valid: np.ndarray, rng: np.random.Generator,
               distance: float = 0.01, iterations: int = 1000) -> tuple[Pose, np.ndarray, float]:
    """
    Return a world_T_optical that makes the dominant plane the world's z = 0.

    xyz: (H, W, 3) optical points [m]; valid: (H, W) bool; rng seeds Open3D's RANSAC;
    distance: RANSAC inlier distance [m]. The plane (refined by least squares on its inliers)
    gets the world +z along its normal turned towards the camera; world x is the optical x
    projected onto the plane; the camera is at (0, 0, its distance to the plane).
    Return the pose, the (3,) unit normal in the optical frame and the inlier share.
    """
    points = np.asarray(xyz, np.float64)[np.asarray(valid, bool)]
    if len(points) < 3:
        raise PerceptionError('fewer than 3 valid points: no plane')
    cloud = open3d.geometry.PointCloud(open3d.utility.Vector3dVector(points))
    open3d.utility.random.seed(int(rng.integers(2 ** 31)))
    _, inliers = cloud.segment_plane(distance, 3, iterations)
    chosen = points[np.asarray(inliers)]
    centroid = chosen.mean(axis=0)
    _, vectors = np.linalg.eigh(np.cov((chosen - centroid).T))
    normal = vectors[:, 0]
    if np.dot(normal, -centroid) < 0:  # towards the camera at the optical origin
        normal = -normal
    x_axis = np.array([1.0, 0.0, 0.0]) - normal[0] * normal
    if np.linalg.norm(x_axis) < 1e-6:
        raise PerceptionError('the plane is perpendicular to the optical x axis')
    x_axis /= np.linalg.norm(x_axis)
    y_axis = np.cross(normal, x_axis)
    matrix = np.eye(4)
    matrix[:3, :3] = np.stack([x_axis, y_axis, normal])  # rows: world axes in optical coords
    height = float(-np.dot(normal, centroid))  # camera height above the plane
    matrix[:3, 3] = [0.0, 0.0, height]
    if not math.isfinite(height) or height <= 0:
        raise PerceptionError('the camera is not above the dominant plane')
    return Pose.from_matrix(matrix), normal, len(chosen) / len(points)
