# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
One candidate placement: where object, tool and arm end up; which constraints hold.

The hard constraints are reachability (of the placement and of the approach above it, where
the straight descent starts), arm and object collision and support; plus the objective.

Checks are staged: cheap vectorised tests first (the tool's reach sphere, a conservative raster
of the support test, a conservative heightmap of the obstacle cuboids; then, on their survivors,
refined support tests from a lower bound of the release height), which only refuse placements
that the exact checks would refuse too; then the exact support test, then IK and FCL; then the
descent's IK for the few placements that pass everything else.

A placement is sampled as (x, y) of the placement face's centroid, the height of the surface it
rests on, and the object's yaw about world +z. The grasp (tool_T_object) fixes the rest: the
tool points straight down, so the object's orientation is Rz(yaw) @ world_R_object at yaw 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import fcl
import numba
import numpy as np

from placing_common.geometry import Pose
from placing_planner.collision import CollisionWorld, convex_shape
from placing_planner.errors import InputError
from placing_planner.object_model import ObjectModel
from placing_planner.objective import Objective
from placing_planner.robot import IkConfig, RobotModel, tool_down_matrix
from placing_planner.support import edge_points, LevelRaster, SupportChecker, SupportMask
from placing_planner.support_batch import xy_bounds
from placing_planner.validation import check_flag, check_number

__all__ = ['PlacementConfig', 'PlacementProblem', 'Evaluation', 'PlacementEvaluator',
           'LEVEL_STEP']

# Step of the release levels the screening masks and the refined tests are built for [m].
LEVEL_STEP = 0.005


@dataclass(frozen=True)
class PlacementConfig:
    """
    Placement geometry settings.

    release_clearance: the placement face is put this far above the surface [m] (the gripper
    lets go there; keeps sensor noise from pressing the object into its support).
    contact_tolerance: the object's lowest slab of this height is left out of its collision
    check: the obstacle cuboid it stands on reaches up to the noisy surface, and the support
    check owns that contact [m]. A 0.08 rad tilted region (the thesis's limit) rises 1 cm over
    12 cm.
    object_margin: the object must clear obstacles by this at the placement [m] (the motion
    checks keep half of it, so the arm need not touch a wall the placement hugs).
    max_face_tilt: the grasp must hold one of the object's faces this close to level [rad].
    The face is released above the highest support point under it (at most contact_tolerance
    above the region), never below any of them.
    screen: run the cheap vectorised tests before IK and FCL (off: every check is exact).
    check_approach: a placement is feasible only when the straight descent onto it (from the
    approach pose above it) has IK and is collision-free.
    """

    release_clearance: float = 0.002
    contact_tolerance: float = 0.02
    object_margin: float = 0.005
    max_face_tilt: float = 0.035
    screen: bool = True
    check_approach: bool = True

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'release_clearance', check_number(
            'release_clearance', self.release_clearance, 0.0, 0.05))
        object.__setattr__(self, 'contact_tolerance', check_number(
            'contact_tolerance', self.contact_tolerance, 0.0, 0.05))
        object.__setattr__(self, 'object_margin', check_number(
            'object_margin', self.object_margin, 0.0, 0.05))
        object.__setattr__(self, 'max_face_tilt', check_number(
            'max_face_tilt', self.max_face_tilt, 0.0, 0.5))
        object.__setattr__(self, 'screen', check_flag('screen', self.screen))
        object.__setattr__(self, 'check_approach',
                           check_flag('check_approach', self.check_approach))


def _placer(yaw: np.ndarray, faces: np.ndarray):
    """
    Return place(points (M, 2), which (W,)) -> (W, M, 2): face-frame points in the world.

    yaw: (N,) [rad]; faces: (N, K, 3) the placements' faces (batch_geometry): the points
    are turned by each yaw about the face's centroid and moved there.
    """
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    centres = faces[:, :, :2].mean(axis=1)

    def place(points: np.ndarray, which: np.ndarray) -> np.ndarray:
        ca, sa = c[which], s[which]
        return np.stack([ca * points[:, 0] - sa * points[:, 1] + centres[which, 0:1],
                         sa * points[:, 0] + ca * points[:, 1] + centres[which, 1:2]], axis=-1)

    return place


def load_kernels() -> None:
    """Load the compiled kernels (from numba's cache, else compile them) before a search."""
    one, two = np.zeros(1), np.zeros((1, 2))
    _screen_codes(one, one, one, two, np.zeros(2), 0.0, np.eye(4), np.zeros(3), 1.0, two, two,
                  np.ones((1, 1), dtype=bool), np.zeros(2), 1.0, np.zeros((1, 1)), np.zeros(2),
                  1.0, 0.0, np.zeros(1, dtype=np.int64))


@numba.njit(cache=True, nogil=True)
def _screen_codes(x, y, yaw, face, tool_xy, tool_z, base_T_world, reach_centre, reach_sq,
                  tests, inner, mask, mask_low, mask_step, top, top_low, top_step,
                  limit, codes):
    """
    Write the cheap tests' code of each of N placements into codes (N,) (see screen).

    x, y, yaw: (N,) [m, rad]; face: (K, 2) the face's vertices about its centroid at yaw 0
    (world xy) [m]; tool_xy, tool_z: the tool about the centroid at yaw 0 and its height [m];
    tests: (T, 2) the support test points about the centroid (the face's vertices first);
    inner: (I, 2) the points inside the face (none: no heightmap test);
    mask, mask_low, mask_step: a SupportMask's raster; top, top_low, top_step: the
    ObstacleHeightmap's; limit: the highest cuboid top allowed under the inner points [m].
    The arithmetic follows batch_geometry, _placer, SupportMask.may_pass and
    ObstacleHeightmap.highest.
    """
    rows, cols = mask.shape
    top_rows, top_cols = top.shape
    for n in range(x.shape[0]):
        c, s = np.cos(yaw[n]), np.sin(yaw[n])
        tool = np.array([c * tool_xy[0] - s * tool_xy[1] + x[n],
                         s * tool_xy[0] + c * tool_xy[1] + y[n], tool_z])
        gap = 0.0
        for i in range(3):
            value = base_T_world[i, 3]
            for k in range(3):
                value += base_T_world[i, k] * tool[k]
            gap += (value - reach_centre[i]) ** 2
        if gap > reach_sq:
            codes[n] = 1
            continue
        centre_x = 0.0
        centre_y = 0.0
        for k in range(face.shape[0]):
            centre_x += c * face[k, 0] - s * face[k, 1] + x[n]
            centre_y += s * face[k, 0] + c * face[k, 1] + y[n]
        centre_x /= face.shape[0]
        centre_y /= face.shape[0]
        for k in range(tests.shape[0]):
            i = int(np.rint((c * tests[k, 0] - s * tests[k, 1] + centre_x - mask_low[0])
                            / mask_step))
            j = int(np.rint((s * tests[k, 0] + c * tests[k, 1] + centre_y - mask_low[1])
                            / mask_step))
            if 0 <= i < rows and 0 <= j < cols and not mask[i, j]:
                codes[n] = 2
                break
        if codes[n]:
            continue
        for k in range(inner.shape[0]):
            i = int(np.floor((c * inner[k, 0] - s * inner[k, 1] + centre_x - top_low[0])
                             / top_step))
            j = int(np.floor((s * inner[k, 0] + c * inner[k, 1] + centre_y - top_low[1])
                             / top_step))
            if 0 <= i < top_rows and 0 <= j < top_cols and top[i, j] > limit:
                codes[n] = 3
                break


def _boundary_distance(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Return (M,) the distance of points (M, 2) to the boundary of polygon (K, 2) [m]."""
    a = polygon[None, :, :]
    edge = np.roll(polygon, -1, axis=0)[None, :, :] - a
    t = np.clip(np.einsum('mkd,mkd->mk', points[:, None, :] - a, np.broadcast_to(
        edge, (len(points),) + edge.shape[1:])) / np.maximum(
        np.einsum('kd,kd->k', edge[0], edge[0]), 1e-24), 0.0, 1.0)
    nearest = a + t[..., None] * edge
    return np.min(np.linalg.norm(points[:, None, :] - nearest, axis=2), axis=1)


def _rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class PlacementProblem:
    """
    The geometry of one request: the object, how it is held, and the face it rests on.

    Raises InputError when the grasp holds no stable face level (see PlacementConfig).
    """

    def __init__(self, model: ObjectModel, grasp: Pose,
                 config: PlacementConfig = PlacementConfig()) -> None:
        """Initialise; see the class docstring."""
        self.model = model
        self.config = config
        self.tool_T_object = grasp.matrix()
        self.object_T_tool = np.linalg.inv(self.tool_T_object)
        self.rotation0 = tool_down_matrix(np.zeros(3), 0.0)[:3, :3] @ self.tool_T_object[:3, :3]
        face, tilt = model.resting_face(self.rotation0)
        if face is None:
            raise InputError(f'{model.name} has no face its centre of mass projects into')
        if tilt > config.max_face_tilt:
            raise InputError(f'the grasp holds {model.name} tilted by {math.degrees(tilt):.1f} '
                             f'deg; no face rests level (limit '
                             f'{math.degrees(config.max_face_tilt):.1f} deg)')
        self.face = face
        self.tilt = tilt
        face_world0 = face.vertices @ self.rotation0.T
        self._face_centroid0 = np.array([*face_world0[:, :2].mean(axis=0),
                                         face_world0[:, 2].min()])
        # For screening, about the face's centroid at yaw 0 (world xy [m]): the face's vertices
        # (K, 2) and the tool (its xy, and its height over the object frame's origin).
        centroid = self._face_centroid0
        self.face_local0 = face_world0[:, :2] - centroid[:2]
        tool0 = self.rotation0 @ self.object_T_tool[:3, 3]
        self.tool0 = np.array([*(tool0[:2] - centroid[:2]), tool0[2]])
        self.face_centroid0_z = float(centroid[2])
        if float(np.ptp(face_world0[:, 2])) + config.contact_tolerance >= float(
                np.ptp(model.hull @ self.rotation0[:, 2])):
            raise InputError(f'{model.name} is thinner than the contact tolerance')
        margin = config.object_margin
        # Placement check: grown by the margin, the lowest contact_tolerance slab cut off.
        self.check_shape = self._shape(margin, face_world0, cut=True)
        # Motion: half the margin, so that the IK steps of the descent (1e-4 m apart from
        # the checked placement) never touch what the placement check cleared.
        self.descent_shape = self._shape(margin / 2, face_world0, cut=True)
        self.full_shape = self._shape(margin / 2, face_world0, cut=False)
        self.check_object = fcl.CollisionObject(self.check_shape, fcl.Transform())

    def _shape(self, margin: float, face_world0: np.ndarray, cut: bool):
        """
        Return the hull grown by margin [m] (Minkowski sum with a cube, object frame).

        cut: raise every vertex below the face's contact_tolerance slab onto it (measured in
        the world-aligned frame at yaw 0, so independent of the yaw).
        """
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        grown = (self.model.hull[:, None, :] + margin * corners[None]).reshape(-1, 3)
        world0 = grown @ self.rotation0.T
        if cut:
            floor = face_world0[:, 2].min() + self.config.contact_tolerance
            world0[:, 2] = np.maximum(world0[:, 2], floor)
        return convex_shape(world0 @ self.rotation0)

    def object_pose(self, x: float, y: float, surface_z: float, yaw: float) -> np.ndarray:
        """
        Return world_T_object (4, 4) of a placement.

        The face centroid lies over (x, y) [m], the face's lowest vertex release_clearance
        above surface_z [m], the object rotated by yaw about +z [rad].
        """
        rotation = _rot_z(yaw) @ self.rotation0
        out = np.eye(4)
        out[:3, :3] = rotation
        target = np.array([x, y, surface_z + self.config.release_clearance])
        out[:3, 3] = target - _rot_z(yaw) @ self._face_centroid0
        return out

    def batch_geometry(self, x: np.ndarray, y: np.ndarray, surface_z: float,
                       yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the face (N, K, 3) and the tool positions (N, 3) of N placements at surface_z.

        x, y, yaw: (N,) [m, rad]; the same poses as object_pose, vectorised.
        """
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        base = np.stack([x, y], axis=1)
        centroid = self._face_centroid0

        def turn(points: np.ndarray) -> np.ndarray:
            # Rz(yaw) (points - centroid) + (x, y): (N, P, 2).
            local = points[:, :2] - centroid[:2]
            return np.stack([c * local[:, 0] - s * local[:, 1],
                             s * local[:, 0] + c * local[:, 1]], axis=-1) + base[:, None, :]

        face0 = self.face.vertices @ self.rotation0.T
        z = surface_z + self.config.release_clearance - centroid[2]
        faces = np.concatenate([turn(face0), np.broadcast_to(
            face0[:, 2] + z, (len(x), len(face0)))[..., None]], axis=-1)
        tool0 = (self.rotation0 @ self.object_T_tool[:3, 3])[None]
        tools = np.concatenate([turn(tool0)[:, 0], np.full((len(x), 1), tool0[0, 2] + z)],
                               axis=1)
        return faces, tools

    def tool_pose(self, world_T_object: np.ndarray) -> np.ndarray:
        """Return world_T_tool (4, 4) holding the object at world_T_object."""
        return world_T_object @ self.object_T_tool

    def footprint(self, world_T_object: np.ndarray) -> np.ndarray:
        """Return the placement face's vertices (K, 3) in the world [m]."""
        return self.face.vertices @ world_T_object[:3, :3].T + world_T_object[:3, 3]

    def com(self, world_T_object: np.ndarray) -> np.ndarray:
        """Return the centre of mass (3,) in the world [m]."""
        return world_T_object[:3, :3] @ self.model.com + world_T_object[:3, 3]


@dataclass(frozen=True, eq=False)
class Evaluation:
    """
    A checked placement.

    region_index: index into Scene.regions; yaw [rad]; world_T_object: (4, 4);
    reachable: IK found q (n,) [rad] (empty otherwise); arm_free, object_free, stable: the
    hard constraints (False when not evaluated); objective: xi (higher is better);
    bottom_z: height of the bottom face [m]; reason: first failed constraint or '';
    approach_free: the descent onto it has IK and is free (True when not checked);
    descent: (W, n) its states from the approach pose down to q, or None;
    screened: which cheap test refused it ('' when it passed or was not screened);
    reach_checked: False when the support test refused it before IK and FCL ran (reachable,
    arm_free and object_free are then False, not evaluated).
    """

    region_index: int
    yaw: float
    world_T_object: np.ndarray
    reachable: bool
    q: np.ndarray = field(default_factory=lambda: np.zeros(0))
    arm_free: bool = False
    object_free: bool = False
    stable: bool = False
    objective: float = -math.inf
    bottom_z: float = math.nan
    reason: str = ''
    approach_free: bool = True
    descent: np.ndarray | None = None
    screened: str = ''
    reach_checked: bool = True

    @property
    def feasible(self) -> bool:
        """All hard constraints hold."""
        return (self.reachable and self.arm_free and self.object_free and self.stable
                and self.approach_free)


class PlacementEvaluator:
    """
    Checks placements of one problem in one scene; counts what it ran.

    regions: the scene's regions (tuple of Region); seed: IK seed configuration (n,) [rad];
    approach: None, or a callable (q (n,), world_T_object (4, 4), rng) -> ((W, n) descent or
    None, reason) run on placements that pass every other check (see PlacementConfig);
    approach_margin: how far from a footprint the descent's clearance looks for obstacles [m]
    (MotionConfig.approach_margin, which the planner passes; tops_nearby's default margin).
    """

    SCREEN_REASONS = ('out of reach', 'no support', 'obstacle')

    def __init__(self, robot: RobotModel, world: CollisionWorld, support: SupportChecker,
                 problem: PlacementProblem, objective: Objective, regions: tuple,
                 ik_config: IkConfig = IkConfig(), seed: np.ndarray | None = None,
                 approach=None, approach_margin: float = 0.0) -> None:
        """Initialise; see the class docstring."""
        self.robot = robot
        self.approach_margin = float(approach_margin)
        self.world = world
        self.support = support
        self.problem = problem
        self.objective = objective
        self.regions = tuple(regions)
        self.ik_config = ik_config
        self.seed = robot.preplace if seed is None else np.asarray(seed, dtype=np.float64)
        self.approach = approach if problem.config.check_approach else None
        self.ik_calls = 0
        self.object_checks = 0
        self.evaluations = 0
        self.screened = 0
        self.approach_checks = 0
        self._masks = {}
        self._heightmap = world.heightmap() if problem.config.screen else None
        config = problem.config
        # The exact check cuts the object at release + contact_tolerance; the release lies at
        # most contact_tolerance above the region: a cuboid top above this always collides.
        self._screen_cut = config.release_clearance + 2 * config.contact_tolerance + 1e-3
        rim = edge_points(problem.face.vertices, 0.02)
        centre = problem.face.vertices.mean(axis=0)
        # Object-frame points inside the face: its rim pulled in by 0.1 mm, two rings further
        # in, and the centroid.
        self._inner = np.vstack([rim + t * (centre - rim) for t in (1e-4 / max(
            1e-9, float(np.max(np.linalg.norm(rim - centre, axis=1)))), 1 / 3, 2 / 3)]
            + [centre[None]])
        # The same in the world at yaw 0 relative to the face's centroid (xy): the support
        # test points (vertices and edge points) and the points inside.
        centroid0 = (centre @ problem.rotation0.T)[:2]
        self._tests0 = (edge_points(problem.face.vertices, support.config.edge_spacing)
                        @ problem.rotation0.T)[:, :2] - centroid0
        self._inner0 = (self._inner @ problem.rotation0.T)[:, :2] - centroid0
        # The inner points at least a raster cell's diagonal (the support radius) inside the
        # face: every LevelRaster cell holding one of them lies under the footprint.
        face0 = (problem.face.vertices @ problem.rotation0.T)[:, :2] - centroid0
        self._deep0 = self._inner0[_boundary_distance(face0, self._inner0)
                                   >= support.config.radius]
        self._levels = {}
        self._region_bounds = {}
        self._tall_tops = {}
        world.attach(problem.full_shape, problem.tool_T_object)
        heights = [r.height for r in self.regions]
        lowest = (min(heights) if heights else 0.0) + problem.config.release_clearance
        self.objective_bound = objective.upper_bound(lowest)

    def region_bounds(self) -> np.ndarray:
        """Return (R,) upper bounds of the objective on each region (by its height)."""
        clearance = self.problem.config.release_clearance
        return np.array([self.objective.upper_bound(r.height + clearance)
                         for r in self.regions])

    def _bounds(self, region_index: int) -> tuple[np.ndarray, np.ndarray]:
        """Return the (2,) world xy corners of the rasters of a region [m] (kept per region)."""
        bounds = self._region_bounds.get(region_index)
        if bounds is None:
            bounds = self._region_bounds[region_index] = self._raster_bounds(region_index)
        return bounds

    def _raster_bounds(self, region_index: int) -> tuple[np.ndarray, np.ndarray]:
        ids = np.asarray(self.regions[region_index].point_indices, dtype=np.int64)
        # take: numpy 2.2's fancy indexing of rows is several times slower
        xy = self.support.points.take(ids, axis=0) if len(ids) and len(
            self.support.points) > ids.max() else np.zeros((0, 3))
        reach = float(np.max(np.linalg.norm(self.problem.model.hull[:, :2], axis=1))) + \
            self.support.config.radius + 0.02
        if not len(xy):
            return np.zeros(2), np.zeros(2)
        low, high = xy_bounds(xy)
        return low - reach, high + reach

    def _mask(self, region_index: int, level: int = 0) -> SupportMask:
        """
        Return the screening mask of a region for faces released at least level steps up.

        level: the release lies at least level x LEVEL_STEP above the region (LevelRaster), so
        the points that can support the face start that much higher.
        """
        mask = self._masks.get((region_index, level))
        if mask is None:
            low, high = self._bounds(region_index)
            rise = level * LEVEL_STEP
            mask = SupportMask(self.support, self.regions[region_index].height + rise, low,
                               high, self.problem.config.contact_tolerance - rise)
            self._masks[(region_index, level)] = mask
        return mask

    def _release_levels(self, region_index: int, where: np.ndarray) -> np.ndarray:
        """
        Return (N,) how many LEVEL_STEPs above the region N faces are released at least.

        where: (N, M, 2) world xy of their deep inner points (self._deep0) [m].
        """
        step = LEVEL_STEP
        raster = self._levels.get(region_index)
        height = self.regions[region_index].height
        if raster is None:
            low, high = self._bounds(region_index)
            raster = LevelRaster(self.support, height, self.problem.config.contact_tolerance,
                                 low, high)
            self._levels[region_index] = raster
        steps = np.floor((raster.lower_bound(where) - height) / step)
        top = int(math.floor(self.problem.config.contact_tolerance / step))
        return np.clip(steps, 0, top).astype(np.int64)

    def screen(self, region_index: int, x: np.ndarray, y: np.ndarray, yaw: np.ndarray,
               refine: bool = True) -> np.ndarray:
        """
        Return (N,) int codes of the cheap tests for N placements on one region.

        x, y, yaw: (N,) [m, rad]. 0: passed (the exact checks decide), else 1 + the index in
        SCREEN_REASONS of the first cheap test that certainly fails (the exact check would
        refuse it too). refine: also run the refined support tests (refine) on the survivors;
        without it a caller that checks only a few survivors refines just those.
        """
        x, y, yaw = (np.ascontiguousarray(v, dtype=np.float64).reshape(-1) for v in (x, y, yaw))
        codes = np.zeros(len(x), dtype=np.int64)
        if not self.problem.config.screen or not len(x):
            return codes
        self.screened += len(x)
        problem, robot = self.problem, self.robot
        height = self.regions[region_index].height
        mask = self._mask(region_index)
        heightmap = self._heightmap
        lift = height + problem.config.release_clearance - problem.face_centroid0_z
        tool = problem.tool0
        # The tool's reach, the vertices' and the edge points' support, the obstacle heightmap:
        # each placement's code is that of the first stage it fails.
        _screen_codes(
            x, y, yaw, problem.face_local0, tool[:2], tool[2] + lift, self.world.base_T_world,
            robot.reach_centre, robot.reach_radius ** 2, self._tests0,
            self._inner0 if heightmap is not None else
            self._inner0[:0], mask.mask, mask.low, mask.step,
            heightmap.top if heightmap is not None else np.zeros((1, 1)),
            heightmap.low if heightmap is not None else np.zeros(2),
            heightmap.step if heightmap is not None else 1.0, height + self._screen_cut, codes)
        alive = np.flatnonzero(codes == 0)
        if refine and len(alive):
            codes[alive] = self.refine(region_index, x[alive], y[alive], yaw[alive])
        return codes

    def refine(self, region_index: int, x: np.ndarray, y: np.ndarray, yaw: np.ndarray
               ) -> np.ndarray:
        """
        Return (N,) codes (0 or 2, see screen) of the refined support tests of N placements.

        For placements that passed the cheap tests: the release is bounded from below
        (LevelRaster under the face's inner points) and the vertices and the edge points go
        against the raster mask of that level; the survivors get the exact check's release
        and vertex and edge counts (SupportChecker.batch), which refuse only faces the exact
        check refuses.
        """
        x, y, yaw = (np.asarray(v, dtype=np.float64).reshape(-1) for v in (x, y, yaw))
        codes = np.zeros(len(x), dtype=np.int64)
        if not self.problem.config.screen or not len(x) or not len(self._deep0):
            return codes
        faces, _ = self.problem.batch_geometry(x, y, self.regions[region_index].height, yaw)
        place = _placer(yaw, faces)
        everyone = np.arange(len(x))
        deep = place(self._deep0, everyone)
        levels = self._release_levels(region_index, deep)
        for level in np.unique(levels[levels > 0]):
            group = np.flatnonzero(levels == level)
            bad = ~self._mask(region_index, int(level)).may_pass(place(self._tests0, group))
            codes[group[bad]] = 2
        alive = np.flatnonzero(codes == 0)
        if len(alive):
            supported = self.support.batch.check(faces[alive, :, :2],
                                                 self.regions[region_index].height,
                                                 self.problem.config.contact_tolerance)
            codes[alive[~supported]] = 2
        return codes

    def tops_nearby(self, region_index: int, x: np.ndarray, y: np.ndarray, yaw: np.ndarray,
                    margin: float | None = None) -> np.ndarray:
        """
        Return (N,) the highest obstacle top [m] within margin [m] of N footprints' boxes.

        x, y, yaw: (N,) placements on region region_index [m, rad]; margin: None for
        approach_margin. Only the cuboids standing above the region count (the region's height
        where none does). A placement beside a tall obstacle needs a long straight descent,
        checked state by state, and more often hits it.
        """
        x, y, yaw = (np.asarray(v, dtype=np.float64).reshape(-1) for v in (x, y, yaw))
        margin = self.approach_margin if margin is None else float(margin)
        height = self.regions[region_index].height
        tops = self._tall_tops.get(region_index)
        if tops is None:
            centres, sizes = self.world.obstacle_centers, self.world.obstacle_sizes
            top = centres[:, 2] + sizes[:, 2] / 2
            keep = top > height
            tops = self._tall_tops[region_index] = (
                centres[keep, :2] - sizes[keep, :2] / 2, centres[keep, :2] + sizes[keep, :2] / 2,
                top[keep])
        low, high, top = tops
        out = np.full(len(x), height)
        if not len(top) or not len(x):
            return out
        face = self.problem.face_local0
        cos, sin = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        reach_x = np.abs(face[:, 0] * cos - face[:, 1] * sin).max(axis=1) + margin
        reach_y = np.abs(face[:, 0] * sin + face[:, 1] * cos).max(axis=1) + margin
        meets = ((low[None, :, 0] < (x + reach_x)[:, None])
                 & (high[None, :, 0] > (x - reach_x)[:, None])
                 & (low[None, :, 1] < (y + reach_y)[:, None])
                 & (high[None, :, 1] > (y - reach_y)[:, None]))
        return np.maximum(out, np.where(meets, top[None], -np.inf).max(axis=1))

    def screened_evaluation(self, region_index: int, x: float, y: float, yaw: float,
                            code: int) -> Evaluation:
        """Return the Evaluation of a placement the cheap tests refused (code from screen)."""
        pose = self.problem.object_pose(x, y, self.regions[region_index].height, yaw)
        what = self.SCREEN_REASONS[code - 1]
        return Evaluation(region_index, yaw, pose, code != 1, arm_free=False,
                          object_free=code != 3, stable=False,
                          objective=-math.inf, reason=f'screened: {what}', screened=what)

    def evaluate(self, region_index: int, x: float, y: float, yaw: float,
                 rng: np.random.Generator, screen: bool = True,
                 complete: bool = False) -> Evaluation:
        """
        Check the placement on region region_index at (x, y) [m], yaw [rad].

        screen: run the cheap tests first (when configured). The support test runs first; a
        placement it refuses is not checked further (reach_checked False) unless complete.
        """
        if not 0 <= region_index < len(self.regions):
            raise InputError(f'region index {region_index} out of range')
        if screen and self.problem.config.screen:
            code = int(self.screen(region_index, [x], [y], [yaw])[0])
            if code:
                return self.screened_evaluation(region_index, x, y, yaw, code)
        self.evaluations += 1
        problem = self.problem
        height = self.regions[region_index].height
        pose = problem.object_pose(x, y, height, yaw)
        footprint = problem.footprint(pose)
        # Release above the highest support point under the footprint.
        release = self.support.release_height(footprint[:, :2], height,
                                              problem.config.contact_tolerance)
        if release > height:
            pose = problem.object_pose(x, y, release, yaw)
            footprint = problem.footprint(pose)
        bottom = float(footprint[:, 2].min())
        objective = self.objective.value(footprint, bottom)
        # The face is tested where it is released: on a crest the edges may hang in the air.
        support = self.support.check(footprint, problem.com(pose), max(height, release))
        if not support.stable and not complete:
            return Evaluation(region_index, yaw, pose, False, objective=objective,
                              bottom_z=bottom, reason=support.reason, reach_checked=False)
        self.ik_calls += 1
        solution = self.robot.ik(problem.tool_pose(pose), self.seed, rng, self.ik_config)
        if not solution.success:
            return Evaluation(region_index, yaw, pose, False, objective=objective,
                              bottom_z=bottom, reason=f'no IK ({solution.status.value})',
                              stable=support.stable)
        self.object_checks += 1
        object_free = (not self.world.object_collides(problem.check_object, pose,
                                                      problem.check_shape)
                       and self.world.object_inside_walls(problem.check_shape, pose))
        arm_hit = self.world.arm_collision(solution.q, attached=False)
        if arm_hit == '' and object_free:
            # The held object against the arm's non-gripper links.
            arm_hit = self.world.held_object_hits_arm(solution.q)
        reasons = [text for text, bad in ((arm_hit, bool(arm_hit)),
                                          ('the object hits the scene', not object_free),
                                          (support.reason, not support.stable)) if bad]
        approach_free, descent = True, None
        if not reasons and self.approach is not None:
            self.approach_checks += 1
            descent, why = self.approach(solution.q, pose, rng)
            approach_free = descent is not None
            if not approach_free:
                reasons.append(f'approach: {why}')
        return Evaluation(region_index, yaw, pose, True, solution.q, not arm_hit, object_free,
                          support.stable, objective, bottom, '; '.join(reasons),
                          approach_free, descent)

    @property
    def collision_checks(self) -> int:
        """Collision queries answered by the world so far."""
        return self.world.checks

    @property
    def support_checks(self) -> int:
        """Support checks run so far."""
        return self.support.checks
