# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The arm: a URDF through Pinocchio, forward kinematics and damped-least-squares IK.

Frames: `world` is the cell's world frame (container floor centre, +z up); the robot's base link
sits at Cell.robot_base in it. Joint vectors q are (n,) [rad or m] in the order of
RobotModel.joint_names (the URDF's tree order of the configured arm joints).
"""

from __future__ import annotations

from dataclasses import dataclass
import enum
import itertools
import math
import pathlib
import time

import numpy as np
import pinocchio as pin

from placing_common.geometry import Pose
from placing_planner.errors import ConfigError, RobotModelError
from placing_planner.validation import check_int, check_number, check_vector
from scipy.linalg import lapack

__all__ = ['RobotConfig', 'IkConfig', 'IkStatus', 'IkResult', 'RobotModel', 'tool_down_matrix',
           'robot_data_path']

PANDA_ARM = tuple(f'panda_joint{i}' for i in range(1, 8))
# Tool z pointing down at the container centre, 0.75 m above its floor, with the default cell
# (base at (-0.55, 0, 0.30)): found with RobotModel.ik from the SRDF's 'default' state, see
# test_robot.py::test_preplace_configuration_looks_down_at_the_container.
PANDA_PREPLACE = (0.0, -0.0416, 0.0, -1.8030, 0.0, 1.7614, 0.7854)


def robot_data_path(relative: str) -> pathlib.Path:
    """
    Return the path of a file of the installed example-robot-data package.

    relative: path below its `robots` folder, e.g. 'panda_description/urdf/panda.urdf'; an
    absolute path is returned as it is.
    """
    path = pathlib.Path(relative)
    if path.is_absolute():
        return path
    try:
        import example_robot_data
    except ImportError as err:  # pragma: no cover - a dependency of the package
        raise RobotModelError('example-robot-data is not installed') from err
    try:
        robots = pathlib.Path(example_robot_data.getModelPath(str(path))).resolve()
    except OSError as err:
        raise RobotModelError(f'{relative} is not part of example-robot-data') from err
    return robots / path


def tool_down_matrix(position, yaw: float) -> np.ndarray:
    """
    Return the (4, 4) world_T_tool of a tool whose z axis points down (-z world).

    position: (3,) [m]; yaw: rotation of the tool's x axis about world +z from world +x [rad].
    """
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.eye(4)
    out[:3, :3] = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
    out[:3, 3] = position
    return out


@dataclass(frozen=True)
class RobotConfig:
    """
    Which robot, which joints move, and where it waits before placing.

    urdf, srdf: paths below example-robot-data's `robots` folder (or absolute); srdf '' uses no
        SRDF (then only links on the same or neighbouring joints skip self-collision).
    tool_frame: frame the grasp is expressed in (tool z = approach direction).
    arm_joints: the joints that move; every other joint is locked.
    locked_joints: ((name, value), ...) [rad or m] for locked joints; unlisted ones sit at 0.
        A mapping {name: value} is accepted too. Panda fingers default to fully open (0.04 m).
    limit_margin: kept clear of each URDF position limit [rad].
    preplace_configuration: (n,) [rad] arm configuration at which the scene was seen; with the
        default cell the tool looks down at (0, 0, 0.75) m.
    hand_links: links whose geometry a grasped object must not overlap (the palm).
    gripper_links: links allowed to touch the grasped object (palm and fingers).
    """

    urdf: str = 'panda_description/urdf/panda.urdf'
    srdf: str = 'panda_description/srdf/panda.srdf'
    tool_frame: str = 'panda_hand_tcp'
    arm_joints: tuple = PANDA_ARM
    locked_joints: tuple = (('panda_finger_joint1', 0.04), ('panda_finger_joint2', 0.04))
    limit_margin: float = 0.02
    preplace_configuration: tuple = PANDA_PREPLACE
    hand_links: tuple = ('panda_hand',)
    gripper_links: tuple = ('panda_hand', 'panda_leftfinger', 'panda_rightfinger')

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        locked = self.locked_joints
        if hasattr(locked, 'items'):
            locked = tuple(locked.items())
        try:
            locked = tuple((str(name), float(value)) for name, value in locked)
        except (TypeError, ValueError) as err:
            raise ConfigError(
                f'locked_joints must be (name, value) pairs, got {locked!r}') from err
        object.__setattr__(self, 'locked_joints', locked)
        for name in ('arm_joints', 'hand_links', 'gripper_links'):
            object.__setattr__(self, name, tuple(str(v) for v in getattr(self, name)))
        if not self.arm_joints:
            raise ConfigError('arm_joints must name at least one joint')
        object.__setattr__(self, 'limit_margin',
                           check_number('limit_margin', self.limit_margin, 0.0, 0.5))
        object.__setattr__(self, 'preplace_configuration', check_vector(
            'preplace_configuration', self.preplace_configuration, len(self.arm_joints)))


@dataclass(frozen=True)
class IkConfig:
    """
    Damped least squares IK (Levenberg-Marquardt step on the 6-D pose error).

    time_limit: wall-clock bound per call [s] (Haustein et al. used 5 ms);
    max_iterations: per start; restarts: random restarts after a stall [1];
    position_tolerance [m], orientation_tolerance [rad]: success thresholds;
    damping: lambda^2 of the step (J^T (J J^T + lambda^2 I)^-1 e) [1];
    max_step: largest joint step per iteration [rad];
    stall_iterations: give up a start after this many iterations without 1 % progress.
    """

    time_limit: float = 0.005
    max_iterations: int = 30
    restarts: int = 1
    position_tolerance: float = 1e-4
    orientation_tolerance: float = 1e-3
    damping: float = 1e-4
    max_step: float = 0.3
    stall_iterations: int = 8

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'time_limit',
                           check_number('time_limit', self.time_limit, 0.0, 60.0, low_open=True))
        object.__setattr__(self, 'max_iterations',
                           check_int('max_iterations', self.max_iterations, 1, 100000))
        object.__setattr__(self, 'restarts', check_int('restarts', self.restarts, 0, 1000))
        object.__setattr__(self, 'stall_iterations',
                           check_int('stall_iterations', self.stall_iterations, 1, 100000))
        for name, high in (('position_tolerance', 0.05), ('orientation_tolerance', 0.5),
                           ('damping', 1.0), ('max_step', math.pi)):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, high,
                                                        low_open=True))


class IkStatus(enum.Enum):
    """Outcome of an IK call."""

    SUCCESS = 'success'
    NO_CONVERGENCE = 'no convergence'
    TIMEOUT = 'timeout'
    OUT_OF_REACH = 'out of reach'


@dataclass(frozen=True, eq=False)
class IkResult:
    """IK answer: status, the last configuration q (n,) [rad], its residual errors [m, rad]."""

    status: IkStatus
    q: np.ndarray
    position_error: float
    orientation_error: float
    iterations: int
    starts: int

    @property
    def success(self) -> bool:
        """Return True when q reaches the target within the tolerances."""
        return self.status is IkStatus.SUCCESS


class RobotModel:
    """
    A fixed-base arm: kinematics, limits and collision geometry (Pinocchio models).

    Built once; not thread-safe (it owns one pinocchio Data).
    """

    def __init__(self, config: RobotConfig = RobotConfig(), base: Pose = Pose()) -> None:
        """Initialise; see the class docstring."""
        self.config = config
        self.world_T_base = base.matrix()
        self._base = pin.SE3(self.world_T_base)
        urdf = robot_data_path(config.urdf)
        if not urdf.is_file():
            raise RobotModelError(f'URDF {urdf} does not exist')
        share = _package_share(urdf)
        try:
            full, geometry = pin.buildModelsFromUrdf(
                str(urdf), package_dirs=[str(share)], geometry_types=pin.COLLISION)
        except (RuntimeError, ValueError) as err:
            raise RobotModelError(f'cannot build {urdf}: {err}') from err
        names = [full.names[i] for i in range(1, full.njoints)]
        missing = [j for j in config.arm_joints if j not in names]
        if missing:
            raise RobotModelError(f'arm joints {missing} are not in {urdf.name}: {names}')
        locked_values = dict(config.locked_joints)
        q_ref = pin.neutral(full)
        lock_ids = []
        for name in names:
            if name in config.arm_joints:
                continue
            joint = full.joints[full.getJointId(name)]
            if name in locked_values:
                q_ref[joint.idx_q] = locked_values[name]
            lock_ids.append(full.getJointId(name))
        self.model, self.geometry = pin.buildReducedModel(full, geometry, lock_ids, q_ref)
        self.data = self.model.createData()
        self.geometry_data = self.geometry.createData()
        if not self.model.existFrame(config.tool_frame):
            raise RobotModelError(f'tool frame {config.tool_frame!r} is not in {urdf.name}')
        self._tool = self.model.getFrameId(config.tool_frame)
        self.joint_names = tuple(self.model.names[i] for i in range(1, self.model.njoints))
        self.dof = self.model.nq
        margin = config.limit_margin
        self.lower = np.asarray(self.model.lowerPositionLimit, dtype=np.float64) + margin
        self.upper = np.asarray(self.model.upperPositionLimit, dtype=np.float64) - margin
        self.velocity_limits = np.asarray(self.model.velocityLimit, dtype=np.float64).copy()
        self.preplace = np.asarray(config.preplace_configuration, dtype=np.float64)
        if not self.within_limits(self.preplace):
            raise ConfigError('preplace_configuration is outside the joint limits '
                              f'{self.lower} .. {self.upper}')
        self.geometry_names = tuple(g.name for g in self.geometry.geometryObjects)
        self.geometry_links = tuple(_link_name(full, g) for g in self.geometry.geometryObjects)
        self.geometry_joints = tuple(int(g.parentJoint) for g in self.geometry.geometryObjects)
        self.self_collision_pairs = self._self_collision_pairs(full)
        self.reach_centre, self.reach_radius = self._reach()

    # -- kinematics ---------------------------------------------------------------------------

    def within_limits(self, q: np.ndarray) -> bool:
        """Return True when every joint of q (n,) lies inside the (margin-shrunk) limits."""
        q = np.asarray(q, dtype=np.float64)
        return bool(q.shape == (self.dof,) and np.all(q >= self.lower - 1e-12)
                    and np.all(q <= self.upper + 1e-12))

    def tool_pose(self, q: np.ndarray) -> np.ndarray:
        """Return world_T_tool (4, 4) at configuration q (n,)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=np.float64))
        return (self._base * self.data.oMf[self._tool]).homogeneous

    def geometry_poses(self, q: np.ndarray) -> list:
        """Return world_T_geometry (4, 4) of every collision geometry (geometry_names order)."""
        base = self._base
        return [(base * placement).homogeneous for placement in self.base_placements(q)]

    def base_placements(self, q: np.ndarray):
        """
        Update kinematics at q (n,); return base_T_geometry of every collision geometry.

        A pinocchio SE3 list, valid until the next call; base_tool() then gives the tool.
        """
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=np.float64))
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data)
        return self.geometry_data.oMg

    def base_tool(self):
        """Return base_T_tool (pinocchio SE3) after base_placements or tool_pose."""
        return pin.updateFramePlacement(self.model, self.data, self._tool)

    def link_pose_in_tool(self, link: str, q: np.ndarray | None = None) -> list:
        """
        Return tool_T_geometry (4, 4) of each collision geometry of link.

        Rigid to the tool when the link sits behind the last arm joint (hand, fingers).
        """
        q = self.preplace if q is None else q
        poses = self.geometry_poses(q)
        tool_inv = np.linalg.inv(self.tool_pose(q))
        return [tool_inv @ pose for pose, name in zip(poses, self.geometry_links) if name == link]

    # -- inverse kinematics -------------------------------------------------------------------

    def ik(self, target: np.ndarray, seed: np.ndarray, rng: np.random.Generator,
           config: IkConfig = IkConfig(), free_yaw: bool = False) -> IkResult:
        """
        Solve world_T_tool(q) = target (4, 4) from seed (n,) by damped least squares.

        free_yaw: only the tool's z axis must match target's (rotation about it is free).
        Bounded by config.time_limit and config.max_iterations per start; after a stall the
        search restarts from a configuration drawn uniformly within the limits (rng). Targets
        outside the reach sphere (reach_centre, reach_radius) fail at once (OUT_OF_REACH).
        """
        start_time = time.perf_counter()
        deadline = start_time + config.time_limit
        local = self._base.actInv(pin.SE3(np.asarray(target, dtype=np.float64)))
        p_target = np.array(local.translation)
        r_target = np.array(local.rotation)
        reach = p_target - self.reach_centre
        if reach @ reach > self.reach_radius ** 2:
            seed = np.clip(np.asarray(seed, dtype=np.float64), self.lower, self.upper)
            gap = math.sqrt(reach @ reach) - self.reach_radius
            return IkResult(IkStatus.OUT_OF_REACH, seed, gap, math.nan, 0, 0)
        q = np.clip(np.asarray(seed, dtype=np.float64), self.lower, self.upper)
        eye = np.eye(5 if free_yaw else 6)
        iterations = 0
        starts = 1
        best = None
        status = IkStatus.NO_CONVERGENCE
        while True:
            q, error_p, error_r, used, converged, timed_out = self._dls(
                q, p_target, r_target, free_yaw, eye, config, deadline)
            iterations += used
            if best is None or error_p + error_r < best[1] + best[2]:
                best = (q, error_p, error_r)
            if converged:
                status = IkStatus.SUCCESS
                best = (q, error_p, error_r)
                break
            if timed_out:
                status = IkStatus.TIMEOUT
                break
            if starts > config.restarts:
                break
            starts += 1
            q = rng.uniform(self.lower, self.upper)
        return IkResult(status, best[0], float(best[1]), float(best[2]), iterations, starts)

    def _reach(self) -> tuple[np.ndarray, float]:
        """
        Return a sphere (base-frame centre (3,), radius [m]) holding every tool position.

        Centre: the second joint's origin (fixed under the first joint for the Panda); radius:
        the largest distance to it over a grid of 5 values per joint beyond the second, plus
        3 % (a conservative estimate: IK refuses targets outside at once).
        """
        model, data, tool = self.model, self.data, self._tool
        pin.forwardKinematics(model, data, self.preplace)
        centre = np.array(data.oMi[min(2, model.njoints - 1)].translation)
        grids = [np.linspace(low, high, 5) for low, high in zip(self.lower[2:], self.upper[2:])]
        q = self.preplace.copy()
        radius = 0.0
        for values in itertools.product(*grids):
            q[2:] = values
            pin.forwardKinematics(model, data, q)
            offset = pin.updateFramePlacement(model, data, tool).translation - centre
            radius = max(radius, float(offset @ offset))
        return centre, 1.03 * math.sqrt(radius)

    def _dls(self, q, p_target, r_target, free_yaw, eye, config, deadline):
        """Run one damped least squares descent; return (q, errors, iterations, flags)."""
        model, data, tool = self.model, self.data, self._tool
        damping = config.damping * eye
        best_norm = math.inf
        since_progress = 0
        error_p = error_r = math.inf
        posv = lapack.dposv
        for iteration in range(1, config.max_iterations + 1):
            pin.forwardKinematics(model, data, q)
            placement = pin.updateFramePlacement(model, data, tool)
            rotation = placement.rotation
            e_p = p_target - placement.translation
            if free_yaw:
                e_r = np.cross(rotation[:, 2], r_target[:, 2])
            else:
                e_r = pin.log3(r_target @ rotation.T)
            error_p = math.sqrt(e_p @ e_p)
            error_r = math.sqrt(e_r @ e_r)
            if error_p < config.position_tolerance and error_r < config.orientation_tolerance:
                return q, error_p, error_r, iteration, True, False
            if time.perf_counter() > deadline:
                return q, error_p, error_r, iteration, False, True
            norm = error_p + error_r
            if norm < 0.99 * best_norm:
                best_norm = norm
                since_progress = 0
            else:
                since_progress += 1
                if since_progress >= config.stall_iterations:
                    return q, error_p, error_r, iteration, False, False
            jacobian = pin.computeFrameJacobian(model, data, q, tool, pin.LOCAL_WORLD_ALIGNED)
            if free_yaw:
                # Drop the angular row about the target z: yaw is free.
                basis = r_target[:, :2].T
                jacobian = np.vstack([jacobian[:3], basis @ jacobian[3:]])
                error = np.concatenate([e_p, basis @ e_r])
            else:
                error = np.concatenate([e_p, e_r])
            # J J^T + lambda^2 I is symmetric positive definite: Cholesky (LAPACK posv).
            _, solved, info = posv(jacobian @ jacobian.T + damping, error)
            if info != 0:
                return q, error_p, error_r, iteration, False, False
            step = jacobian.T @ solved
            largest = float(np.abs(step).max())
            if largest > config.max_step:
                step *= config.max_step / largest
            q = np.minimum(np.maximum(q + step, self.lower), self.upper)
        return q, error_p, error_r, config.max_iterations, False, False

    # -- collision pairs ----------------------------------------------------------------------

    def _self_collision_pairs(self, full) -> tuple:
        """
        Geometry index pairs to check for self-collision.

        Skipped: geometries on the same joint (rigidly connected in the reduced model), on a
        joint and its parent (adjacent links), and pairs the SRDF disables.
        """
        disabled = set()
        if self.config.srdf:
            disabled = _srdf_disabled_pairs(robot_data_path(self.config.srdf))
        parents = self.model.parents
        pairs = []
        count = len(self.geometry_names)
        for i in range(count):
            for j in range(i + 1, count):
                a, b = self.geometry_joints[i], self.geometry_joints[j]
                if a == b or parents[a] == b or parents[b] == a:
                    continue
                links = frozenset((self.geometry_links[i], self.geometry_links[j]))
                if links in disabled:
                    continue
                pairs.append((i, j))
        return tuple(pairs)


def _package_share(urdf: pathlib.Path) -> pathlib.Path:
    """Return the folder that package:// URIs of the URDF resolve against (`share`)."""
    for parent in urdf.parents:
        if parent.name == 'robots' and parent.parent.name == 'example-robot-data':
            return parent.parent.parent
    return urdf.parent.parent.parent


def _link_name(full, geometry_object) -> str:
    """Return the URDF link name a collision geometry belongs to."""
    name = geometry_object.name
    link, _, index = name.rpartition('_')
    return link if index.isdigit() and full.existFrame(link) else name


def _srdf_disabled_pairs(path: pathlib.Path) -> set:
    """Return {frozenset((link1, link2))} of an SRDF's disable_collisions entries."""
    import xml.etree.ElementTree as ElementTree
    try:
        root = ElementTree.parse(path).getroot()
    except (OSError, ElementTree.ParseError) as err:
        raise RobotModelError(f'cannot read SRDF {path}: {err}') from err
    return {frozenset((e.get('link1'), e.get('link2')))
            for e in root.iter('disable_collisions')}
