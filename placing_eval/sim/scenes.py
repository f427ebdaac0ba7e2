# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The seven test scenes of the thesis's chapter 4, placed in the cell's roller container.

World frame of config/cell.yaml: origin at the centre of the container floor's top, +z up,
container inner 0.60 (x) x 0.80 (y) m. In 4.1 every supporting object stands on a layer of boxes
(thesis: "Each supporting object stands on a layer of boxes").
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from placing_common.cell import Container
from placing_common.geometry import Pose
from placing_eval.sim.errors import SceneBuildError
from placing_eval.sim.model import SceneModel, SceneObject, SurfaceSpec
from placing_eval.sim.objects import (ball, bottle_pack, can_package, carton_box, container_parts,
                                      ObjectDesign, pet_food_bag, rectangle, toolbox, toy_car)
from scipy.spatial import ConvexHull


__all__ = ['SceneAssembler', 'SCENES', 'SCENE_NAMES', 'build_scene', 'convex_overlap']

_TOLERANCE = 1e-4  # [m] slack for touching objects and walls


def convex_overlap(a: np.ndarray, b: np.ndarray, tolerance: float = _TOLERANCE) -> bool:
    """
    Return whether two convex (N, 2) and (M, 2) polygons overlap by more than tolerance [m].

    Separating-axis test over the edge normals of both.
    """
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
        lengths = np.linalg.norm(normals, axis=1)
        normals = normals[lengths > 1e-12] / lengths[lengths > 1e-12, None]
        pa, pb = a @ normals.T, b @ normals.T
        gap = np.maximum(pb.min(axis=0) - pa.max(axis=0), pa.min(axis=0) - pb.max(axis=0))
        if np.any(gap > -tolerance):
            return False
    return True


def footprint(obj: SceneObject) -> np.ndarray:
    """Return the (K, 2) convex hull of an object's vertices in world xy [m]."""
    xy = obj.all_world_vertices()[:, :2]
    return xy[ConvexHull(xy).vertices]


class SceneAssembler:
    """Places objects in the container one by one and checks that each fits and is free."""

    def __init__(self, name: str, description: str, container: Container) -> None:
        self.name, self.description, self.container = name, description, container
        self.objects: list = [SceneObject('container', 'container', Pose(),
                                          container_parts(container))]
        self.surfaces: list = [SurfaceSpec('container/floor', 'container', 0.0,
                                           rectangle(*container.inner_size))]

    def top(self, name: str) -> float:
        """Return the highest world z of an object, film included [m]."""
        obj = next(o for o in self.objects if o.name == name)
        return obj.z_range()[1]

    def add(self, name: str, design: ObjectDesign, x: float, y: float, yaw: float = 0.0,
            on: str = 'container') -> SceneObject:
        """
        Place design with its base centre at (x, y) [m], turned by yaw [rad].

        It rests on the top of the object named on ('container': on the floor).
        """
        z = 0.0 if on == 'container' else self.top(on)
        obj = SceneObject(name, design.kind, Pose.from_xyz_yaw([x, y, z], yaw), design.parts,
                          rests_on=on)
        hull = footprint(obj)
        if not np.all(self.container.contains_xy(hull, margin=-_TOLERANCE)):
            raise SceneBuildError(f'{self.name}: {name} does not fit inside the container')
        low, high = obj.z_range()
        if high > self.container.wall_height:
            raise SceneBuildError(f'{self.name}: {name} rises above the container walls')
        for other in self.objects[1:]:
            other_low, other_high = other.z_range()
            if other_high <= low + _TOLERANCE or other_low >= high - _TOLERANCE:
                continue
            if convex_overlap(hull, footprint(other)):
                raise SceneBuildError(f'{self.name}: {name} overlaps {other.name}')
        self.objects.append(obj)
        matrix = obj.pose.matrix()
        for surface in design.surfaces:
            outline = surface.outline @ matrix[:2, :2].T + matrix[:2, 3]
            self.surfaces.append(SurfaceSpec(f'{name}/{surface.suffix}', name,
                                             z + surface.height, outline, surface.kind))
        return obj

    def box_layer(self, prefix: str, height: float, columns: int = 2, rows: int = 2,
                  gap: float = 0.004) -> list:
        """Fill the floor with columns x rows carton boxes of height [m], gap [m] apart."""
        sx, sy = self.container.inner_size
        size = (sx / columns - gap, sy / rows - gap, height)
        names = []
        for j in range(rows):
            for i in range(columns):
                name = f'{prefix}_{j * columns + i}'
                self.add(name, carton_box(size), (i + 0.5) * sx / columns - sx / 2,
                         (j + 0.5) * sy / rows - sy / 2)
                names.append(name)
        return names

    def build(self) -> SceneModel:
        """Return the finished scene."""
        return SceneModel(self.name, self.description, self.objects, self.surfaces)


def _toolbox(container: Container, rng: np.random.Generator) -> SceneModel:
    scene = SceneAssembler('toolbox', 'Thesis 4.1.1: a rigid toolbox (top 15 x 40 cm, sloped '
                           'sides) on a layer of boxes.', container)
    layer = scene.box_layer('layer', 0.20)
    scene.add('toolbox', toolbox(), 0.02, 0.0, 0.0, on=layer[0])
    return scene.build()


def _cans(container: Container, rng: np.random.Generator) -> SceneModel:
    scene = SceneAssembler('cans', 'Thesis 4.1.2: a package of 24 cans in film on a layer of '
                           'boxes.', container)
    layer = scene.box_layer('layer', 0.20)
    scene.add('cans', can_package(6, 4), 0.0, 0.02, np.pi / 2, on=layer[0])
    return scene.build()


def _pet_food(container: Container, rng: np.random.Generator) -> SceneModel:
    scene = SceneAssembler('pet_food', 'Thesis 4.1.3: a soft bag of pet food (42 x 26 cm), '
                           'curved at the sides, on a layer of boxes.', container)
    layer = scene.box_layer('layer', 0.20)
    scene.add('bag', pet_food_bag(rng), 0.0, 0.0, np.pi / 2, on=layer[0])
    return scene.build()


def _water_bottles(container: Container, rng: np.random.Generator) -> SceneModel:
    scene = SceneAssembler('water_bottles', 'Thesis 4.1.4: four packs of water bottles '
                           '(15 x 21 cm each) in transparent film on a layer of boxes.',
                           container)
    layer = scene.box_layer('layer', 0.20)
    for index, (x, y) in enumerate(((-0.0755, -0.1055), (0.0755, -0.1055),
                                    (-0.0755, 0.1055), (0.0755, 0.1055))):
        scene.add(f'bottles_{index}', bottle_pack(), x, y, 0.0, on=layer[0])
    return scene.build()


def _boxes(container: Container, rng: np.random.Generator) -> SceneModel:
    scene = SceneAssembler('boxes', 'Thesis 4.2.1: a roller container filled with two layers '
                           'of boxes; the upper layer covers half of the lower one.', container)
    scene.box_layer('lower', 0.20)
    # Two upper boxes side by side, 3 mm apart in height: one layer, seen as two clusters.
    scene.add('upper_0', carton_box((0.296, 0.396, 0.150)), -0.150, 0.200, on='lower_2')
    scene.add('upper_1', carton_box((0.296, 0.396, 0.153), 'cardboard_dark'), 0.150, 0.200,
              on='lower_3')
    return scene.build()


def _semi_filled(container: Container, rng: np.random.Generator) -> SceneModel:
    scene = SceneAssembler('semi_filled', 'Thesis 4.2.2: a semi-filled container: two stacks '
                           'of 12-can packages (two high and one high), the pet-food bag and a '
                           'carton box; no 40 x 27 cm face is free.', container)
    # 12-can packages (4 x 3 cans, 26.8 x 20.2 cm), long side along x.
    scene.add('cans_a0', can_package(4, 3), -0.166, -0.299)
    scene.add('cans_a1', can_package(4, 3), -0.166, -0.299, on='cans_a0')
    scene.add('cans_b0', can_package(4, 3), -0.166, -0.096)
    scene.add('bag', pet_food_bag(rng), -0.085, 0.268)
    scene.add('box', carton_box((0.25, 0.36, 0.28)), 0.170, -0.215)
    return scene.build()


def _clutter(container: Container, rng: np.random.Generator) -> SceneModel:
    scene = SceneAssembler('clutter', 'Thesis 4.2.3: clutter: the pet-food bag, the toolbox, '
                           'the 24-can package, a carton box, a ball and a toy car.', container)
    scene.add('cans', can_package(6, 4), -0.098, 0.263)
    scene.add('toolbox', toolbox(), 0.200, 0.160)
    scene.add('box', carton_box((0.24, 0.30, 0.15)), 0.175, -0.245)
    scene.add('bag', pet_food_bag(rng), -0.165, -0.175, np.pi / 2)
    scene.add('ball', ball(0.06), 0.035, 0.065)
    scene.add('car', toy_car(), 0.010, -0.250, np.pi / 2 + 0.15)
    return scene.build()


SCENES: dict[str, Callable[[Container, np.random.Generator], SceneModel]] = {
    'toolbox': _toolbox,
    'cans': _cans,
    'pet_food': _pet_food,
    'water_bottles': _water_bottles,
    'boxes': _boxes,
    'semi_filled': _semi_filled,
    'clutter': _clutter,
}
SCENE_NAMES = tuple(SCENES)


def build_scene(name: str, container: Container, rng: np.random.Generator) -> SceneModel:
    """Build the scene called name; rng draws the bag's bumps."""
    if name not in SCENES:
        raise SceneBuildError(f'unknown scene {name!r}; known: {", ".join(SCENE_NAMES)}')
    return SCENES[name](container, rng)
