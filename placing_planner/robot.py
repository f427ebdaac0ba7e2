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
import xml.etree.ElementTree as ElementTree

import coal
import numpy as np
import pinocchio as pin
from placing_common.geometry import Pose
from placing_planner.errors import ConfigError, RobotModelError
from placing_planner.validation import (check_int, check_number, check_vector,
                                        config_from_mapping)
from scipy.linalg import lapack

__all__ = ['RobotConfig', 'ToolPart', 'ToolConfig', 'IkConfig', 'IkStatus', 'IkResult',
           'RobotModel', 'tool_down_matrix', 'robot_data_path']

PANDA_ARM = tuple(f'panda_joint{i}' for i in range(1, 8))
# Tool z pointing down at the container centre, 0.75 m above its floor, with the Panda cell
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
class ToolPart:
    """
    One solid of a tool's collision model, stacked along the mount frame's +z.

    name: the link name its geometry gets (named in hand_links / gripper_links);
    radius, length: a cylinder about the mount's z axis [m]; size: (x, y, z) of a box instead
        [m] (then radius and length are ignored and size z is its length along the stack).
    """

    name: str
    radius: float = 0.0
    length: float = 0.0
    size: tuple = ()

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'name', str(self.name))
        if self.size:
            size = check_vector(f'tool part {self.name} size', self.size, 3)
            if min(size) <= 0 or max(size) > 1.0:
                raise ConfigError(f'tool part {self.name}: size must be in (0, 1] m, got {size}')
            object.__setattr__(self, 'size', size)
            return
        for field_name in ('radius', 'length'):
            object.__setattr__(self, field_name, check_number(
                f'tool part {self.name} {field_name}', getattr(self, field_name), 0.0, 1.0,
                low_open=True))

    @property
    def extent(self) -> float:
        """Return the part's length along the stack (mount z) [m]."""
        return float(self.size[2]) if self.size else float(self.length)


@dataclass(frozen=True)
class ToolConfig:
    """
    A tool mounted on the arm's flange, as a simple collision model (e.g. a vacuum gripper).

    mount_frame: URDF frame it is bolted to, z pointing out of the flange (UR: tool0);
    parts: ToolPart (or mappings of its fields), stacked from the flange outward along the
        mount's +z; the tool centre point is the far face of the last part (a suction cup's
        lip), z along the approach; tcp_frame: name of the frame added there (use it as
        RobotConfig.tool_frame); mass: the tool's mass, counted against the payload [kg].
    """

    mount_frame: str = 'tool0'
    tcp_frame: str = 'tool_tcp'
    parts: tuple = ()
    mass: float = 0.0

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        parts = []
        for part in self.parts:
            if isinstance(part, ToolPart):
                parts.append(part)
            elif hasattr(part, 'items'):
                parts.append(config_from_mapping(ToolPart, part, 'robot.tool.parts'))
            else:
                raise ConfigError(f'tool parts must be mappings {{name, radius, length}} or '
                                  f'{{name, size}}, got {part!r}')
        if not parts:
            raise ConfigError('a tool needs at least one part')
        names = [part.name for part in parts]
        if len(set(names)) != len(names):
            raise ConfigError(f'tool part names must be distinct, got {names}')
        object.__setattr__(self, 'parts', tuple(parts))
        object.__setattr__(self, 'mount_frame', str(self.mount_frame))
        object.__setattr__(self, 'tcp_frame', str(self.tcp_frame))
        object.__setattr__(self, 'mass', check_number('tool mass', self.mass, 0.0, 100.0))

    @property
    def length(self) -> float:
        """Return the distance from the mount frame to the tool centre point [m]."""
        return float(sum(part.extent for part in self.parts))


@dataclass(frozen=True)
class RobotConfig:
    """
    Which robot, which joints move, and where it waits before placing.

    The defaults are the Panda cell's (config/planner_panda.yaml); the default cell's UR10 with
    its vacuum tool is config/planner.yaml's robot section.

    urdf, srdf: paths below example-robot-data's `robots` folder (or absolute); srdf '' uses no
        SRDF (then only links on the same or neighbouring joints skip self-collision).
    tool_frame: frame the grasp is expressed in (tool z = approach direction).
    arm_joints: the joints that move; every other joint is locked.
    locked_joints: ((name, value), ...) [rad or m] for locked joints; unlisted ones sit at 0.
        A mapping {name: value} is accepted too. Panda fingers default to fully open (0.04 m).
    limit_margin: kept clear of each URDF position limit [rad].
    joint_limits: ((name, lower, upper), ...) [rad or m] narrowing the URDF's position limits
        of some arm joints (a mapping {name: [lower, upper]} is accepted too); they must lie
        within the URDF's.
    preplace_configuration: (n,) [rad] arm configuration at which the scene was seen; with
        preplace_tool_pose set it is only the IK seed (it picks the arm's branch, e.g. elbow
        up), and may be empty (then the middle of the limits).
    preplace_tool_pose: () or (x, y, z, yaw) [m, rad]: the pre-place configuration is the IK
        solution, found at start, of a tool pointing straight down (tool_down_matrix) at
        (x, y, z) in the world frame with its x axis at yaw about world +z.
    hand_links: links whose geometry a grasped object must not overlap (the palm).
    gripper_links: links allowed to touch the grasped object (palm and fingers, suction cup).
    payload: the robot's rated payload at the flange [kg]; the tool's mass counts against it,
        and a heavier object is refused (RobotModel.max_object_mass).
    tool: a ToolConfig (or a mapping of its fields) mounted on the flange; None for none (the
        Panda's hand is part of its URDF).
    allowed_collision_pairs: ((link, link), ...) never checked against each other, beside
        the neighbouring links (pairs in contact in every configuration, for a robot without
        an SRDF).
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
    joint_limits: tuple = ()
    preplace_tool_pose: tuple = ()
    payload: float = 3.0
    tool: ToolConfig | None = None
    allowed_collision_pairs: tuple = ()

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        limits = self.joint_limits
        if hasattr(limits, 'items'):
            limits = tuple((name, *bounds) for name, bounds in limits.items())
        try:
            limits = tuple((str(name), float(low), float(high)) for name, low, high in limits)
        except (TypeError, ValueError) as err:
            raise ConfigError(
                f'joint_limits must be (name, lower, upper) entries, got {limits!r}') from err
        for name, low, high in limits:
            if name not in self.arm_joints or not low < high:
                raise ConfigError(f'joint_limits {name}: needs an arm joint and lower < upper, '
                                  f'got [{low}, {high}]')
        object.__setattr__(self, 'joint_limits', limits)
        pose = self.preplace_tool_pose
        object.__setattr__(self, 'preplace_tool_pose', check_vector(
            'preplace_tool_pose', pose, 4) if pose is not None and len(pose) else ())
        object.__setattr__(self, 'payload',
                           check_number('payload', self.payload, 0.0, 1000.0, low_open=True))
        if self.tool is not None and not isinstance(self.tool, ToolConfig):
            if not hasattr(self.tool, 'items'):
                raise ConfigError(f'tool must be a mapping of ToolConfig fields, got '
                                  f'{self.tool!r}')
            object.__setattr__(self, 'tool',
                               config_from_mapping(ToolConfig, self.tool, 'robot.tool'))
        try:
            pairs = tuple(frozenset(str(v) for v in pair) for pair in self.allowed_collision_pairs)
        except TypeError as err:
            raise ConfigError('allowed_collision_pairs must be [link, link] pairs') from err
        if any(len(pair) != 2 for pair in pairs):
            raise ConfigError(f'allowed_collision_pairs must name two links each, got '
                              f'{self.allowed_collision_pairs!r}')
        object.__setattr__(self, 'allowed_collision_pairs',
                           tuple(tuple(sorted(pair)) for pair in pairs))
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
        if self.preplace_tool_pose and not len(self.preplace_configuration):
            object.__setattr__(self, 'preplace_configuration', ())
        else:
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
        if config.tool is not None:
            _add_tool(self.model, self.geometry, config.tool, urdf.name)
        self.data = self.model.createData()
        self.geometry_data = self.geometry.createData()
        if not self.model.existFrame(config.tool_frame):
            raise RobotModelError(f'tool frame {config.tool_frame!r} is not in {urdf.name}')
        self._tool = self.model.getFrameId(config.tool_frame)
        self.joint_names = tuple(self.model.names[i] for i in range(1, self.model.njoints))
        self.dof = self.model.nq
        margin = config.limit_margin
        lower = np.asarray(self.model.lowerPositionLimit, dtype=np.float64).copy()
        upper = np.asarray(self.model.upperPositionLimit, dtype=np.float64).copy()
        for name, low, high in config.joint_limits:
            index = self.model.joints[self.model.getJointId(name)].idx_q
            if low < lower[index] - 1e-9 or high > upper[index] + 1e-9:
                raise ConfigError(f'joint_limits {name} [{low}, {high}] exceed the URDF limits '
                                  f'[{lower[index]}, {upper[index]}]')
            lower[index], upper[index] = low, high
        self.lower = lower + margin
        self.upper = upper - margin
        self.velocity_limits = np.asarray(self.model.velocityLimit, dtype=np.float64).copy()
        self.max_object_mass = config.payload - (config.tool.mass if config.tool else 0.0)
        """Heaviest object the arm may carry: payload less the tool's mass [kg]."""
        if self.max_object_mass <= 0:
            raise ConfigError(f'the tool ({config.tool.mass} kg) is as heavy as the payload '
                              f'({config.payload} kg)')
        self.geometry_names = tuple(g.name for g in self.geometry.geometryObjects)
        self.geometry_links = tuple(_link_name(full, g) for g in self.geometry.geometryObjects)
        self.geometry_joints = tuple(int(g.parentJoint) for g in self.geometry.geometryObjects)
        self.self_collision_pairs = self._self_collision_pairs(full)
        self.reach_centre, self.reach_radius = self._reach()
        if config.preplace_tool_pose:
            self.preplace = self._solve_preplace()
        else:
            self.preplace = np.asarray(config.preplace_configuration, dtype=np.float64)
        if not self.within_limits(self.preplace):
            raise ConfigError('preplace_configuration is outside the joint limits '
                              f'{self.lower} .. {self.upper}')

    # -- kinematics ---------------------------------------------------------------------------

    def within_limits(self, q: np.ndarray) -> bool:
        """Return True when every joint of q (n,) lies inside the (margin-shrunk) limits."""
        q = np.asarray(q, dtype=np.float64)
        return bool(q.shape == (self.dof,) and np.all(q >= self.lower - 1e-12)
                    and np.all(q <= self.upper + 1e-12))

    def rows_within_limits(self, states: np.ndarray) -> np.ndarray:
        """Return (W,) bool: within_limits of each row of states (W, n)."""
        states = np.asarray(states, dtype=np.float64)
        if states.ndim != 2 or states.shape[1] != self.dof:
            return np.zeros(len(states), dtype=bool)
        return np.all((states >= self.lower - 1e-12) & (states <= self.upper + 1e-12), axis=1)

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

        Centre: the point of the first joint's axis closest to the second joint's axis (their
        intersection for the Panda and the UR arms); radius: the largest distance of the tool
        from the second axis' closest point over a grid of 5 values per joint beyond the
        second (8 over one turn for a joint that turns fully), plus the two axes' distance,
        plus 3 % (a conservative estimate: IK refuses targets outside at once). Neither
        distance depends on the first two joints.
        """
        model, data, tool = self.model, self.data, self._tool
        q = np.clip(pin.neutral(model), self.lower, self.upper)
        pin.computeJointJacobians(model, data, q)
        lines = []
        for joint in range(1, min(2, model.njoints - 1) + 1):
            column = model.joints[joint].idx_v
            twist = pin.getJointJacobian(model, data, joint, pin.WORLD)[:, column]
            axis, moment = twist[3:], twist[:3]
            norm = float(axis @ axis)
            if norm < 1e-12:  # prismatic: the old estimate about the joint's origin
                lines = []
                break
            # A revolute twist at the world origin is (c x w, w): c = w x v / |w|^2.
            lines.append((np.cross(axis, moment) / norm, axis / math.sqrt(norm)))
        if len(lines) == 2:
            (c1, w1), (c2, w2) = lines
            cross = np.cross(w1, w2)
            if cross @ cross < 1e-12:
                on_second = c2
            else:
                gap = c1 - c2
                t = -(gap @ np.cross(w1, cross)) / (cross @ cross)
                on_second = c2 + t * w2
            centre = c1 + ((on_second - c1) @ w1) * w1
            offset = float(np.linalg.norm(on_second - centre))
        else:
            pin.forwardKinematics(model, data, q)
            on_second = centre = np.array(data.oMi[min(2, model.njoints - 1)].translation)
            offset = 0.0
        # A joint with a full turn or more of range: 8 values over one turn (the pose repeats).
        grids = [np.linspace(low, high, 5) if high - low < 2 * math.pi
                 else np.linspace(-math.pi, math.pi, 9)[:-1]
                 for low, high in zip(self.lower[2:], self.upper[2:])]
        radius = 0.0
        for values in itertools.product(*grids):
            q[2:] = values
            pin.forwardKinematics(model, data, q)
            arm = pin.updateFramePlacement(model, data, tool).translation - on_second
            radius = max(radius, float(arm @ arm))
        return centre, 1.03 * (math.sqrt(radius) + offset)

    def _solve_preplace(self) -> np.ndarray:
        """
        Return the arm configuration (n,) [rad] of preplace_tool_pose (IK, deterministic).

        Seeded from preplace_configuration (else the middle of the limits); restarts draw
        from a generator with a fixed seed, so every start of the planner gets the same one.
        """
        x, y, z, yaw = self.config.preplace_tool_pose
        target = tool_down_matrix((x, y, z), yaw)
        if len(self.config.preplace_configuration):
            seed = np.asarray(self.config.preplace_configuration, dtype=np.float64)
        else:
            seed = (self.lower + self.upper) / 2
        config = IkConfig(time_limit=2.0, max_iterations=500, restarts=50,
                          position_tolerance=1e-5, orientation_tolerance=1e-4)
        result = self.ik(target, seed, np.random.default_rng(0), config)
        if not result.success:
            raise ConfigError(f'preplace_tool_pose {list(self.config.preplace_tool_pose)}: no '
                              f'IK solution ({result.status.value}, position error '
                              f'{result.position_error:.4f} m)')
        return result.q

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
        joint and its parent (adjacent links), pairs the SRDF disables and the configured
        allowed_collision_pairs.
        """
        disabled = set()
        if self.config.srdf:
            disabled = _srdf_disabled_pairs(robot_data_path(self.config.srdf))
        allowed = {frozenset(pair) for pair in self.config.allowed_collision_pairs}
        parents = self.model.parents
        pairs = []
        count = len(self.geometry_names)
        for i in range(count):
            for j in range(i + 1, count):
                a, b = self.geometry_joints[i], self.geometry_joints[j]
                if a == b or parents[a] == b or parents[b] == a:
                    continue
                links = frozenset((self.geometry_links[i], self.geometry_links[j]))
                if links in disabled or links in allowed:
                    continue
                pairs.append((i, j))
        return tuple(pairs)


def _add_tool(model, geometry, tool: ToolConfig, urdf_name: str) -> None:
    """
    Add tool's parts (collision geometry) and its TCP frame to model and geometry, in place.

    The parts are stacked along the mount frame's +z from its origin; the TCP frame sits on
    the last part's far face with the mount's orientation (z along the approach).
    """
    if not model.existFrame(tool.mount_frame):
        raise RobotModelError(f'tool mount frame {tool.mount_frame!r} is not in {urdf_name}')
    if model.existFrame(tool.tcp_frame):
        raise RobotModelError(f'tool frame {tool.tcp_frame!r} is already in {urdf_name}')
    mount_id = model.getFrameId(tool.mount_frame)
    mount = model.frames[mount_id]
    offset = 0.0
    for part in tool.parts:
        if part.size:
            shape = coal.Box(*part.size)
        else:
            shape = coal.Cylinder(part.radius, part.length)
        local = pin.SE3(np.eye(3), np.array([0.0, 0.0, offset + part.extent / 2]))
        geometry.addGeometryObject(pin.GeometryObject(
            part.name, mount.parentJoint, mount_id, mount.placement * local, shape))
        offset += part.extent
    tcp = pin.SE3(np.eye(3), np.array([0.0, 0.0, offset]))
    model.addFrame(pin.Frame(tool.tcp_frame, mount.parentJoint, mount_id,
                             mount.placement * tcp, pin.FrameType.OP_FRAME))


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
    try:
        root = ElementTree.parse(path).getroot()
    except (OSError, ElementTree.ParseError) as err:
        raise RobotModelError(f'cannot read SRDF {path}: {err}') from err
    return {frozenset((e.get('link1'), e.get('link2')))
            for e in root.iter('disable_collisions')}
