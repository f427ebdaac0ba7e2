# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Ray casting a scene from the D435 and turning the exact depth into sensor frames.

SceneRenderer casts the camera's rays once (Open3D's RaycastingScene): up to MAX_LAYERS hits per
pixel, following each ray through transparent parts, and for every hit whether the right imager
sees it (stereo shadow). D435Simulator then makes frames: per pixel it picks which layer the
sensor measures (transparent parts return, pass or lose the pattern), drops pixels in blobs on
poor materials and at edges, adds correlated depth noise along the ray and quantises to 1 mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d
from placing_common.geometry import Pose
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.materials import material_index, MATERIALS
from placing_eval.sim.model import SceneModel
from placing_eval.sim.noise import (D435NoiseConfig, depth_rms, min_depth, mixed_field,
                                    sigma_scale, smooth_field)
from scipy.ndimage import maximum_filter, minimum_filter
from scipy.special import ndtr


__all__ = ['SceneRenderer', 'D435Simulator', 'Frame', 'RayHits', 'MAX_LAYERS',
           'build_raycasting_scenes']

MAX_LAYERS = 4
_STEP = 1e-4  # [m] step past a transparent hit before casting on
_SHADOW_SLACK = 0.002  # [m] a right-imager ray that stops this short of the point is blocked


@dataclass(frozen=True, eq=False)
class RayHits:
    """
    Noise-free hits of the camera's rays, per layer.

    depth: (L, H, W) float64 optical z [m], inf without a hit; material: (L, H, W) int16 index
    into materials (0 = no hit); obj: (L, H, W) int16 index into the scene's objects (-1 = none);
    shaded: (L, H, W, 3) uint8 colour; shadow: (L, H, W) bool, the right imager cannot see the
    hit; materials: tuple of material names, index 0 unused.
    """

    depth: np.ndarray
    material: np.ndarray
    obj: np.ndarray
    shaded: np.ndarray
    shadow: np.ndarray
    materials: tuple


@dataclass(frozen=True, eq=False)
class Frame:
    """
    One sensor frame in the optical frame.

    xyz: (H, W, 3) float32 [m], (0, 0, 0) where invalid; rgb: (H, W, 3) uint8, 0 where invalid;
    valid: (H, W) bool; depth_mm: (H, W) uint16 depth in depth units (0 = no depth); layer:
    (H, W) int8 which hit layer was measured (-1 = none).
    """

    xyz: np.ndarray
    rgb: np.ndarray
    valid: np.ndarray
    depth_mm: np.ndarray
    layer: np.ndarray


def build_raycasting_scenes(model: SceneModel):
    """Return (full scene, opaque scene, [(object index, material name)] per geometry id)."""
    full = o3d.t.geometry.RaycastingScene()
    opaque = o3d.t.geometry.RaycastingScene()
    table = []
    for index, obj in enumerate(model.objects):
        for part in obj.parts:
            vertices = o3d.core.Tensor(obj.world_vertices(part).astype(np.float32))
            triangles = o3d.core.Tensor(part.triangles.astype(np.uint32))
            gid = full.add_triangles(vertices, triangles)
            if gid != len(table):
                raise RuntimeError('Open3D geometry ids are not consecutive')
            table.append((index, part.material))
            if not MATERIALS[part.material].transparent:
                opaque.add_triangles(vertices, triangles)
    return full, opaque, table


class SceneRenderer:
    """Casts a camera's rays into a scene once and keeps the hits (see RayHits)."""

    def __init__(self, model: SceneModel, camera: CameraModel, camera_pose: Pose,
                 config: D435NoiseConfig = D435NoiseConfig()) -> None:
        self.model, self.camera, self.camera_pose, self.config = model, camera, camera_pose, \
            config
        self.full, self.opaque, self.table = build_raycasting_scenes(model)
        self.hits = self._cast()

    def _rays(self) -> tuple[np.ndarray, np.ndarray]:
        matrix = self.camera_pose.matrix()
        directions = self.camera.rays().reshape(-1, 3) @ matrix[:3, :3].T
        return matrix[:3, 3], directions

    def _cast(self) -> RayHits:
        camera = self.camera
        origin, directions = self._rays()
        count = directions.shape[0]
        names = ('',) + tuple(sorted(MATERIALS))
        index = material_index()
        geometry_material = np.array([index[m] for _, m in self.table] + [0], dtype=np.int16)
        geometry_object = np.array([i for i, _ in self.table] + [-1], dtype=np.int16)
        transparent = np.array([False] + [MATERIALS[n].transparent for n in names[1:]])
        colours = np.array([(0, 0, 0)] + [MATERIALS[n].color for n in names[1:]], np.float64)

        depth = np.full((MAX_LAYERS, count), np.inf)
        material = np.zeros((MAX_LAYERS, count), dtype=np.int16)
        obj = np.full((MAX_LAYERS, count), -1, dtype=np.int16)
        shaded = np.zeros((MAX_LAYERS, count, 3), dtype=np.uint8)
        shadow = np.zeros((MAX_LAYERS, count), dtype=bool)
        start = np.zeros(count)
        active = np.arange(count)
        unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
        for layer in range(MAX_LAYERS):
            if active.size == 0:
                break
            rays = np.hstack([origin + start[active, None] * directions[active],
                              directions[active]]).astype(np.float32)
            result = self.full.cast_rays(o3d.core.Tensor(rays))
            t_hit = result['t_hit'].numpy().astype(np.float64)
            gid = result['geometry_ids'].numpy().astype(np.int64)
            hit = np.isfinite(t_hit)
            gid = np.where(hit, gid, len(self.table))
            normals = result['primitive_normals'].numpy().astype(np.float64)
            t_total = start[active] + t_hit
            depth[layer, active] = t_total
            material[layer, active] = geometry_material[gid]
            obj[layer, active] = geometry_object[gid]
            facing = np.abs(np.sum(normals * unit[active], axis=1))
            shade = np.where(hit, 0.55 + 0.45 * facing, 0.0)
            shaded[layer, active] = np.clip(np.rint(colours[material[layer, active]]
                                                    * shade[:, None]), 0, 255).astype(np.uint8)
            if self.config.stereo_shadow:
                shadow[layer, active] = self._shadowed(origin + t_total[:, None]
                                                       * directions[active], hit)
            go_on = hit & transparent[material[layer, active]]
            start[active[go_on]] = t_total[go_on] + _STEP
            active = active[go_on]
        shape = (MAX_LAYERS, camera.height, camera.width)
        return RayHits(depth.reshape(shape), material.reshape(shape), obj.reshape(shape),
                       shaded.reshape(shape + (3,)), shadow.reshape(shape), names)

    def _shadowed(self, points: np.ndarray, hit: np.ndarray) -> np.ndarray:
        """Return (N,) bool: the right imager's view of each (N, 3) world point is blocked."""
        matrix = self.camera_pose.matrix()
        right = matrix[:3, 3] + matrix[:3, 0] * self.config.baseline
        out = np.zeros(len(points), dtype=bool)
        if not np.any(hit):
            return out
        toward = points[hit] - right
        length = np.linalg.norm(toward, axis=1)
        rays = np.hstack([np.broadcast_to(right, toward.shape), toward]).astype(np.float32)
        t_hit = self.opaque.cast_rays(o3d.core.Tensor(rays))['t_hit'].numpy()
        out[hit] = t_hit < 1.0 - _SHADOW_SLACK / length
        return out


class D435Simulator:
    """
    Makes D435 frames of a rendered scene.

    rng draws the static noise and dropout patterns at construction and every frame's dynamic
    part after it, so one seed gives one sequence of frames. config: the noise model (default
    the renderer's; another one reuses the ray casting, e.g. at another noise_scale; its
    baseline and stereo_shadow must be the renderer's).
    """

    def __init__(self, renderer: SceneRenderer, rng: np.random.Generator,
                 config: D435NoiseConfig | None = None) -> None:
        self.renderer, self.rng = renderer, rng
        self.config = config if config is not None else renderer.config
        camera = renderer.camera
        self.shape = (camera.height, camera.width)
        names = renderer.hits.materials
        self._dropout = np.array([1.0] + [MATERIALS[n].dropout for n in names[1:]])
        self._returns = np.array([0.0] + [MATERIALS[n].returns for n in names[1:]])
        self._passes = np.array([0.0] + [MATERIALS[n].passes for n in names[1:]])
        self._transparent = np.array([False] + [MATERIALS[n].transparent for n in names[1:]])
        self._noise_scale = np.array([1.0] + [MATERIALS[n].noise_scale for n in names[1:]])
        config = self.config
        scale = sigma_scale(camera.width, config)
        self._static_sigma = config.static_sigma_px * scale
        self._dynamic_sigma = config.dynamic_sigma_px * scale
        self._hole_sigma = config.hole_sigma_px * scale
        self._static_noise = smooth_field(rng, self.shape, self._static_sigma)
        self._static_holes = smooth_field(rng, self.shape, self._hole_sigma)
        self._static_film = [smooth_field(rng, self.shape, self._hole_sigma)
                             for _ in range(MAX_LAYERS)]
        self._ray_a, self._ray_b = camera.ray_factors()
        self._min_z = min_depth(camera.fx, config)

    def _choose_layer(self) -> np.ndarray:
        """Return (H, W) int8: which layer each pixel measures (-1 = none)."""
        hits, config = self.renderer.hits, self.config
        chosen = np.full(self.shape, -1, dtype=np.int8)
        open_ = np.ones(self.shape, dtype=bool)
        for layer in range(MAX_LAYERS):
            material = hits.material[layer]
            solid = open_ & (material > 0) & ~self._transparent[material]
            chosen[solid] = layer
            clear = open_ & self._transparent[material]
            if not np.any(clear):
                break
            draw = ndtr(mixed_field(self._static_film[layer],
                                    smooth_field(self.rng, self.shape, self._hole_sigma),
                                    config.hole_static_share))
            returns = clear & (draw < self._returns[material])
            chosen[returns] = layer
            open_ = clear & (draw >= 1.0 - self._passes[material])
        return chosen

    def next_frame(self) -> Frame:
        """Return the next frame."""
        hits, config, camera = self.renderer.hits, self.config, self.renderer.camera
        layer = self._choose_layer()
        rows, cols = np.indices(self.shape)
        pick = np.clip(layer, 0, None)
        z_true = hits.depth[pick, rows, cols]
        material = np.where(layer >= 0, hits.material[pick, rows, cols], 0)
        valid = (layer >= 0) & np.isfinite(z_true)
        z_true = np.where(valid, z_true, 0.0)
        holes = ndtr(mixed_field(self._static_holes,
                                 smooth_field(self.rng, self.shape, self._hole_sigma),
                                 config.hole_static_share))
        valid &= holes >= self._dropout[material]
        valid &= ~hits.shadow[pick, rows, cols]
        noise = mixed_field(self._static_noise,
                            smooth_field(self.rng, self.shape, self._dynamic_sigma),
                            config.static_share)
        if config.white_share > 0.0:
            noise = mixed_field(self.rng.standard_normal(self.shape), noise,
                                config.white_share)
        z_noisy = z_true + depth_rms(z_true, camera.fx, config) * self._noise_scale[material] \
            * noise
        depth_units = np.rint(z_noisy / config.depth_unit)
        valid &= (z_true >= self._min_z) & (z_true <= config.max_range) & (depth_units > 0)
        edge_source = np.where(valid, z_true, 0.0)
        span = maximum_filter(edge_source, size=3) - minimum_filter(
            np.where(valid, z_true, np.inf), size=3)
        edges = valid & (span > config.edge_jump)
        valid &= ~(edges & (self.rng.random(self.shape) < config.edge_dropout))
        depth_mm = np.where(valid, depth_units, 0).astype(np.uint16)
        z = depth_mm.astype(np.float32) * np.float32(config.depth_unit)
        xyz = np.empty(self.shape + (3,), dtype=np.float32)
        xyz[..., 0] = z * self._ray_a[None, :]
        xyz[..., 1] = z * self._ray_b[:, None]
        xyz[..., 2] = z
        rgb = np.where(valid[..., None], hits.shaded[pick, rows, cols], 0).astype(np.uint8)
        return Frame(xyz, rgb, valid, depth_mm, np.where(valid, layer, -1).astype(np.int8))
