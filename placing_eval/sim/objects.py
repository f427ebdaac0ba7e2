# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The objects of the thesis's chapter 4, as meshed parts with their support surfaces.

Each factory returns an ObjectDesign in the object's frame (origin at the centre of its base,
+z up). Sizes follow chapter 4 and DESIGN.md (in the thesis's cm); heights are typical of the
real objects.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_common.cell import Container
from placing_eval.sim.errors import SceneBuildError
from placing_eval.sim.meshes import (box_mesh, cylinder_mesh, ellipsoid_mesh, frustum_mesh,
                                     heightfield_mesh, lathe_mesh)
from placing_eval.sim.model import Part


__all__ = ['ObjectDesign', 'LocalSurface', 'carton_box', 'toolbox', 'can_package',
           'pet_food_bag', 'bottle_pack', 'ball', 'toy_car', 'container_parts',
           'rectangle', 'circle']


@dataclass(frozen=True, eq=False)
class LocalSurface:
    """A support surface in the object frame: name suffix, z [m], (K, 2) outline [m], kind."""

    suffix: str
    height: float
    outline: np.ndarray
    kind: str = 'solid'


@dataclass(frozen=True, eq=False)
class ObjectDesign:
    """An object before it is placed: kind, parts and support surfaces in its own frame."""

    kind: str
    parts: tuple
    surfaces: tuple = ()


def rectangle(sx: float, sy: float, cx: float = 0.0, cy: float = 0.0) -> np.ndarray:
    """Return a (4, 2) counter-clockwise rectangle of size (sx, sy) centred on (cx, cy) [m]."""
    hx, hy = sx / 2, sy / 2
    return np.array([[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy],
                     [cx - hx, cy + hy]])


def circle(radius: float, cx: float = 0.0, cy: float = 0.0, sides: int = 24) -> np.ndarray:
    """Return a (sides, 2) counter-clockwise polygon inscribed in a circle [m]."""
    angle = np.arange(sides) * 2 * np.pi / sides
    return np.stack([cx + radius * np.cos(angle), cy + radius * np.sin(angle)], axis=1)


def _box_part(name: str, material: str, size, center=(0.0, 0.0, 0.0),
              open_bottom: bool = False, solid: bool = True) -> Part:
    vertices, triangles = box_mesh(tuple(size), open_bottom=open_bottom)
    vertices = vertices + np.array([center[0], center[1], center[2]])
    primitive = {'type': 'box', 'center': [float(center[0]), float(center[1]),
                                           float(center[2] + size[2] / 2)],
                 'size': [float(s) for s in size]}
    return Part(name, material, vertices, triangles, primitive, solid)


def carton_box(size: tuple, material: str = 'cardboard') -> ObjectDesign:
    """Return a closed carton box of (sx, sy, sz) [m]; its top is a support surface."""
    if len(size) != 3 or min(size) <= 0:
        raise SceneBuildError(f'a carton box needs three positive sizes, got {size}')
    part = _box_part('box', material, size)
    top = LocalSurface('top', size[2], rectangle(size[0], size[1]))
    return ObjectDesign('carton_box', (part,), (top,))


def toolbox(top: tuple = (0.15, 0.40), height: float = 0.20, slope_inset: float = 0.02
            ) -> ObjectDesign:
    """
    Return a rigid toolbox: a 15 x 40 cm top, sides sloped out to a wider base (4.1.1).

    slope_inset: how much wider the base is on each side [m] (2 cm over 20 cm, about 6 deg).
    """
    bottom = (top[0] + 2 * slope_inset, top[1] + 2 * slope_inset)
    vertices, triangles = frustum_mesh(bottom, top, height)
    primitive = {'type': 'frustum', 'center': [0.0, 0.0, 0.0], 'bottom': list(bottom),
                 'top': list(top), 'height': height}
    part = Part('shell', 'toolbox', vertices, triangles, primitive)
    return ObjectDesign('toolbox', (part,), (LocalSurface('top', height,
                                                          rectangle(*top)),))


# A 33 cl can: 66 mm across, 115 mm tall; the lid (radius 25 mm, thesis 4.1.2) is recessed 4 mm
# inside a rim that the neck narrows to.
_CAN_RADII = np.array([0.0, 0.031, 0.033, 0.033, 0.029, 0.029, 0.0262, 0.0256, 0.0])
_CAN_HEIGHTS = np.array([0.0, 0.0, 0.004, 0.104, 0.112, 0.115, 0.115, 0.111, 0.111])
CAN_LID_RADIUS = 0.025


def can_package(columns: int = 6, rows: int = 4) -> ObjectDesign:
    """
    Return a package of columns x rows cans in film (4.1.2).

    24 cans are 6 x 4, about 40 x 27 cm.

    Columns run along x. Surfaces: the film over the rims ('film') and each can's lid ('solid',
    radius 2.5 cm, 4 mm below the rims).
    """
    radius = float(_CAN_RADII.max())
    pitch = 2 * radius
    vertices, triangles = lathe_mesh(_CAN_RADII, _CAN_HEIGHTS, 28)
    parts, surfaces = [], []
    rim = float(_CAN_HEIGHTS.max())
    lid = float(_CAN_HEIGHTS[-1])
    for j in range(rows):
        for i in range(columns):
            cx = (i - (columns - 1) / 2) * pitch
            cy = (j - (rows - 1) / 2) * pitch
            index = j * columns + i
            parts.append(Part(f'can_{index:02d}', 'aluminium', vertices + [cx, cy, 0.0],
                              triangles, {'type': 'mesh'}))
            surfaces.append(LocalSurface(f'lid_{index:02d}', lid,
                                         circle(CAN_LID_RADIUS, cx, cy)))
    size = (columns * pitch + 0.004, rows * pitch + 0.004, rim + 0.001)
    parts.append(_box_part('film', 'can_film', size, open_bottom=True, solid=False))
    surfaces.insert(0, LocalSurface('film', size[2], rectangle(size[0], size[1]), 'film'))
    return ObjectDesign('can_package', tuple(parts), tuple(surfaces))


_BOTTLE_RADII = np.array([0.0, 0.031, 0.034, 0.034, 0.031, 0.016, 0.0125, 0.0125, 0.0])
_BOTTLE_HEIGHTS = np.array([0.0, 0.0, 0.004, 0.135, 0.160, 0.185, 0.190, 0.197, 0.197])
_CAP_RADIUS, _CAP_BOTTOM, _CAP_TOP = 0.015, 0.196, 0.212


def bottle_pack(size: tuple = (0.15, 0.21)) -> ObjectDesign:
    """
    Return six 0.5 l water bottles (2 x 3) in a transparent film, 15 x 21 cm (4.1.4).

    Surfaces: the film over the caps ('film') and each opaque cap ('solid', radius 1.5 cm).
    """
    vertices, triangles = lathe_mesh(_BOTTLE_RADII, _BOTTLE_HEIGHTS, 28)
    cap_v, cap_t = cylinder_mesh(_CAP_RADIUS, _CAP_TOP - _CAP_BOTTOM, 'z', 20)
    cap_v = cap_v + [0.0, 0.0, (_CAP_TOP + _CAP_BOTTOM) / 2]
    parts, surfaces = [], []
    pitch_x, pitch_y = size[0] / 2, size[1] / 3
    for j in range(3):
        for i in range(2):
            cx, cy = (i - 0.5) * pitch_x, (j - 1) * pitch_y
            index = j * 2 + i
            parts.append(Part(f'bottle_{index}', 'pet', vertices + [cx, cy, 0.0], triangles))
            parts.append(Part(f'cap_{index}', 'cap', cap_v + [cx, cy, 0.0], cap_t, {
                'type': 'cylinder', 'center': [cx, cy, (_CAP_TOP + _CAP_BOTTOM) / 2],
                'radius': _CAP_RADIUS, 'length': _CAP_TOP - _CAP_BOTTOM, 'axis': 'z'}))
            # The outline stays inside the meshed cap's 20-gon.
            surfaces.append(LocalSurface(f'cap_{index}', _CAP_TOP,
                                         circle(_CAP_RADIUS - 0.0005, cx, cy, 16)))
    film = (size[0], size[1], _CAP_TOP + 0.001)
    parts.append(_box_part('film', 'bottle_film', film, open_bottom=True, solid=False))
    surfaces.insert(0, LocalSurface('film', film[2], rectangle(film[0], film[1]), 'film'))
    return ObjectDesign('bottle_pack', tuple(parts), tuple(surfaces))


def _rounded(t: np.ndarray, plateau: float) -> np.ndarray:
    """Return 1 on |t| <= plateau, falling as a quarter ellipse to 0 at |t| = 1."""
    s = np.clip((np.abs(t) - plateau) / (1.0 - plateau), 0.0, 1.0)
    return np.sqrt(1.0 - s ** 2)


def pet_food_bag(rng: np.random.Generator, size: tuple = (0.42, 0.26), height: float = 0.10,
                 plateau: tuple = (0.34, 0.17), bump_amplitude: float = 0.003,
                 bumps: int = 14) -> ObjectDesign:
    """
    Return a soft bag of pet food, 42 x 26 cm, curved at the sides, bumpy (4.1.3).

    The top is a height field: a plateau of plateau (x, y) [m] that falls to a 1.5 cm seam at
    the border as a quarter ellipse (17 cm wide, so a 26 x 20.5 cm box cannot rest on the flat
    part, a 26 x 16 cm one can: the thesis's outcome of 4.1.3 sets the width), with Gaussian
    bumps of bump_amplitude [m] drawn from rng and a slight overall doming. The surface 'top'
    ('soft') is the plateau at its mean height.
    """
    ax, ay = size[0] / 2, size[1] / 2
    xs = np.linspace(-ax, ax, 85)
    ys = np.linspace(-ay, ay, 53)
    gx, gy = np.meshgrid(xs, ys)
    seam = 0.015
    shape = _rounded(gx / ax, plateau[0] / size[0]) * _rounded(gy / ay, plateau[1] / size[1])
    dome = 1.0 - 0.04 * ((gx / ax) ** 2 + (gy / ay) ** 2)
    top = seam + (height - seam) * shape * dome
    centres = rng.uniform([-ax * 0.8, -ay * 0.8], [ax * 0.8, ay * 0.8], size=(bumps, 2))
    widths = rng.uniform(0.025, 0.05, size=bumps)
    signs = rng.choice([-1.0, 1.0], size=bumps)
    for (bx, by), w, s in zip(centres, widths, signs):
        top += s * bump_amplitude * np.exp(-((gx - bx) ** 2 + (gy - by) ** 2) / (2 * w ** 2)) \
            * shape
    vertices, triangles = heightfield_mesh(xs, ys, top)
    part = Part('bag', 'pet_food_bag', vertices, triangles)
    inside = (np.abs(gx) <= plateau[0] / 2) & (np.abs(gy) <= plateau[1] / 2)
    surface = LocalSurface('top', float(top[inside].mean()), rectangle(*plateau), 'soft')
    return ObjectDesign('pet_food_bag', (part,), (surface,))


def ball(radius: float = 0.065) -> ObjectDesign:
    """Return a ball resting on its lowest point; no flat top."""
    vertices, triangles = ellipsoid_mesh((radius, radius, radius), 16, 32)
    center = [0.0, 0.0, radius]
    part = Part('ball', 'ball', vertices + center, triangles,
                {'type': 'ellipsoid', 'center': center, 'semi_axes': [radius] * 3})
    return ObjectDesign('ball', (part,))


def toy_car(length: float = 0.15) -> ObjectDesign:
    """Return a toy car of 15 x 7 x 7 cm: ellipsoid body and cabin on tyres; no flat top."""
    scale = length / 0.15
    wheel_r, wheel_w = 0.015 * scale, 0.012 * scale
    parts = []
    for name, semi, center in (('body', (0.075, 0.032, 0.022), (0.0, 0.0, 0.033)),
                               ('cabin', (0.040, 0.027, 0.022), (-0.008, 0.0, 0.047))):
        semi = tuple(s * scale for s in semi)
        center = [c * scale for c in center]
        v, t = ellipsoid_mesh(semi, 12, 28)
        parts.append(Part(name, 'car_body', v + center, t,
                          {'type': 'ellipsoid', 'center': center, 'semi_axes': list(semi)}))
    v, t = cylinder_mesh(wheel_r, wheel_w, 'y', 18)
    for index, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        center = [sx * 0.048 * scale, sy * (0.032 * scale - wheel_w / 2), wheel_r]
        parts.append(Part(f'tyre_{index}', 'tyre', v + center, t,
                          {'type': 'cylinder', 'center': center, 'radius': wheel_r,
                           'length': wheel_w, 'axis': 'y'}))
    return ObjectDesign('toy_car', tuple(parts))


def container_parts(container: Container) -> tuple:
    """Return the container's floor and four walls as Parts in the world frame."""
    centers, sizes = container.boxes()
    names = ('floor', 'wall_x_neg', 'wall_x_pos', 'wall_y_neg', 'wall_y_pos')
    parts = []
    for name, center, size in zip(names, centers, sizes):
        base = (center[0], center[1], center[2] - size[2] / 2)
        parts.append(_box_part(name, 'container', size, base))
    return tuple(parts)
