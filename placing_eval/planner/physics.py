# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Physics check of planned placements: drop the object in MuJoCo onto the ground-truth scene.

    python -m placing_eval.planner.physics [--seeds 3] [--proposed]

For every chapter-4 experiment (placing_eval.planner.experiments) the planner plans on the
PERCEIVED scene; every returned placement (best and candidates) is then checked against the
scene's GROUND TRUTH, never the perceived one:

1. penetration: the object as a box of its catalog size at the planned pose, mj_forward, the
   deepest contact with the scene (MuJoCo's signed distance); deeper than penetration_tolerance
   counts as penetrating;
2. drop: released lift above the planned pose, simulated for duration; stable when it moved
   less than max_displacement and tilted less than max_tilt.

The scene in MuJoCo: one static geom per solid part of every ground-truth object (the container,
the boxes, the goods), in the world body (static parts never collide with each other). Exact
primitives where the truth has them (box, cylinder, ellipsoid; the toolbox's frustum as its
8-vertex convex mesh); a triangle mesh that is a height field over a grid (the pet-food bag) as
convex prisms of tile_cells x tile_cells grid cells (MuJoCo's own hfield keeps at most 50
contacts per geom pair, which leaves a box covering thousands of cells resting on one edge);
any other mesh (lathe-turned cans and bottles) as a mesh geom, which MuJoCo collides as its
convex hull (noted with the share of the hull the mesh fills: the cans' hull closes the 4 mm
recess of the lid at the rim's height, which is where a flat face rests anyway). A wrapping
film (a part without volume, rendered as a box over its pack) lies on what it wraps: it is the
film's top face where the pack holds it up, a 1 mm slab under that face over the convex hull of
the pack's parts that reach within film_gap of it (the can rims under the cans' film, 1 mm
below it); its sides and its corners beyond those parts carry nothing. The soft pet-food bag
is modelled as its static ground-truth mesh: rigid, it does not give under the object.

The placed object is a free body: a box of the catalog object's size and mass, friction
`friction`, with MuJoCo's multi-point convex collision (multiccd) so that a face resting on one
convex mesh gets several contacts. The drop runs its convex pairs through libccd, MuJoCo's
native CCD switched off: with native CCD a box resting on the toolbox's frustum with one corner
past its edge got two contacts, both at one end, rocked on them and crept 6-9 mm away in 2 s,
where libccd gives the corners of the contact polygon and the box stays put. The penetration
is measured with native CCD (mj_geomDistance without it reports half of a box-box depth).

Beside each pair: the least overhang that any pose of its object has on the truth
(placing_eval.planner.overhang_bound, read from its cache; None when the truth or this model
changed since it was computed). solvable_within_overhang and solved_within_overhang count the
runs of the solvable pairs whose truth has a pose within the planner's support radius, and
those solved (None while a bound is unknown).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import json
import math
import time
import warnings

import mujoco
import numpy as np
from placing_common.cell import DEFAULT_CELL_FILE, load_cell
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner import bound_cache, experiments as ex
from placing_planner.errors import ConfigError, InputError
from placing_planner.object_model import top_grasp
from placing_planner.planner import DEFAULT_PLANNER_FILE, load_planner_config, PlacementPlanner
from placing_planner.validation import check_int, check_number
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.transform import Rotation

__all__ = ['PhysicsConfig', 'StaticShape', 'DropResult', 'DropTester', 'SupportMeasure',
           'truth_shapes', 'part_shapes', 'film_shape', 'build_mjcf', 'main', 'evaluate']

_KINDS = ('box', 'cylinder', 'ellipsoid', 'mesh')
# Grid spacing may deviate this much from uniform in a height field [m].
_GRID_TOLERANCE = 1e-7


@dataclass(frozen=True)
class PhysicsConfig:
    """
    Drop-test settings.

    lift: the object is released this far above its planned pose [m]; duration: simulated
    time after the release [s]; timestep: MuJoCo's step [s]; max_displacement: the box's centre
    may move at most this much [m]; max_tilt: its up axis may turn at most this much [rad];
    penetration_tolerance: a contact deeper than this at the planned pose is a penetration [m];
    friction: sliding friction of every contact [1] (cardboard and film on cardboard: 0.5);
    convex_share: a mesh filling at least this share of its convex hull is called convex [1];
    support_gap: the truth supports the bottom face where its surface lies at most this far
    below it (a deeper gap under an edge lets the edge hang free) [m]; overhang_step: raster
    step of that measurement [m];
    tile_cells: a height field is split into convex prisms of this many grid cells a side [1]
    (2: 1 x 1 cm on the pet-food bag's 5 mm grid; the hulls then rise at most 0.14 mm above it);
    film_gap: a film lies on the parts of its object whose top reaches within this of the
    film's top [m] (0: films are left out).
    """

    lift: float = 0.002
    duration: float = 2.0
    timestep: float = 0.002
    max_displacement: float = 0.01
    max_tilt: float = math.radians(5.0)
    penetration_tolerance: float = 0.001
    friction: float = 0.5
    convex_share: float = 0.99
    support_gap: float = 0.01
    overhang_step: float = 0.003
    tile_cells: int = 2
    film_gap: float = 0.002

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        for name, low, high in (('lift', 0.0, 0.1), ('duration', 0.0, 60.0),
                                ('max_displacement', 0.0, 1.0), ('max_tilt', 0.0, math.pi),
                                ('penetration_tolerance', 0.0, 0.1), ('friction', 0.0, 10.0),
                                ('convex_share', 0.0, 1.0), ('film_gap', 0.0, 0.05)):
            object.__setattr__(self, name, check_number(name, getattr(self, name), low, high))
        object.__setattr__(self, 'timestep', check_number('timestep', self.timestep, 0.0, 0.05,
                                                          low_open=True))
        object.__setattr__(self, 'tile_cells', check_int('tile_cells', self.tile_cells, 1, 1000))


@dataclass(frozen=True, eq=False)
class StaticShape:
    """
    One static collision piece of the scene, in the world frame.

    name: '<object>/<part>' ('#<row>.<column>' for a height field's tile); kind: one of box,
    cylinder, ellipsoid, mesh; position: (3,) [m] and rotation: (3, 3) of the geom frame; size:
    MuJoCo's geom size (box: half edges; cylinder: radius, half length along its z; ellipsoid:
    semi-axes) [m]; vertices: (V, 3) mesh vertices in the geom frame [m] (collided as their
    convex hull); exact: the piece is the truth's geometry (False: a convex hull fills the
    mesh's concavities);
    note: how it was built.
    """

    name: str
    kind: str
    position: np.ndarray
    rotation: np.ndarray
    size: np.ndarray = field(default_factory=lambda: np.zeros(3))
    vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    exact: bool = True
    note: str = ''

    def __post_init__(self) -> None:
        """Validate the kind."""
        if self.kind not in _KINDS:
            raise InputError(f'shape {self.name}: kind must be one of {_KINDS}')


@dataclass(frozen=True, eq=False)
class DropResult:
    """
    What happened to one placement.

    penetration: deepest contact at the planned pose [m] (0 when none); penetrating: deeper
    than the tolerance; touching: the static geom of that contact ('' when none);
    displacement: centre moved from the release pose to the end [m]; tilt: angle between the
    up axes at release and at the end [rad]; rotation: whole rotation angle [rad];
    stable: displacement and tilt within their limits; supports: static geoms in contact at the
    end; final: (4, 4) world_T_object at the end; reason: '' or what failed.
    """

    penetration: float
    penetrating: bool
    touching: str
    displacement: float
    tilt: float
    rotation: float
    stable: bool
    supports: tuple
    final: np.ndarray
    reason: str

    @property
    def ok(self) -> bool:
        """Stable and not penetrating."""
        return self.stable and not self.penetrating


@dataclass(frozen=True)
class SupportMeasure:
    """
    The truth's support of a placement's bottom face.

    edge_overhangs: per bottom-face edge, how far it reaches past the nearest supported spot
    [m] (inf: nothing supported); com_support: the centre of mass's distance inside the hull of
    the supported spots under the face [m] (negative: outside, -inf: no hull).
    """

    edge_overhangs: tuple
    com_support: float

    @property
    def max_overhang(self) -> float:
        """Return the largest edge overhang [m]."""
        return max(self.edge_overhangs) if self.edge_overhangs else 0.0


def _inside_polygon(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Return (M,) bool: points (M, 2) inside the convex polygon (K, 2), any winding."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    relative = points[:, None, :] - polygon[None, :, :]
    cross = edges[None, :, 0] * relative[..., 1] - edges[None, :, 1] * relative[..., 0]
    return np.all(cross >= -1e-12, axis=1) | np.all(cross <= 1e-12, axis=1)


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return a (3, 3) rotation taking the unit vector a to the unit vector b."""
    axis = np.cross(a, b)
    sine, cosine = np.linalg.norm(axis), float(np.dot(a, b))
    if sine < 1e-12:
        return np.eye(3) if cosine > 0 else Rotation.from_rotvec([math.pi, 0, 0]).as_matrix()
    return Rotation.from_rotvec(axis / sine * math.atan2(sine, cosine)).as_matrix()


def _mesh_volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    return float(abs(np.einsum('ij,ij->i', a, np.cross(b, c)).sum()) / 6.0)


def _height_field(vertices: np.ndarray):
    """
    Return (xs, ys, top (Ny, Nx), bottom) when vertices are a closed solid over a grid.

    That is: every vertex sits on a node of a uniform xs x ys grid, each node has one vertex
    on a common flat bottom and one above it. Else None.
    """
    xs = np.unique(np.round(vertices[:, 0], 9))
    ys = np.unique(np.round(vertices[:, 1], 9))
    if len(xs) < 2 or len(ys) < 2 or len(vertices) != 2 * len(xs) * len(ys):
        return None
    if np.ptp(np.diff(xs)) > _GRID_TOLERANCE or np.ptp(np.diff(ys)) > _GRID_TOLERANCE:
        return None
    bottom = float(vertices[:, 2].min())
    low = np.abs(vertices[:, 2] - bottom) < 1e-9
    if np.count_nonzero(low) != len(vertices) // 2:
        return None
    col = np.searchsorted(xs, np.round(vertices[:, 0], 9))
    row = np.searchsorted(ys, np.round(vertices[:, 1], 9))
    top = np.full((len(ys), len(xs)), np.nan)
    top[row[~low], col[~low]] = vertices[~low, 2]
    below = np.zeros_like(top, dtype=bool)
    below[row[low], col[low]] = True
    if np.isnan(top).any() or not below.all() or np.any(top <= bottom):
        return None
    return xs, ys, top, bottom


def part_shapes(name: str, part, world_T_object: np.ndarray,
                config: PhysicsConfig = PhysicsConfig()) -> tuple:
    """Return the StaticShapes of one simulator Part of an object at world_T_object (4, 4)."""
    rotation, origin = world_T_object[:3, :3], world_T_object[:3, 3]
    primitive = dict(part.primitive)
    kind = primitive.get('type', 'mesh')
    if kind == 'box':
        centre = rotation @ np.asarray(primitive['center'], float) + origin
        return (StaticShape(name, 'box', centre, rotation,
                            np.asarray(primitive['size'], float) / 2, note='exact box'),)
    if kind == 'cylinder':
        axis = {'x': [1.0, 0, 0], 'y': [0, 1.0, 0], 'z': [0, 0, 1.0]}[primitive['axis']]
        centre = rotation @ np.asarray(primitive['center'], float) + origin
        local = _rotation_between(np.array([0, 0, 1.0]), np.array(axis))
        return (StaticShape(name, 'cylinder', centre, rotation @ local,
                            np.array([primitive['radius'], primitive['length'] / 2, 0.0]),
                            note='exact cylinder'),)
    if kind == 'ellipsoid':
        centre = rotation @ np.asarray(primitive['center'], float) + origin
        return (StaticShape(name, 'ellipsoid', centre, rotation,
                            np.asarray(primitive['semi_axes'], float), note='exact ellipsoid'),)
    if kind == 'frustum':
        base = np.asarray(primitive['center'], float)
        (bx, by), (tx, ty), h = (np.asarray(primitive['bottom'], float) / 2,
                                 np.asarray(primitive['top'], float) / 2, primitive['height'])
        local = np.array([[-bx, -by, 0], [bx, -by, 0], [bx, by, 0], [-bx, by, 0],
                          [-tx, -ty, h], [tx, -ty, h], [tx, ty, h], [-tx, ty, h]]) + base
        return (StaticShape(name, 'mesh', origin, rotation, vertices=local,
                            note='exact frustum (convex mesh)'),)
    vertices = np.asarray(part.vertices, float)
    grid = _height_field(vertices)
    if grid is not None:
        return _tiles(name, grid, rotation, origin, config)
    try:
        hull = ConvexHull(vertices)
    except QhullError as err:
        raise InputError(f'part {name}: no volume ({err})') from err
    share = _mesh_volume(vertices, np.asarray(part.triangles)) / hull.volume
    exact = share >= config.convex_share
    note = ('convex mesh' if exact else
            f'convex hull of a non-convex mesh (the mesh fills {share:.1%} of it)')
    return (StaticShape(name, 'mesh', origin, rotation, vertices=vertices, exact=exact,
                        note=note),)


def _hull_top(hull: ConvexHull, xy: np.ndarray) -> np.ndarray:
    """Return (N,) the hull's upper surface z over the points xy (N, 2) inside its shadow."""
    up = hull.equations[hull.equations[:, 2] > 1e-12]
    # n . p + d = 0 on a facet: z = -(n_x x + n_y y + d) / n_z; the top is the lowest of them.
    values = -(xy @ up[:, :2].T + up[:, 3]) / up[:, 2]
    return values.min(axis=1)


def _tiles(name: str, grid, rotation: np.ndarray, origin: np.ndarray,
           config: PhysicsConfig) -> tuple:
    """
    Split a height field into convex prisms of tile_cells x tile_cells grid cells.

    Each prism is the convex hull of its tile's surface nodes and their feet on the bottom;
    the note gives how far the hulls rise above the surface's nodes at most.
    """
    xs, ys, top, bottom = grid
    step = config.tile_cells
    shapes, worst = [], 0.0
    for j in range(0, len(ys) - 1, step):
        for i in range(0, len(xs) - 1, step):
            rows, cols = slice(j, min(j + step, len(ys) - 1) + 1), slice(
                i, min(i + step, len(xs) - 1) + 1)
            gx, gy = np.meshgrid(xs[cols], ys[rows])
            surface = np.stack([gx.ravel(), gy.ravel(), top[rows, cols].ravel()], axis=1)
            feet = surface.copy()
            feet[:, 2] = bottom
            local = np.vstack([surface, feet])
            hull = ConvexHull(local)
            # Nodes on the tile's border lie on the hull; inner nodes may lie below it.
            worst = max(worst, float(np.max(_hull_top(hull, surface[:, :2]) - surface[:, 2])))
            shapes.append((f'{name}#{j // step}.{i // step}', local))
    note = (f'height field as {len(shapes)} convex prisms of {step} x {step} cells '
            f'(hull at most {worst * 1000:.2f} mm above the surface)')
    return tuple(StaticShape(tile, 'mesh', origin, rotation, vertices=local,
                             exact=worst <= 1e-4, note=note) for tile, local in shapes)


def truth_shapes(objects, config: PhysicsConfig = PhysicsConfig()) -> tuple:
    """
    Return the StaticShapes of objects (placing_eval.sim SceneObjects).

    Every solid part, and each film where its pack holds it up (film_shape).
    """
    shapes = []
    for obj in objects:
        matrix = obj.pose.matrix()
        for part in obj.parts:
            if part.solid:
                shapes.extend(part_shapes(f'{obj.name}/{part.name}', part, matrix, config))
            elif config.film_gap > 0:
                film = film_shape(f'{obj.name}/{part.name}', part, obj.parts, matrix, config)
                if film is not None:
                    shapes.append(film)
    return tuple(shapes)


def film_shape(name: str, film, parts, world_T_object: np.ndarray,
               config: PhysicsConfig = PhysicsConfig()) -> StaticShape | None:
    """
    Return the part of a film (a Part without volume) that carries a load, or None.

    The film's top face z_top (its highest vertices, object frame) carries where the solid
    parts of its object reach within film_gap below it: a 1 mm slab from z_top down over the
    convex hull (xy) of their vertices that high. None when no part reaches it.
    """
    top = float(np.asarray(film.vertices, dtype=np.float64)[:, 2].max())
    high = [np.asarray(p.vertices, dtype=np.float64) for p in parts if p.solid]
    high = np.vstack([v[v[:, 2] >= top - config.film_gap] for v in high]) if high else \
        np.zeros((0, 3))
    if len(high) < 3:
        return None
    try:
        outline = high[ConvexHull(high[:, :2]).vertices, :2]
    except QhullError:
        return None
    slab = np.vstack([np.column_stack([outline, np.full(len(outline), z)])
                      for z in (top, top - 0.001)])
    return StaticShape(name, 'mesh', world_T_object[:3, 3], world_T_object[:3, :3],
                       vertices=slab, note='film on its pack (1 mm slab over the parts under it)')


def _numbers(values) -> str:
    return ' '.join(f'{float(v):.9g}' for v in np.asarray(values).ravel())


def _quat(rotation: np.ndarray) -> str:
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return _numbers([w, x, y, z])


def build_mjcf(shapes, size, mass: float, config: PhysicsConfig = PhysicsConfig()) -> str:
    """Return the MJCF of the static shapes and a free box 'object' of size (3,) [m], mass [kg]."""
    size = np.asarray(size, dtype=np.float64)
    if size.shape != (3,) or np.any(size <= 0) or not mass > 0:
        raise InputError(f'the object needs three positive edges and a positive mass, got '
                         f'{size.tolist()}, {mass}')
    assets, geoms = [], []
    for index, shape in enumerate(shapes):
        attributes = f'name="s{index}" pos="{_numbers(shape.position)}" ' \
                     f'quat="{_quat(shape.rotation)}"'
        if shape.kind == 'mesh':
            assets.append(f'<mesh name="m{index}" vertex="{_numbers(shape.vertices)}"/>')
            geoms.append(f'<geom {attributes} type="mesh" mesh="m{index}"/>')
        else:
            geoms.append(f'<geom {attributes} type="{shape.kind}" size="{_numbers(shape.size)}"/>')
    half = _numbers(size / 2)
    return '\n'.join([
        '<mujoco model="placing_drop">',
        f'  <option timestep="{config.timestep:.9g}" integrator="implicitfast">',
        '    <flag multiccd="enable"/>',
        '  </option>',
        f'  <default><geom friction="{config.friction:.9g} 0.005 0.0001" condim="3"/></default>',
        '  <asset>', *[f'    {a}' for a in assets], '  </asset>',
        '  <worldbody>', *[f'    {g}' for g in geoms],
        '    <body name="object"><freejoint name="object"/>',
        f'      <geom name="object" type="box" size="{half}" mass="{float(mass):.9g}"/>',
        '    </body>',
        '  </worldbody>',
        '</mujoco>'])


def _tilt(a: np.ndarray, b: np.ndarray) -> float:
    return float(math.acos(float(np.clip(np.dot(a[:3, 2], b[:3, 2]), -1.0, 1.0))))


class DropTester:
    """
    A MuJoCo model of one scene and one object, built once; checks placements one by one.

    shapes: StaticShapes (truth_shapes); size: (3,) box edges [m]; mass [kg].
    """

    def __init__(self, shapes, size, mass: float,
                 config: PhysicsConfig = PhysicsConfig()) -> None:
        """Initialise; see the class docstring."""
        self._mj = mujoco
        self.config = config
        self.shapes = tuple(shapes)
        self.xml = build_mjcf(self.shapes, size, mass, config)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as err:
            raise ConfigError(f'MuJoCo refused the scene: {err}') from err
        self.data = mujoco.MjData(self.model)
        self.geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, 'object')
        self.body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, 'object')
        joint = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, 'object')
        self.qpos = int(self.model.jnt_qposadr[joint])
        self.steps = max(1, int(round(config.duration / config.timestep)))

    def _set(self, world_T_object: np.ndarray) -> None:
        mujoco = self._mj
        mujoco.mj_resetData(self.model, self.data)
        x, y, z, w = Rotation.from_matrix(world_T_object[:3, :3]).as_quat()
        self.data.qpos[self.qpos:self.qpos + 7] = [*world_T_object[:3, 3], w, x, y, z]
        mujoco.mj_forward(self.model, self.data)

    def _touching(self) -> tuple:
        """Return the names of the static shapes in contact with the object."""
        names = set()
        for contact in self.data.contact[:self.data.ncon]:
            if self.geom in (contact.geom1, contact.geom2):
                other = contact.geom2 if contact.geom1 == self.geom else contact.geom1
                names.add(self._shape_name(int(other)))
        return tuple(sorted(names))

    def penetration(self, world_T_object: np.ndarray) -> tuple[float, str]:
        """
        Return (depth [m] >= 0, touched shape) of the deepest overlap at the pose (4, 4).

        The pairs in contact after mj_forward are measured again with mj_geomDistance (its
        signed distance is the penetration depth; MuJoCo's box-box contacts report half of it).
        """
        self._set(np.asarray(world_T_object, dtype=np.float64))
        others = set()
        for contact in self.data.contact[:self.data.ncon]:
            if self.geom in (contact.geom1, contact.geom2):
                others.add(int(contact.geom2 if contact.geom1 == self.geom else contact.geom1))
        deepest, name, between = 0.0, '', np.zeros(6)
        for other in sorted(others):
            distance = self._mj.mj_geomDistance(self.model, self.data, self.geom, other, 0.1,
                                                between)
            if -distance > deepest:
                deepest, name = -distance, self._shape_name(other)
        return deepest, name

    def _shape_name(self, geom: int) -> str:
        name = self._mj.mj_id2name(self.model, self._mj.mjtObj.mjOBJ_GEOM, geom) or ''
        return self.shapes[int(name[1:])].name if name.startswith('s') else name

    def support_of(self, world_T_object: np.ndarray, size) -> SupportMeasure:
        """
        Measure how the truth supports the bottom face of the box (size (3,) [m]) at the pose.

        Rays cast straight down every overhang_step over the footprint and a 3 cm margin find
        where the truth's surface lies at most support_gap below the highest truth point under
        the face (where the face comes to rest). The overhang of an
        edge is the largest distance from a point on it (every overhang_step) to the nearest
        supported spot; the centre of mass's support is its signed distance to the boundary of
        the convex hull of the supported spots under the face (+ inside).
        """
        config = self.config
        pose = np.asarray(world_T_object, dtype=np.float64)
        half = np.asarray(size, dtype=np.float64) / 2
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
        world = corners @ pose[:3, :3].T + pose[:3, 3]
        face = world[np.argsort(world[:, 2])[:4]]
        bottom = float(face[:, 2].mean())
        centre = face[:, :2].mean(axis=0)
        angles = np.arctan2(face[:, 1] - centre[1], face[:, 0] - centre[0])
        face = face[np.argsort(angles)]
        self._set(pose)
        step = config.overhang_step
        low, high = face[:, :2].min(axis=0) - 0.03, face[:, :2].max(axis=0) + 0.03
        xs = np.arange(low[0], high[0] + 1e-9, step)
        ys = np.arange(low[1], high[1] + 1e-9, step)
        nodes = np.array([(x, y) for x in xs for y in ys])
        tops = self._tops(nodes, bottom + 0.03)
        # The face comes to rest on the highest truth point under it (anything higher than
        # 5 mm above the planned face is an obstacle, which the penetration test reports).
        under = _inside_polygon(face[:, :2], nodes) & (tops <= bottom + 0.005)
        rest = float(tops[under].max()) if np.any(under) else bottom
        supported = nodes[(tops >= rest - config.support_gap) & (tops <= rest + 0.005)]
        edges = []
        for a, b in zip(face, np.roll(face, -1, axis=0)):
            count = max(1, int(np.ceil(np.linalg.norm(b[:2] - a[:2]) / step)))
            t = np.linspace(0.0, 1.0, count + 1)[:, None]
            points = a[:2] + t * (b[:2] - a[:2])
            if not len(supported):
                edges.append(math.inf)
                continue
            gaps = np.linalg.norm(points[:, None, :] - supported[None, :, :], axis=2).min(axis=1)
            edges.append(float(max(0.0, gaps.max() - step / 2)))
        com = pose[:3, 3]
        inside = supported[_inside_polygon(face[:, :2], supported)] if len(supported) else \
            supported
        com_distance = -math.inf
        if len(inside) >= 3:
            try:
                hull = ConvexHull(inside)
                com_distance = float(np.min(-(hull.equations[:, :2] @ com[:2]
                                              + hull.equations[:, 2])))
            except QhullError:
                pass
        return SupportMeasure(tuple(edges), com_distance)

    def surface_tops(self, nodes: np.ndarray, start: float) -> np.ndarray:
        """
        Return (N,) the height of the scene's highest surface under each (N, 2) xy node [m].

        Straight-down rays from the height start [m]; -inf where a ray meets nothing. The
        object is moved out of the way first.
        """
        away = np.eye(4)
        away[2, 3] = -1000.0
        self._set(away)
        return self._tops(np.asarray(nodes, dtype=np.float64).reshape(-1, 2), float(start))

    def _tops(self, nodes: np.ndarray, start: float) -> np.ndarray:
        """Return the tops under nodes (N, 2) seen from start [m] (the object where it is)."""
        mujoco = self._mj
        direction = np.array([0.0, 0.0, -1.0])
        geom = np.zeros(1, dtype=np.int32)
        tops = np.full(len(nodes), -np.inf)
        for index, (x, y) in enumerate(nodes):
            distance = mujoco.mj_ray(self.model, self.data, np.array([x, y, start]),
                                     direction, None, 1, self.body, geom)
            if distance >= 0:
                tops[index] = start - distance
        return tops

    def drop(self, world_T_object: np.ndarray) -> DropResult:
        """Check a planned pose world_T_object (4, 4) of the object (box centre)."""
        config = self.config
        planned = np.asarray(world_T_object, dtype=np.float64)
        if planned.shape != (4, 4) or not np.all(np.isfinite(planned)):
            raise InputError('world_T_object must be a finite (4, 4) transform')
        depth, touching = self.penetration(planned)
        penetrating = depth > config.penetration_tolerance
        released = planned.copy()
        released[2, 3] += config.lift
        native = int(self._mj.mjtDisableBit.mjDSBL_NATIVECCD)
        self.model.opt.disableflags |= native
        try:
            self._set(released)
            self._mj.mj_step(self.model, self.data, nstep=self.steps)
        finally:
            self.model.opt.disableflags &= ~native
        final = np.eye(4)
        final[:3, :3] = self.data.xmat[self.body].reshape(3, 3)
        final[:3, 3] = self.data.xpos[self.body]
        displacement = float(np.linalg.norm(final[:3, 3] - released[:3, 3]))
        tilt = _tilt(released, final)
        rotation = float(Rotation.from_matrix(released[:3, :3].T @ final[:3, :3]).magnitude())
        stable = bool(np.isfinite(displacement) and displacement < config.max_displacement
                      and tilt < config.max_tilt)
        supports = self._touching()
        reasons = []
        if penetrating:
            reasons.append(f'penetrates {touching} by {depth * 1000:.1f} mm at the planned pose')
        if not stable:
            reasons.append(f'moved {displacement * 1000:.1f} mm, tilted '
                           f'{math.degrees(tilt):.1f} deg in {config.duration:.1f} s')
        return DropResult(depth, penetrating, touching, displacement, tilt, rotation, stable,
                          supports, final, '; '.join(reasons))


# -- the chapter-4 evaluation ---------------------------------------------------------------


def _status_found(result) -> bool:

    return result.status is PlaceStatus.SUCCESS


def evaluate(entries, seeds: int = 3, budget: float = 1.0, candidates: int = 5,
             config: PhysicsConfig = PhysicsConfig(), proposed: bool = False,
             log=print, cell_file=None, planner_file=None) -> dict:
    """
    Plan every experiment on its perceived scene and drop every returned placement.

    cell_file, planner_file: the robot cell (None: the package's default cell).
    Return {'pairs': {name: {...}}, 'placements': [...], 'shape_notes': {scene: {note: n}}}.
    """
    cell = load_cell(cell_file or DEFAULT_CELL_FILE)
    planner_config = load_planner_config(planner_file or DEFAULT_PLANNER_FILE)
    perception = None
    if proposed:
        planner_config = ex.proposed_planner(planner_config)
        perception = ex.proposed_perception()
    planner = PlacementPlanner(planner_config, cell)
    scenes = _SceneCache(cell, perception, config)
    out = {'pairs': {}, 'placements': [], 'shape_notes': scenes.notes,
           'support_radius': planner_config.support.radius}
    for entry in entries:
        scene, truth, shapes = scenes.get(entry)
        model = planner.catalog[entry.object_name]
        began = time.perf_counter()
        tester = DropTester(shapes, model.size, model.mass, config)
        build_time = time.perf_counter() - began
        stacks = ex.stack_footprints(truth) if entry.scene == 'semi_filled' else {}
        request = PlaceRequest(object_name=entry.object_name, grasp=top_grasp(model),
                               time_budget=budget, max_candidates=candidates)
        runs = []
        for seed in range(seeds):
            result = planner.plan(scene, request, np.random.default_rng(seed))
            checks = [_check(entry, seed, rank, result, candidate.pose.matrix(), model, tester,
                             stacks) for rank, candidate in enumerate(result.candidates)]
            out['placements'] += checks
            runs.append({'seed': seed, 'status': result.status.name,
                         'found': _status_found(result), 'reason': result.reason,
                         'checks': checks})
        pair = _pair_figures(entry, runs, build_time)
        pair['overhang_bound'] = _cached_bound(entry, tester, model.size, truth)
        out['pairs'][entry.name] = pair
        _log_pair(entry, pair, [c for r in runs for c in r['checks']], log)
    return out


def _cached_bound(entry, tester: DropTester, size, truth) -> dict | None:
    """Return overhang_bound's stored figures of the pair (its default steps), or None."""
    return bound_cache.read(entry.name, tester.xml, size, ex.min_height(entry, truth),
                            bound_cache.DEFAULT_CELL, bound_cache.DEFAULT_YAW_STEP)


class _SceneCache:
    """The perceived scene, the truth and its physics shapes of each scene, made once."""

    def __init__(self, cell, perception, config: PhysicsConfig) -> None:
        self.cell, self.perception, self.config = cell, perception, config
        self.truths, self.shapes, self.scenes, self.notes = {}, {}, {}, {}

    def get(self, entry) -> tuple:
        """Return (perceived scene, truth, physics shapes) of an experiment."""
        if entry.scene not in self.truths:
            truth = self.truths[entry.scene] = ex.load_truth(entry.scene)
            shapes = self.shapes[entry.scene] = truth_shapes(truth.objects, self.config)
            notes = {}
            for shape in shapes:
                notes[shape.note] = notes.get(shape.note, 0) + 1
            self.notes[entry.scene] = notes
        truth = self.truths[entry.scene]
        key = (entry.scene, ex.min_height(entry, truth))
        if key not in self.scenes:
            self.scenes[key] = ex.experiment_scene(entry, self.perception, self.cell, truth)
        return self.scenes[key], truth, self.shapes[entry.scene]


def _check(entry, seed: int, rank: int, result, pose: np.ndarray, model, tester: DropTester,
           stacks: dict) -> dict:
    """Drop one returned placement on the truth; return its record."""
    began = time.perf_counter()
    drop = tester.drop(pose)
    measure = tester.support_of(pose, model.size)
    footprint = ex.box_footprint(model.size, pose)
    return {
        'pair': entry.name, 'seed': seed, 'rank': rank, 'status': result.status.name,
        'bottom_z': float(pose[2, 3] - model.size[2] / 2),
        'position': [round(float(v), 4) for v in pose[:3, 3]],
        'penetration_mm': round(drop.penetration * 1000, 2),
        'penetrating': drop.penetrating, 'touching': drop.touching,
        'displacement_mm': round(drop.displacement * 1000, 2),
        'overhang_mm': [round(v * 1000, 1) for v in measure.edge_overhangs],
        'max_overhang_mm': round(measure.max_overhang * 1000, 1),
        'com_support_mm': round(measure.com_support * 1000, 1),
        'tilt_deg': round(math.degrees(drop.tilt), 2), 'stable': drop.stable,
        'supports': sorted({s.split('/')[0] for s in drop.supports}),
        'spans_stacks': bool(stacks) and ex.spans_stacks(footprint, stacks),
        'sim_ms': round((time.perf_counter() - began) * 1000, 1),
        'reason': drop.reason}


def _pair_figures(entry, runs: list, build_time: float) -> dict:
    """Return the figures of one experiment's runs."""
    found = [r for r in runs if r['found']]
    best_ok = [r for r in found if r['checks'] and r['checks'][0]['stable']
               and not r['checks'][0]['penetrating']]
    every = [c for r in runs for c in r['checks']]

    def most(key, low=False):
        values = [c[key] for c in every]
        return (min if low else max)(values, default=0.0)

    return {
        'section': entry.section, 'expected': entry.expected, 'in_thesis': entry.in_thesis,
        'runs': len(runs), 'found': len(found), 'best_ok': len(best_ok),
        'placements': len(every), 'stable': sum(c['stable'] for c in every),
        'penetrating': sum(c['penetrating'] for c in every),
        'max_penetration_mm': most('penetration_mm'),
        'max_displacement_mm': most('displacement_mm'), 'max_tilt_deg': most('tilt_deg'),
        'max_overhang_mm': most('max_overhang_mm'),
        'min_com_support_mm': most('com_support_mm', low=True),
        'spans_stacks': sum(c['spans_stacks'] for c in every),
        'bottom_z': sorted({round(c['bottom_z'], 3) for c in every}),
        'best_z': sorted({round(r['checks'][0]['bottom_z'], 3) for r in found if r['checks']}),
        'supports': sorted({s for c in every for s in c['supports']}),
        'statuses': [r['status'] for r in runs],
        'model_build_ms': round(build_time * 1000, 1)}


def _log_pair(entry, pair: dict, every: list, log) -> None:
    log(f'{entry.name:28s} {entry.expected:5s} found {pair["found"]}/{pair["runs"]}  '
        f'placements {pair["placements"]:2d} stable {pair["stable"]:2d} penetrating '
        f'{pair["penetrating"]:2d} (max {pair["max_penetration_mm"]:.1f} mm)  max moved '
        f'{pair["max_displacement_mm"]:.1f} mm tilt {pair["max_tilt_deg"]:.1f} deg  '
        f'overhang {pair["max_overhang_mm"]:.1f} mm  com {pair["min_com_support_mm"]:.1f} '
        f'mm inside  z {pair["bottom_z"]}  on {pair["supports"]}'
        + (f'  least possible overhang {pair["overhang_bound"]["lower_bound_mm"]:.1f} mm'
           if pair.get('overhang_bound') else ''))
    for record in every:
        if record['reason']:
            log(f'    seed {record["seed"]} #{record["rank"]} at {record["position"]}: '
                f'{record["reason"]}')


def summary(out: dict) -> dict:
    """Return the headline figures and the thesis outcome checks of evaluate's output."""
    pairs = out['pairs']
    placements = out['placements']

    def runs_all(name: str, found: bool):
        """All runs of the pair found (found) or none did; None when it was not run."""
        pair = pairs.get(name)
        if pair is None:
            return None
        return pair['found'] == pair['runs'] if found else pair['found'] == 0

    solvable = sum(p['runs'] for p in pairs.values() if p['expected'] == 'found')
    solved = sum(p['best_ok'] for p in pairs.values() if p['expected'] == 'found')
    bounded = [p for p in pairs.values() if p['expected'] == 'found']
    known = all(p.get('overhang_bound') is not None for p in bounded)
    if known:
        # runs of the pairs whose truth has a pose within the overhang target
        radius_mm = out['support_radius'] * 1e3
        bounded = [p for p in bounded if p['overhang_bound']['lower_bound_mm'] <= radius_mm]
    semi = [p for name, p in pairs.items() if name.startswith('semi_filled/')]
    boxes = [p for name, p in pairs.items() if name.startswith('boxes/')]
    return {
        'stable': sum(r['stable'] for r in placements), 'total': len(placements),
        'penetrating': sum(r['penetrating'] for r in placements),
        'max_penetration_mm': max((r['penetration_mm'] for r in placements), default=0.0),
        'max_overhang_mm': max((r['max_overhang_mm'] for r in placements), default=0.0),
        'min_com_support_mm': min((r['com_support_mm'] for r in placements), default=0.0),
        'solved': solved, 'solvable': solvable,
        'solved_fraction': round(solved / solvable, 3) if solvable else 0.0,
        'pairs_solved': sum(p['best_ok'] == p['runs'] for p in pairs.values()
                            if p['expected'] == 'found'),
        'pairs_solvable': sum(p['expected'] == 'found' for p in pairs.values()),
        'solvable_within_overhang': sum(p['runs'] for p in bounded) if known else None,
        'solved_within_overhang': sum(p['best_ok'] for p in bounded) if known else None,
        'pet_food_26x20_none': runs_all('pet_food/box_26x20', False),
        'pet_food_26x16_found': runs_all('pet_food/box_26x16', True),
        'semi_filled_cans_none': runs_all('semi_filled/can_package', False),
        'never_across_stacks': all(p['spans_stacks'] == 0 for p in semi) if semi else None,
        # The lower layer's top is at 0.20 m, the upper one's at 0.35 m.
        'boxes_lowest_layer': all(p['best_z'] and max(p['best_z']) < 0.25 for p in boxes
                                  if p['found']) if boxes else None,
        'outcomes_matching': sum(
            (p['found'] == p['runs']) if p['expected'] == 'found' else p['found'] == 0
            for p in pairs.values()),
        'pairs': len(pairs),
    }


def main(argv=None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seeds', type=int, default=3, help='planner runs per pair')
    parser.add_argument('--budget', type=float, default=1.0, help='time budget per call [s]')
    parser.add_argument('--candidates', type=int, default=5, help='placements per call')
    ex.add_experiment_arguments(parser)
    args = parser.parse_args(argv)
    warnings.filterwarnings('ignore', category=DeprecationWarning)
    entries = ex.select(args.pairs)
    began = time.perf_counter()
    out = evaluate(entries, args.seeds, args.budget, args.candidates, proposed=args.proposed,
                   cell_file=args.cell_file, planner_file=args.planner_file)
    for scene, notes in out['shape_notes'].items():
        print(f'{scene}: ' + '; '.join(f'{n} x {count}' for n, count in notes.items()))
    headline = summary(out)
    headline['proposed'] = bool(args.proposed)
    headline['seconds'] = round(time.perf_counter() - began, 1)
    keys = ('expected', 'found', 'runs', 'best_ok', 'placements', 'stable', 'penetrating',
            'max_penetration_mm', 'max_displacement_mm', 'max_tilt_deg', 'max_overhang_mm',
            'min_com_support_mm', 'spans_stacks',
            'bottom_z', 'best_z')
    headline['per_pair'] = {name: {k: p[k] for k in keys} for name, p in out['pairs'].items()}
    for name, pair in out['pairs'].items():
        bound = pair['overhang_bound']
        headline['per_pair'][name]['overhang_bound_mm'] = (
            bound['lower_bound_mm'] if bound is not None else None)
    print(json.dumps(headline, sort_keys=True))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
