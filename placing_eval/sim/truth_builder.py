# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Measuring a scene's support surfaces: what covers them, how flat they are, what the camera sees.

For each designed surface: holes are the footprints of other objects that rise above it;
the exposed part (outline minus holes) is sampled on a grid; a ray cast straight down at each
sample finds the real surface (its height spread is the tolerance); a ray from the camera to
each sample tells whether the camera sees it.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d
from placing_common.cell import Cell
from placing_eval.sim.ground_truth import GroundTruth, SupportSurface
from placing_eval.sim.materials import MATERIALS
from placing_eval.sim.model import SceneModel
from placing_eval.sim.render import SceneRenderer
from placing_eval.sim.scenes import convex_overlap, footprint
from shapely.geometry import Polygon


__all__ = ['compute_ground_truth', 'sample_exposed']

_ABOVE = 0.001  # [m] an object counts as covering a surface if it rises this far above it
_VISIBLE_SLACK = 0.003  # [m] a camera ray may stop this short of a sample and still see it


def sample_exposed(surface: SupportSurface, step: float) -> np.ndarray:
    """Return (N, 2) grid points [m] of step [m] on a surface's exposed part."""
    low, high = surface.outline.min(axis=0), surface.outline.max(axis=0)
    xs = np.arange(low[0] + step / 2, high[0], step)
    ys = np.arange(low[1] + step / 2, high[1], step)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    return grid[surface.exposed(grid)]


def _polygon_area(polygon: np.ndarray) -> float:
    return float(Polygon(polygon).area)


def _cast(scene, origins: np.ndarray, directions: np.ndarray):
    rays = np.hstack([origins, directions]).astype(np.float32)
    result = scene.cast_rays(o3d.core.Tensor(rays))
    return result['t_hit'].numpy().astype(np.float64), result['geometry_ids'].numpy()


def compute_ground_truth(model: SceneModel, renderer: SceneRenderer, cell: Cell,
                         recording: dict) -> GroundTruth:
    """Return the GroundTruth of a scene rendered by renderer (its camera and noise model)."""
    hulls = {obj.name: footprint(obj) for obj in model.objects[1:]}
    tops = {obj.name: obj.z_range()[1] for obj in model.objects}
    origin = renderer.camera_pose.matrix()[:3, 3]
    world_T_optical = renderer.camera_pose.matrix()
    top_z = max(cell.container.wall_height, max(tops.values())) + 0.2
    surfaces = []
    for spec in model.surfaces:
        holes = tuple(hull for name, hull in hulls.items()
                      if name != spec.owner and tops[name] > spec.height + _ABOVE
                      and convex_overlap(spec.outline, hull))
        draft = SupportSurface(spec.name, spec.owner, spec.height, spec.outline, holes, 0.0,
                               spec.kind, 0.0, 0.0)
        outline_area = _polygon_area(spec.outline)
        step = float(np.clip(np.sqrt(outline_area) / 40.0, 0.001, 0.005))
        samples = sample_exposed(draft, step)
        area = len(samples) * step * step
        scene = renderer.full if spec.kind == 'film' else renderer.opaque
        tolerance, visible = 0.0, 0.0
        if len(samples):
            down = np.tile([0.0, 0.0, -1.0], (len(samples), 1))
            start = np.column_stack([samples, np.full(len(samples), top_z)])
            t_hit, _ = _cast(scene, start, down)
            z = top_z - t_hit
            z = np.where(np.isfinite(z), z, spec.height)
            tolerance = float(np.max(np.abs(z - spec.height)))
            points = np.column_stack([samples, z + 0.0005])
            toward = points - origin
            t_cam, _ = _cast(scene, np.broadcast_to(origin, toward.shape), toward)
            length = np.linalg.norm(toward, axis=1)
            seen = t_cam >= 1.0 - _VISIBLE_SLACK / length
            optical = (points - world_T_optical[:3, 3]) @ world_T_optical[:3, :3]
            pixels, depth = renderer.camera.project(optical)
            in_image = (depth > 0) & (pixels[:, 0] >= -0.5) & (pixels[:, 1] >= -0.5) \
                & (pixels[:, 0] <= renderer.camera.width - 0.5) \
                & (pixels[:, 1] <= renderer.camera.height - 0.5)
            visible = float(np.mean(seen & in_image))
        surfaces.append(SupportSurface(spec.name, spec.owner, spec.height, spec.outline, holes,
                                       area, spec.kind, tolerance, visible))
    used = sorted({part.material for obj in model.objects for part in obj.parts})
    materials = {name: {key: getattr(MATERIALS[name], key) for key in (
        'color', 'dropout', 'noise_scale', 'transparent', 'returns', 'passes')}
        for name in used}
    for values in materials.values():
        values['color'] = list(values['color'])
    return GroundTruth(
        scene=model.name, description=model.description, world_frame=cell.world_frame,
        camera_frame=cell.camera_frame, camera=renderer.camera,
        camera_pose=renderer.camera_pose, container=cell.container, objects=model.objects,
        surfaces=tuple(surfaces), noise=renderer.config, materials=materials,
        recording=dict(recording))
