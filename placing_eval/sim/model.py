# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""A synthetic scene as plain data: objects made of meshed parts, and their support surfaces."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from placing_common.geometry import Pose
from placing_eval.sim.errors import SceneBuildError
from placing_eval.sim.materials import MATERIALS
from placing_eval.sim.meshes import transform_vertices
from shapely.geometry import Polygon


__all__ = ['Part', 'SceneObject', 'SurfaceSpec', 'SceneModel', 'SURFACE_KINDS',
           'PRIMITIVE_TYPES']

SURFACE_KINDS = ('solid', 'film', 'soft')
PRIMITIVE_TYPES = ('box', 'frustum', 'cylinder', 'ellipsoid', 'mesh')


@dataclass(frozen=True, eq=False)
class Part:
    """
    One rigid piece of an object, in the object's frame.

    vertices: (V, 3) float64 [m]; triangles: (T, 3) int32, outward winding.
    solid: False for parts that have no volume to collide with (a wrapping film).
    primitive: an exact description for a physics check, in the object frame:
    {'type': 'box', 'center': [x, y, z], 'size': [sx, sy, sz]} (sizes are full edge lengths),
    {'type': 'frustum', 'center': base centre, 'bottom': [sx, sy], 'top': [sx, sy], 'height': h},
    {'type': 'cylinder', 'center': [x, y, z], 'radius': r, 'length': l, 'axis': 'x'|'y'|'z'},
    {'type': 'ellipsoid', 'center': [x, y, z], 'semi_axes': [a, b, c]} or {'type': 'mesh'} (use
    the triangles; for the lathe-turned cans and bottles and the bag's height field).
    """

    name: str
    material: str
    vertices: np.ndarray
    triangles: np.ndarray
    primitive: dict = field(default_factory=lambda: {'type': 'mesh'})
    solid: bool = True

    def __post_init__(self) -> None:
        if self.material not in MATERIALS:
            raise SceneBuildError(f'part {self.name}: unknown material {self.material!r}')
        vertices = np.asarray(self.vertices, dtype=np.float64)
        triangles = np.asarray(self.triangles, dtype=np.int32)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or triangles.ndim != 2 \
                or triangles.shape[1] != 3 or triangles.size == 0:
            raise SceneBuildError(f'part {self.name}: vertices V x 3 and triangles T x 3 needed')
        if triangles.min() < 0 or triangles.max() >= len(vertices):
            raise SceneBuildError(f'part {self.name}: triangle indices out of range')
        if self.primitive.get('type') not in PRIMITIVE_TYPES:
            raise SceneBuildError(f'part {self.name}: unknown primitive {self.primitive!r}')
        object.__setattr__(self, 'vertices', vertices)
        object.__setattr__(self, 'triangles', triangles)


@dataclass(frozen=True, eq=False)
class SceneObject:
    """
    A rigid object: parts in its own frame and its pose in the world (world_T_object).

    The object frame has its origin at the centre of the object's base, +z up; kind names the
    object type (container, carton_box, toolbox, can_package, pet_food_bag, bottle_pack, ball,
    toy_car); rests_on is the name of the object it stands on ('' for the container itself).
    """

    name: str
    kind: str
    pose: Pose
    parts: tuple
    rests_on: str = ''

    def __post_init__(self) -> None:
        object.__setattr__(self, 'parts', tuple(self.parts))
        if not self.parts:
            raise SceneBuildError(f'object {self.name} has no parts')

    def world_vertices(self, part: Part) -> np.ndarray:
        """Return (V, 3) world coordinates of one part's vertices [m]."""
        return transform_vertices(part.vertices, self.pose.matrix())

    def all_world_vertices(self, solid_only: bool = False) -> np.ndarray:
        """Return (N, 3) world coordinates of every part's vertices [m]."""
        return np.vstack([self.world_vertices(p) for p in self.parts
                          if p.solid or not solid_only])

    def z_range(self) -> tuple[float, float]:
        """Return the (min, max) world z of the object [m]."""
        z = self.all_world_vertices()[:, 2]
        return float(z.min()), float(z.max())


@dataclass(frozen=True, eq=False)
class SurfaceSpec:
    """
    A horizontal support surface as designed, in the world frame.

    owner: the object it belongs to; height: world z [m]; outline: (K, 2) convex polygon, world
    xy, counter-clockwise [m]; kind: 'solid' (a rigid, flat face the camera sees), 'film' (a
    wrapping film over a pack: an object would rest on it, the camera mostly sees through it) or
    'soft' (the pet-food bag: flat only within bumps).
    """

    name: str
    owner: str
    height: float
    outline: np.ndarray
    kind: str = 'solid'

    def __post_init__(self) -> None:
        if self.kind not in SURFACE_KINDS:
            raise SceneBuildError(f'surface {self.name}: kind must be one of {SURFACE_KINDS}')
        outline = np.asarray(self.outline, dtype=np.float64)
        if outline.ndim != 2 or outline.shape[1] != 2 or len(outline) < 3:
            raise SceneBuildError(f'surface {self.name}: outline must be K x 2 with K >= 3')
        if not Polygon(outline).exterior.is_ccw:
            outline = outline[::-1].copy()
        object.__setattr__(self, 'outline', outline)
        object.__setattr__(self, 'height', float(self.height))


@dataclass(frozen=True, eq=False)
class SceneModel:
    """A whole scene: name, a sentence on what it shows, objects and designed surfaces."""

    name: str
    description: str
    objects: tuple
    surfaces: tuple

    def __post_init__(self) -> None:
        object.__setattr__(self, 'objects', tuple(self.objects))
        object.__setattr__(self, 'surfaces', tuple(self.surfaces))
        names = [o.name for o in self.objects]
        if len(set(names)) != len(names):
            raise SceneBuildError(f'scene {self.name}: object names are not unique: {names}')
        surfaces = [s.name for s in self.surfaces]
        if len(set(surfaces)) != len(surfaces):
            raise SceneBuildError(f'scene {self.name}: surface names are not unique')
        for surface in self.surfaces:
            if surface.owner not in names:
                raise SceneBuildError(f'surface {surface.name}: unknown owner {surface.owner}')

    def object_named(self, name: str) -> SceneObject:
        """Return the object called name."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(name)
