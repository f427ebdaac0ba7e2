# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Synthetic organized clouds for tests, calibration and benchmarks: a ray-cast D435.

The camera is placing_eval.sim.camera's pinhole model (no distortion), the one of the
recordings too; it looks at a scene of a floor plane, oriented boxes and spheres given in the
world frame; the depth gets the D435's stereo noise RMS(z) = z^2 * subpixel / (f_px *
baseline), spatially correlated (a Gaussian-filtered white field, rescaled to unit variance),
and is rounded to the depth unit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_common.cell import Container
from placing_common.geometry import Pose
from placing_eval.sim.camera import CameraModel as PinholeModel
from placing_perception.validation import check_number
from scipy import ndimage

__all__ = ['CameraModel', 'Box', 'Sphere', 'SyntheticScene', 'correlated_noise', 'render',
           'add_depth_noise', 'container_scene', 'cluttered_scene']


@dataclass(frozen=True)
class CameraModel(PinholeModel):
    """
    The D435 pinhole model of placing_eval.sim.camera with the stereo noise of Intel's formula.

    width, height [pixels] (1280 x 720 here), hfov_deg [deg]: see PinholeModel; baseline:
    stereo baseline [m]; subpixel: disparity accuracy [pixels]; depth_unit [m].
    """

    width: int = 1280
    height: int = 720
    hfov_deg: float = 87.0
    baseline: float = 0.050
    subpixel: float = 0.08
    depth_unit: float = 0.001

    def __post_init__(self) -> None:
        """Validate the noise parameters (the pinhole's own are checked by PinholeModel)."""
        super().__post_init__()
        object.__setattr__(self, 'baseline',
                           check_number('baseline', self.baseline, 0.0, 1.0, low_open=True))
        object.__setattr__(self, 'subpixel', check_number('subpixel', self.subpixel, 0.0, 10.0))
        object.__setattr__(self, 'depth_unit',
                           check_number('depth_unit', self.depth_unit, 0.0, 1.0))

    def depth_rms(self, depth):
        """RMS depth noise [m] at depth [m] (scalar or array): z^2 subpixel / (fx baseline)."""
        return np.asarray(depth) ** 2 * self.subpixel / (self.fx * self.baseline)


@dataclass(frozen=True)
class Box:
    """An oriented box: pose of its centre in the world, full edge lengths [m]."""

    pose: Pose
    size: tuple


@dataclass(frozen=True)
class Sphere:
    """A sphere: centre in the world [m] and radius [m]."""

    center: tuple
    radius: float


@dataclass(frozen=True)
class SyntheticScene:
    """A floor plane at z = floor_height (None: no floor) plus boxes and spheres, world frame."""

    boxes: tuple = ()
    spheres: tuple = ()
    floor_height: float | None = 0.0


def correlated_noise(shape: tuple, correlation_px: float, rng: np.random.Generator
                     ) -> np.ndarray:
    """
    Return a zero-mean unit-variance Gaussian field of shape (H, W).

    correlation_px: standard deviation of the Gaussian filter [pixels]; 0 = white noise.
    """
    white = rng.standard_normal(shape)
    if correlation_px <= 0:
        return white
    smooth = ndimage.gaussian_filter(white, correlation_px, mode='wrap')
    return smooth / smooth.std()


def _hit_box(origin: np.ndarray, rays: np.ndarray, box: Box) -> np.ndarray:
    """Ray parameter t of the first hit of rays (N, 3) from origin (3,) with box; inf if none."""
    rotation = box.pose.matrix()[:3, :3]
    local_origin = rotation.T @ (origin - box.pose.position)
    local_rays = rays @ rotation
    half = np.asarray(box.size, float) / 2
    with np.errstate(divide='ignore', invalid='ignore'):
        t1 = (-half - local_origin) / local_rays
        t2 = (half - local_origin) / local_rays
    near = np.nanmax(np.minimum(t1, t2), axis=1)
    far = np.nanmin(np.maximum(t1, t2), axis=1)
    hit = (near <= far) & (near > 0)
    return np.where(hit, near, np.inf)


def _hit_sphere(origin: np.ndarray, rays: np.ndarray, sphere: Sphere) -> np.ndarray:
    offset = origin - np.asarray(sphere.center, float)
    a = np.einsum('ij,ij->i', rays, rays)
    b = 2 * rays @ offset
    c = offset @ offset - sphere.radius ** 2
    disc = b * b - 4 * a * c
    with np.errstate(invalid='ignore'):
        t = (-b - np.sqrt(disc)) / (2 * a)
    return np.where((disc >= 0) & (t > 0), t, np.inf)


def render(camera: CameraModel, world_T_optical: Pose, scene: SyntheticScene,
           max_depth: float = 10.0) -> np.ndarray:
    """
    Ray-cast the scene; return the noiseless (H, W, 3) float64 cloud in the optical frame.

    Pixels that see nothing within max_depth [m] are (0, 0, 0).
    """
    rays_opt = camera.rays().reshape(-1, 3)
    matrix = world_T_optical.matrix()
    rays_world = rays_opt @ matrix[:3, :3].T
    origin = matrix[:3, 3]
    best = np.full(len(rays_opt), np.inf)
    if scene.floor_height is not None:
        with np.errstate(divide='ignore', invalid='ignore'):
            t = (scene.floor_height - origin[2]) / rays_world[:, 2]
        best = np.where(t > 0, t, np.inf)
    for box in scene.boxes:
        np.minimum(best, _hit_box(origin, rays_world, box), out=best)
    for sphere in scene.spheres:
        np.minimum(best, _hit_sphere(origin, rays_world, sphere), out=best)
    best[best > max_depth] = np.inf
    xyz = rays_opt * np.where(np.isfinite(best), best, 0.0)[:, None]
    return xyz.reshape(camera.height, camera.width, 3)


def add_depth_noise(xyz: np.ndarray, camera: CameraModel, rng: np.random.Generator,
                    correlation_px: float = 2.0, quantize: bool = True) -> np.ndarray:
    """
    Return a float32 copy of an (H, W, 3) optical-frame cloud with D435 depth noise.

    Each point moves along its ray; depth is rounded to camera.depth_unit when quantize.
    Invalid points (z = 0) stay (0, 0, 0).
    """
    z = xyz[..., 2]
    valid = z > 0
    noisy = z + camera.depth_rms(z) * correlated_noise(z.shape, correlation_px, rng)
    if quantize and camera.depth_unit > 0:
        noisy = np.rint(noisy / camera.depth_unit) * camera.depth_unit
    valid &= noisy > 0
    scale = np.divide(noisy, z, out=np.zeros_like(z), where=valid)
    return (xyz * scale[..., None]).astype(np.float32)


def container_scene(container=None, objects: tuple = (), spheres: tuple = ()) -> SyntheticScene:
    """Return the container's floor (z = 0) and walls plus the given Boxes and Spheres."""
    container = container if container is not None else Container()
    centers, sizes = container.boxes()
    walls = tuple(Box(Pose(c), tuple(s)) for c, s in zip(centers[1:], sizes[1:]))
    return SyntheticScene(boxes=walls + tuple(objects), spheres=tuple(spheres), floor_height=0.0)


def cluttered_scene() -> SyntheticScene:
    """Return a test scene: three boxes of different heights, a tilted lid and a ball."""
    tilted = Pose([0.17, 0.22, 0.12], [0.0, np.sin(0.1 / 2), 0.0, np.cos(0.1 / 2)])
    objects = (
        Box(Pose([-0.12, -0.18, 0.10]), (0.30, 0.24, 0.20)),
        Box(Pose([0.15, -0.20, 0.06]), (0.20, 0.26, 0.12)),
        Box(Pose([-0.10, 0.20, 0.16]), (0.26, 0.30, 0.32)),
        Box(tilted, (0.18, 0.20, 0.05)),
    )
    return container_scene(objects=objects, spheres=(Sphere((0.17, 0.02, 0.08), 0.08),))
