# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Collision checks with python-fcl: the arm, the grasped object, the scene and the container.

The environment (the scene's obstacle cuboids and the known container's floor and walls, world
frame) sits in one broad-phase manager (fcl.DynamicAABBTreeCollisionManager), built once per
scene. The arm's geometry comes from the URDF's collision elements: the Panda's collision meshes
are convex (every vertex lies on the hull), so each becomes an exact fcl.Convex; URDF boxes
become fcl.Box. Transforms are updated from forward kinematics on every check.
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numba
import numpy as np
import pinocchio as pin
from placing_common.cell import Container
from placing_planner.errors import InputError
from placing_planner.robot import RobotModel
from placing_planner.validation import check_number
from scipy.spatial import ConvexHull

__all__ = ['ObstacleHeightmap', 'CollisionConfig', 'CollisionWorld', 'convex_shape', 'ArmShapes',
           'HullShape', 'load_kernels']


@dataclass(frozen=True)
class CollisionConfig:
    """
    Collision checking options.

    min_obstacle_size: obstacle edges below this are raised to it (fcl needs volume) [m].
    self_collision: check the arm against itself (pairs from RobotModel.self_collision_pairs).
    check_base: check the base link against the environment on every state; it never moves,
        so by default it is checked once per scene (CollisionWorld.base_collides).
    """

    min_obstacle_size: float = 1e-3
    self_collision: bool = True
    check_base: bool = False

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'min_obstacle_size', check_number(
            'min_obstacle_size', self.min_obstacle_size, 0.0, 0.1, low_open=True))


class HullShape(fcl.Convex):
    """
    An fcl.Convex that keeps its vertices (V, 3) [m, the shape's frame].

    FCL bounds a rotated object by its bounding sphere's cube, so that an object held just
    above the goods meets most of the cuboids under it in the broad phase; with the vertices,
    CollisionWorld bounds it by its exact axis-aligned box instead.
    """

    vertices: np.ndarray


def convex_shape(vertices: np.ndarray) -> HullShape:
    """Return the HullShape of the convex hull of vertices (V, 3) [m] in the shape's frame."""
    points = np.asarray(vertices, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 4:
        raise InputError(f'a convex shape needs (V, 3) vertices, V >= 4, got {points.shape}')
    hull = ConvexHull(points)
    used = np.unique(hull.simplices)
    remap = np.full(len(points), -1)
    remap[used] = np.arange(len(used))
    triangles = remap[hull.simplices]
    # Orient every triangle counter-clockwise seen from outside.
    a, b, c = (points[used][triangles[:, k]] for k in range(3))
    outward = np.einsum('ij,ij->i', np.cross(b - a, c - a), hull.equations[:, :3]) < 0
    triangles[outward] = triangles[outward][:, [0, 2, 1]]
    faces = np.hstack([np.full((len(triangles), 1), 3), triangles]).ravel()
    shape = HullShape(points[used], len(triangles), faces)
    shape.vertices = points[used]
    return shape


def _geometry_vertices(geometry_object) -> np.ndarray | None:
    """Return the vertices (V, 3) of a mesh or box geometry in its own frame, else None."""
    geometry = geometry_object.geometry
    if hasattr(geometry, 'vertices'):
        return np.asarray(geometry.vertices(), dtype=np.float64)
    if type(geometry).__name__ == 'Box':
        half = np.asarray(geometry.halfSide, dtype=np.float64)
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return signs * half
    return None


def _primitive(geometry_object):
    """Return (fcl shape, local bounding-sphere centre (3,), radius) of a URDF primitive."""
    geometry = geometry_object.geometry
    kind = type(geometry).__name__
    if kind == 'Sphere':
        return fcl.Sphere(float(geometry.radius)), np.zeros(3), float(geometry.radius)
    if kind == 'Cylinder':
        return (fcl.Cylinder(float(geometry.radius), 2 * float(geometry.halfLength)),
                np.zeros(3), float(np.hypot(geometry.radius, geometry.halfLength)))
    if kind == 'Capsule':
        return (fcl.Capsule(float(geometry.radius), 2 * float(geometry.halfLength)),
                np.zeros(3), float(geometry.radius + geometry.halfLength))
    raise InputError(f'unsupported collision geometry {kind} in {geometry_object.name}')


class ArmShapes:
    """
    fcl geometry of a RobotModel's collision elements, with bounding spheres.

    Meshes become fcl.Convex (exact for the Panda, whose collision meshes are convex), boxes
    fcl.Box. The several boxes of a link named in merge_links become one fcl.Convex of their
    corners (for the Panda fingers: four boxes each, a hull a few mm larger, 6 fewer objects
    per check). Built once per robot and shared by every CollisionWorld of it.

    Items (one per fcl object): geometry (index of the geometry whose placement moves it),
    shapes, centres (I, 3) and radii (I,) of local bounding spheres, reach (I,): radius of a
    bounding sphere about the item's origin, links, and masks gripper,
    hand, moving; pairs (M, 2): item pairs checked for self-collision.
    """

    def __init__(self, robot: RobotModel,
                 merge_links: tuple = ('panda_leftfinger', 'panda_rightfinger')) -> None:
        """Build the shapes of robot's collision geometry."""
        self.robot = robot
        objects = list(robot.geometry.geometryObjects)
        links = robot.geometry_links
        item_of = {}
        geometry, shapes, centres, radii, reach, item_links = [], [], [], [], [], []
        for index, geometry_object in enumerate(objects):
            link = links[index]
            group = [i for i, name in enumerate(links) if name == link]
            if link in merge_links and len(group) > 1:
                if group[0] != index:
                    item_of[index] = item_of[group[0]]
                    continue
                first = objects[index].placement
                vertices = []
                for member in group:
                    relative = first.actInv(objects[member].placement)
                    local = _geometry_vertices(objects[member])
                    if local is None:
                        raise InputError(f'cannot merge {objects[member].name}: not a box/mesh')
                    vertices.append(local @ relative.rotation.T + relative.translation)
                vertices = np.vstack(vertices)
            else:
                vertices = _geometry_vertices(geometry_object)
            item_of[index] = len(shapes)
            geometry.append(index)
            item_links.append(link)
            if vertices is None:
                shape, centre, radius = _primitive(geometry_object)
            elif type(geometry_object.geometry).__name__ == 'Box' and link not in merge_links:
                half = np.asarray(geometry_object.geometry.halfSide, dtype=np.float64)
                shape, centre, radius = fcl.Box(*(2 * half)), np.zeros(3), float(
                    np.linalg.norm(half))
            else:
                shape = convex_shape(vertices)
                *centre, radius = _bounding_sphere(shape)
                centre, radius = np.array(centre), float(radius)
            shapes.append(shape)
            centres.append(centre)
            radii.append(radius)
            reach.append(radius + float(np.linalg.norm(centre)))
        self.geometry = np.array(geometry, dtype=np.int64)
        self.shapes = tuple(shapes)
        self.centres = np.array(centres)
        self.radii = np.array(radii)
        self.reach = np.array(reach)
        self.links = tuple(item_links)
        self.gripper = np.array([name in robot.config.gripper_links for name in item_links])
        self.hand = np.array([name in robot.config.hand_links for name in item_links])
        self.moving = np.array([robot.geometry_joints[g] != 0 for g in geometry])
        pairs = {tuple(sorted((item_of[i], item_of[j]))) for i, j in robot.self_collision_pairs}
        self.pairs = np.array(sorted(p for p in pairs if p[0] != p[1]),
                              dtype=np.int64).reshape(-1, 2)


_BOX_SLACK = 1e-6  # [m] the exact box of a hull is grown by this against rounding


@numba.njit(cache=True, nogil=True)
def _sphere_centres(poses, centres):
    """
    Return (n, 3) the bounding spheres' centres in the base frame [m].

    poses: (n, 7) each item's x, y, z, qx, qy, qz, qw (base frame); centres: (n, 3) its
    sphere's centre in its own frame [m].
    """
    world = np.empty((poses.shape[0], 3))
    for item in range(poses.shape[0]):
        u = poses[item, 3:6]
        w = poses[item, 6]
        v = centres[item]
        # v + 2 w (u x v) + 2 u x (u x v): v rotated by the unit quaternion (u, w)
        cross = np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                          u[0] * v[1] - u[1] * v[0]])
        double = np.array([u[1] * cross[2] - u[2] * cross[1],
                           u[2] * cross[0] - u[0] * cross[2],
                           u[0] * cross[1] - u[1] * cross[0]])
        for axis in range(3):
            world[item, axis] = (poses[item, axis] + v[axis] + 2.0 * w * cross[axis]
                                 + 2.0 * double[axis])
    return world


@numba.njit(cache=True, nogil=True)
def _close_pairs(poses, centres, radii, pairs):
    """
    Return the pairs (M, 2) of items whose bounding spheres overlap.

    poses, centres: see _sphere_centres; radii: (n,) [m]; pairs: (P, 2) int64.
    """
    world = _sphere_centres(poses, centres)
    keep = np.zeros(pairs.shape[0], np.bool_)
    for index in range(pairs.shape[0]):
        i, j = pairs[index, 0], pairs[index, 1]
        gap = 0.0
        for axis in range(3):
            gap += (world[i, axis] - world[j, axis]) ** 2
        keep[index] = gap < (radii[i] + radii[j]) ** 2
    return pairs[keep]


def _bounding_sphere(shape) -> np.ndarray:
    """Return (4,) centre (shape frame) and radius [m] of a sphere about shape (inf: none)."""
    vertices = getattr(shape, 'vertices', None)
    if vertices is None:
        return np.array([0.0, 0.0, 0.0, np.inf])
    centre = (vertices.min(axis=0) + vertices.max(axis=0)) / 2
    return np.array([*centre, np.max(np.linalg.norm(vertices - centre, axis=1))])


@numba.njit(cache=True, nogil=True)
def _links_near(poses, centres, radii, links, base_T_item, sphere):
    """
    Return the items of links (L,) whose bounding spheres meet an object's sphere.

    poses, centres, radii: as in _close_pairs; base_T_item: (4, 4) the object's pose;
    sphere: (4,) its sphere's centre in its own frame and its radius [m] (inf: every link).
    """
    if not np.isfinite(sphere[3]):
        return links
    where = np.empty(3)
    for axis in range(3):
        where[axis] = base_T_item[axis, 3]
        for k in range(3):
            where[axis] += base_T_item[axis, k] * sphere[k]
    world = _sphere_centres(poses, centres)
    keep = np.zeros(links.shape[0], np.bool_)
    for index in range(links.shape[0]):
        item = links[index]
        gap = 0.0
        for axis in range(3):
            gap += (world[item, axis] - where[axis]) ** 2
        keep[index] = gap < (radii[item] + sphere[3]) ** 2
    return links[keep]


@numba.njit(cache=True, nogil=True)
def _cuboids_meeting_box(vertices, world_T, bounds):
    """
    Return the cuboids that the exact axis-aligned box of a hull meets, highest top first.

    vertices: (V, 3) the hull in its own frame [m]; world_T: (4, 4) its pose; bounds: (N, 6)
    the cuboids' low corners and negated high corners (world frame) [m]. Returns (M,) int64.
    """
    reach = np.full(6, -np.inf)
    for v in range(vertices.shape[0]):
        for axis in range(3):
            value = world_T[axis, 3]
            for k in range(3):
                value += world_T[axis, k] * vertices[v, k]
            reach[axis] = max(reach[axis], value + _BOX_SLACK)
            reach[axis + 3] = max(reach[axis + 3], _BOX_SLACK - value)
    near = np.empty(bounds.shape[0], np.int64)
    count = 0
    for index in range(bounds.shape[0]):
        meets = True
        for k in range(6):
            if bounds[index, k] > reach[k]:
                meets = False
                break
        if meets:
            near[count] = index
            count += 1
    near = near[:count]
    # the cuboids reaching highest into the box first: where it collides, most often there
    return near[np.argsort(bounds[near, 5])]


def _callback(first, second, data) -> bool:
    """Narrow phase for one broad-phase candidate pair; stop at the first contact."""
    if not data.done:
        fcl.collide(first, second, data.request, data.result)
        data.done = data.result.is_collision
    return data.done


def _transform(matrix: np.ndarray) -> fcl.Transform:
    return fcl.Transform(matrix[:3, :3], matrix[:3, 3])


class ObstacleHeightmap:
    """
    Conservative raster of the obstacle cuboids' tops, for screening many placements at once.

    A cell of step x step [m] holds the highest top [m] of the cuboids standing on the floor
    (bottom at most floor_z [m]) that cover the WHOLE cell, -inf where none does: an object
    whose footprint contains a point of a cell reaches into such a cuboid whenever its bottom
    lies below the cell's value. centres, sizes: (N, 3) world frame [m].
    """

    def __init__(self, centres: np.ndarray, sizes: np.ndarray, step: float = 0.005,
                 floor_z: float = 0.005) -> None:
        """Initialise; see the class docstring."""
        centres = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
        sizes = np.asarray(sizes, dtype=np.float64).reshape(-1, 3)
        self.step = float(step)
        low = centres - sizes / 2
        high = centres + sizes / 2
        if len(centres):
            self.low = low[:, :2].min(axis=0)
            extent = high[:, :2].max(axis=0) - self.low
        else:
            self.low, extent = np.zeros(2), np.zeros(2)
        self.shape = tuple(int(v) for v in np.ceil(extent / self.step).astype(int) + 1)
        self.top = np.full(self.shape, -np.inf)
        standing = low[:, 2] <= floor_z
        # the whole cells each cuboid covers: rows and columns first .. last - 1
        first = np.ceil((low[standing, :2] - self.low) / self.step - 1e-9).astype(np.int64)
        last = np.floor((high[standing, :2] - self.low) / self.step + 1e-9).astype(np.int64)
        _raise_tops(self.top, first, last, np.ascontiguousarray(high[standing, 2]))

    def highest(self, points_xy: np.ndarray) -> np.ndarray:
        """
        Return (...) the largest cell value under each set of points [m] (-inf: none).

        points_xy: (..., T, 2) world xy [m].
        """
        index = np.floor((np.asarray(points_xy) - self.low) / self.step).astype(np.int64)
        inside = np.all((index >= 0) & (index < np.array(self.shape)), axis=-1)
        ix = np.clip(index[..., 0], 0, self.shape[0] - 1)
        iy = np.clip(index[..., 1], 0, self.shape[1] - 1)
        values = np.where(inside, self.top[ix, iy], -np.inf)
        return values.max(axis=-1)


@numba.njit(cache=True, nogil=True)
def _raise_tops(top, first, last, heights):
    """
    Raise the cells first[k] .. last[k] - 1 (rows, columns) of top (R, C) to heights[k].

    first, last: (N, 2) int64 cell indices (clipped to top); heights: (N,) [m]. A cuboid
    whose range is empty along either axis raises nothing.
    """
    rows, cols = top.shape
    for k in range(first.shape[0]):
        for i in range(max(first[k, 0], 0), min(last[k, 0], rows)):
            for j in range(max(first[k, 1], 0), min(last[k, 1], cols)):
                if heights[k] > top[i, j]:
                    top[i, j] = heights[k]


def load_kernels() -> None:
    """Load the compiled kernels (from numba's cache, else compile them) before a search."""
    _raise_tops(np.zeros((1, 1)), np.zeros((1, 2), dtype=np.int64),
                np.ones((1, 2), dtype=np.int64), np.zeros(1))
    pose = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]] * 2)
    _close_pairs(pose, np.zeros((2, 3)), np.ones(2), np.array([[0, 1]], dtype=np.int64))
    _cuboids_meeting_box(np.zeros((1, 3)), np.eye(4), np.zeros((1, 6)))
    _links_near(pose, np.zeros((2, 3)), np.ones(2), np.array([0, 1], dtype=np.int64),
                np.eye(4), np.array([0.0, 0.0, 0.0, 1.0]))


class CollisionWorld:
    """
    The environment of one scene and the arm, for placement and motion checks.

    obstacle_centers, obstacle_sizes: (N, 3) axis-aligned cuboids in the world frame [m];
    container: the known container (world frame, floor top at z = 0), None for none;
    padding: every obstacle is grown by this on each side [m] (for motion planning).
    Internally everything lives in the robot's base frame, where forward kinematics puts the
    links directly. Counter: checks (collision queries answered).
    """

    def __init__(self, robot: RobotModel, shapes: ArmShapes, obstacle_centers: np.ndarray,
                 obstacle_sizes: np.ndarray, container: Container | None,
                 config: CollisionConfig = CollisionConfig(), padding: float = 0.0) -> None:
        """Initialise; see the class docstring."""
        self.robot = robot
        self.shapes = shapes
        self.config = config
        self.padding = float(padding)
        centres = np.asarray(obstacle_centers, dtype=np.float64).reshape(-1, 3)
        sizes = np.asarray(obstacle_sizes, dtype=np.float64).reshape(-1, 3)
        if container is not None:
            box_centres, box_sizes = container.boxes()
            centres = np.vstack([box_centres, centres])
            sizes = np.vstack([box_sizes, sizes])
        # a container's inner half extents [m] (a table has no walls: None)
        self._inner_half = (np.asarray(container.inner_size, dtype=np.float64) / 2
                            if isinstance(container, Container) else None)
        sizes = np.maximum(sizes, config.min_obstacle_size)
        self.obstacle_centers, self.obstacle_sizes = centres, sizes
        self._padded = {}
        sizes = sizes + 2 * self.padding
        # (N, 6) low corner and negated high corner: a box (high, -low) meets cuboid k where
        # every entry of row k is at most its entry
        self._environment_bounds = np.hstack([centres - sizes / 2, -(centres + sizes / 2)])
        self.base_T_world = np.linalg.inv(robot.world_T_base)
        rotation = self.base_T_world[:3, :3]
        local = centres @ rotation.T + self.base_T_world[:3, 3]
        # The sizes as Python floats (the same values): fcl.Box takes them faster than numpy's.
        self._environment_objects = [
            fcl.CollisionObject(fcl.Box(*size), fcl.Transform(rotation, centre))
            for centre, size in zip(local, sizes.tolist())]
        self._environment = fcl.DynamicAABBTreeCollisionManager()
        if self._environment_objects:
            self._environment.registerObjects(self._environment_objects)
        self._environment.setup()
        self._arm = [fcl.CollisionObject(shape, fcl.Transform()) for shape in shapes.shapes]
        self._geometry = [int(g) for g in shapes.geometry]
        self._check_index = (np.arange(len(self._arm)) if config.check_base
                             else np.flatnonzero(shapes.moving))
        self._arm_manager = fcl.DynamicAABBTreeCollisionManager()
        self._arm_manager.registerObjects([self._arm[i] for i in self._check_index])
        self._arm_manager.setup()
        self._held_links = np.flatnonzero(~shapes.gripper & shapes.moving)
        self._attached = None
        self._attached_shape = None
        self._attached_pose = np.eye(4)
        self._attached_sphere = np.array([0.0, 0.0, 0.0, np.inf])
        self._request = fcl.CollisionRequest()
        self._poses = np.zeros((len(self._arm), 7))
        self._checks = 0
        self._place_arm(robot.preplace)
        self.base_collides = any(self._environment_hit(self._arm[i])
                                 for i in np.flatnonzero(~shapes.moving))

    @property
    def checks(self) -> int:
        """Return the collision queries answered, by this world and its padded copies."""
        return self._checks + sum(other._checks for other in self._padded.values())

    # -- primitives ---------------------------------------------------------------------------

    def _environment_hit(self, item: fcl.CollisionObject) -> bool:
        data = fcl.CollisionData(request=self._request)
        self._environment.collide(item, data, _callback)
        return bool(data.result.is_collision)

    def _hull_hit(self, item: fcl.CollisionObject, shape, world_T_item: np.ndarray) -> bool:
        """
        Return True when item (its transform set) touches the environment.

        shape: item's geometry; a HullShape is bounded by the exact box of its vertices at
        world_T_item (4, 4) and tested against the cuboids that box meets, else the broad phase
        decides which ones.
        """
        vertices = getattr(shape, 'vertices', None)
        if vertices is None:
            return self._environment_hit(item)
        near = _cuboids_meeting_box(vertices, world_T_item, self._environment_bounds)
        result = fcl.CollisionResult()
        for index in near:
            fcl.collide(item, self._environment_objects[index], self._request, result)
            if result.is_collision:
                return True
        return False

    def _pair_hit(self, first, second) -> bool:
        result = fcl.CollisionResult()
        fcl.collide(first, second, self._request, result)
        return bool(result.is_collision)

    def _place_arm(self, q: np.ndarray) -> None:
        """Move every arm geometry to configuration q (base frame)."""
        placements = self.robot.base_placements(q)
        poses = self._poses
        to_xyzquat = pin.SE3ToXYZQUAT
        for index, (item, geometry) in enumerate(zip(self._arm, self._geometry)):
            pose = to_xyzquat(placements[geometry])
            poses[index] = pose
            item.setQuatRotation((pose[6], pose[3], pose[4], pose[5]))
            item.setTranslation(pose[:3])

    def _base_pose(self, world_T: np.ndarray) -> np.ndarray:
        return self.base_T_world @ np.asarray(world_T, dtype=np.float64)

    def heightmap(self, step: float = 0.005) -> ObstacleHeightmap:
        """Return the ObstacleHeightmap of this world's standing cuboids (built once)."""
        key = round(float(step), 9)
        maps = self.__dict__.setdefault('_heightmaps', {})
        if key not in maps:
            maps[key] = ObstacleHeightmap(self.obstacle_centers, self.obstacle_sizes, step)
        return maps[key]

    # -- the grasped object -------------------------------------------------------------------

    def attach(self, shape, tool_T_object: np.ndarray | None) -> None:
        """
        Hold shape (an fcl geometry in the object frame) at tool_T_object (4, 4).

        None for either releases the object.
        """
        if shape is None or tool_T_object is None:
            self._attached = self._attached_shape = None
            return
        self._attached = fcl.CollisionObject(shape, fcl.Transform())
        self._attached_shape = shape
        self._attached_pose = np.asarray(tool_T_object, dtype=np.float64)
        self._attached_sphere = _bounding_sphere(shape)

    def held(self) -> tuple:
        """Return (shape, tool_T_object) of the held object, (None, None) when none."""
        if self._attached is None:
            return None, None
        return self._attached_shape, self._attached_pose

    def padded(self, padding: float) -> CollisionWorld:
        """
        Return this world with every obstacle grown by padding [m] on each side.

        The padded world holds the same object; it is built once per padding.
        """
        if padding <= 0:
            return self
        key = round(float(padding), 9)
        if key not in self._padded:
            self._padded[key] = CollisionWorld(
                self.robot, self.shapes, self.obstacle_centers, self.obstacle_sizes, None,
                self.config, padding)
        other = self._padded[key]
        other.attach(self._attached_shape, self._attached_pose if self._attached else None)
        return other

    def object_collides(self, shape_object: fcl.CollisionObject, world_T_object: np.ndarray,
                        shape=None) -> bool:
        """
        Return True when the object at world_T_object (4, 4) touches the environment.

        shape_object: the object's fcl.CollisionObject (its transform is overwritten); shape:
        its geometry (a HullShape is bounded exactly, see _hull_hit), None for the broad phase.
        """
        self._checks += 1
        world_T_object = np.asarray(world_T_object, dtype=np.float64)
        shape_object.setTransform(_transform(self._base_pose(world_T_object)))
        return self._hull_hit(shape_object, shape, world_T_object)

    def object_inside_walls(self, shape, world_T_object: np.ndarray) -> bool:
        """
        Return False when part of the object at world_T_object (4, 4) is over a container wall.

        shape: its HullShape (vertices in the object frame); the container's inner faces
        bound it in x and y (its walls are known boxes: the placement check's shape leaves its
        lowest slab out, so a wall lower than that slab, a table's rim, is not met otherwise).
        True without a container or without vertices.
        """
        vertices = getattr(shape, 'vertices', None)
        if self._inner_half is None or vertices is None:
            return True
        pose = np.asarray(world_T_object, dtype=np.float64)
        xy = np.asarray(vertices, dtype=np.float64) @ pose[:2, :3].T + pose[:2, 3]
        return bool(np.all(np.abs(xy) <= self._inner_half + 1e-9))

    # -- the arm ------------------------------------------------------------------------------

    def arm_collision(self, q: np.ndarray, attached: bool = True, explain: bool = False
                      ) -> str:
        """
        Return '' when the arm at q (n,) is free, else what it hits.

        Checks the links against the environment (one broad-phase query; explain=True names
        the link), the arm against itself (allowed pairs skipped) and, if attached and an
        object is held, the object against the environment and the non-gripper links.
        """
        self._checks += 1
        self._place_arm(q)
        self._arm_manager.update()
        data = fcl.CollisionData(request=self._request)
        self._environment.collide(self._arm_manager, data, _callback)
        if data.result.is_collision:
            if explain:
                for index in self._check_index:
                    if self._environment_hit(self._arm[index]):
                        return f'{self.shapes.links[index]} hits the scene'
            return 'the arm hits the scene'
        if self.config.self_collision and len(self.shapes.pairs):
            hit = self._self_hit()
            if hit:
                return hit
        if attached and self._attached is not None:
            return self._held_hits(environment=True)
        return ''

    def held_object_hits_arm(self, q: np.ndarray) -> str:
        """Return '' unless the held object at q (n,) touches a non-gripper link of the arm."""
        if self._attached is None:
            return ''
        self._checks += 1
        self._place_arm(q)
        return self._held_hits(environment=False)

    def _held_hits(self, environment: bool) -> str:
        """Check the held object at the arm's current configuration."""
        tool = self.robot.base_tool()
        base_T_object = tool.homogeneous @ self._attached_pose
        self._attached.setTransform(_transform(base_T_object))
        if environment and self._hull_hit(self._attached, self._attached_shape,
                                          self.robot.world_T_base @ base_T_object):
            return 'the held object hits the scene'
        for index in _links_near(self._poses, self.shapes.centres, self.shapes.radii,
                                 self._held_links, base_T_object, self._attached_sphere):
            if self._pair_hit(self._attached, self._arm[index]):
                return f'the held object hits {self.shapes.links[index]}'
        return ''

    def _self_hit(self) -> str:
        """
        Check the self-collision pairs whose bounding spheres overlap.

        Each item's sphere is centred on the middle of its geometry's box.
        """
        shapes = self.shapes
        close = _close_pairs(self._poses, shapes.centres, shapes.radii, shapes.pairs)
        for i, j in close:
            if self._pair_hit(self._arm[i], self._arm[j]):
                return f'{self.shapes.links[i]} hits {self.shapes.links[j]}'
        return ''

    def hand_overlaps(self, shape, tool_T_object: np.ndarray) -> bool:
        """Return True when the object shape at tool_T_object (4, 4) overlaps the palm."""
        self._place_arm(self.robot.preplace)
        base_T_object = self.robot.base_tool().homogeneous @ np.asarray(tool_T_object, float)
        item = fcl.CollisionObject(shape, _transform(base_T_object))
        return any(self._pair_hit(item, self._arm[index])
                   for index in np.flatnonzero(self.shapes.hand))
