# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Arm motion to a placement: OMPL RRTConnect in joint space, then a straight vertical descent.

1. Descent: from the placement configuration the tool is lifted straight up by approach_height
   in descent_step increments, solving IK at each step from the previous solution; every step
   and the joint-space segments between them are checked (the held object with its contact slab
   left out, as in the placement check, since it ends resting on its support).
2. Transit: RRTConnect (OMPL 2, python-fcl state validity, edges checked every `resolution`
   rad) from the start (pre-place) configuration to the top of the descent, shortcut by OMPL's
   path simplifier and re-checked densely.
3. Timing: one spline from the start through the transit, a rounded corner at the top of the
   descent (motion.blend_corner) and the descent, retimed time-optimally within the joint
   limits with the tool within descent_speed over the last approach_height, the arm stopping
   only at the placement; used when that spline is free and keeps the last approach_height on
   the vertical line. Otherwise the parts are retimed one by one, the arm stopping between
   them (and at the waypoints of a part whose spline would touch an obstacle)
   (placing_planner.timing, TOPP-RA).

In deadline mode OMPL draws its samples from its own generator (not seeded): the motion may
differ between runs. Given a seed (the planner's rollout mode draws one from the request's
generator) OMPL is seeded per call, so the same seed gives the same path (seed_ompl).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import time

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou

from placing_common.place import JointTrajectory
from placing_planner.collision import CollisionWorld
from placing_planner.errors import ConfigError, InputError
from placing_planner.robot import IkConfig, RobotModel
from placing_planner.timing import corner_stops, segment_spline, time_parameterise, \
    TimingConfig
from placing_planner.validation import check_flag, check_int, check_number

__all__ = ['MotionConfig', 'MotionResult', 'MotionPlanner', 'check_path', 'interpolate_path',
           'blend_corner', 'seed_ompl']

_LOG_LEVELS = ('debug', 'info', 'warn', 'error', 'none')


def _iteration_limit(iterations: int):
    """Return a termination test that says stop from its (iterations + 1)-th call on."""
    calls = [0]

    def done() -> bool:
        calls[0] += 1
        return calls[0] > iterations

    return done


def seed_ompl(seed: int) -> None:
    """
    Seed OMPL's generator of seeds (ompl.util.RNG.setSeed): planners built next repeat.

    OMPL logs an error when it is reseeded after its first use although the reseeding takes
    effect; it is silenced here.
    """
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(level)


# Wall-clock limit of each descent step's IK [s]: its iterations take below 1 ms, so only a
# process that does not run for this long fails a step (as IK in the planner's rollout mode).
DESCENT_IK_TIME = 1.0


@dataclass(frozen=True)
class MotionConfig:
    """
    Motion planning settings.

    planning_time: RRTConnect budget per call [s]; transit_attempts: calls (OMPL keeps its trees
    between them) while the request's deadline allows [1]; retry_lift: when no transit to the
    top of the descent is found, try once more with the descent starting this much higher [m]
    (0: no retry); retime_reserve: the transit planner stops this long before the deadline,
    leaving time for the checks and the retiming that follow it [s]; range: RRTConnect's step
    (0: OMPL's default, 20 % of the space's extent) [rad]; resolution: largest joint-space distance
    between two states OMPL checks along an edge [rad]; padding: OMPL checks against obstacles
    grown by this on each side [m], so that a coarse edge check does not graze them;
    check_resolution: joint spacing of the final re-check of the whole path against the real
    obstacles [rad]; simplify_time: shortcutting budget [s];
    approach_height: shortest vertical descent onto the placement [m]; the descent starts
    higher when needed, with the object's bottom approach_clearance [m] above every obstacle
    (container walls included) within approach_margin [m] of its footprint, so that RRTConnect
    never has to thread the object into a gap; descent_step: IK spacing along it [m];
    max_joint_jump: largest joint change between descent steps [rad];
    descent_speed: tool speed limit on the descent [m/s]; blend: the transit blends into the
    descent, which slows to descent_speed without stopping, where that spline is free and
    keeps the tool within blend_tolerance [m] of the descent's vertical line (else the arm
    stops at the top of the descent and approach_height above the placement);
    wrist_turns: the arm may reach a placement with its last joint turned by a multiple of pi
    where that is the same placement (placing_planner.wrist_turns), to shorten the move there;
    seeded_iterations: with a seed (the planner's rollout mode), each RRTConnect call ends
    after this many of its iterations instead of after planning_time, and the calls are cut
    only by the request's deadline, so that the same seed gives the same path under any
    machine load [1];
    log_level: OMPL's console output.
    """

    planning_time: float = 0.15
    seeded_iterations: int = 300
    transit_attempts: int = 3
    retry_lift: float = 0.15
    retime_reserve: float = 0.05
    range: float = 0.0  # noqa: A003 - OMPL's name for the RRTConnect step
    resolution: float = 0.04
    padding: float = 0.01
    check_resolution: float = 0.015
    simplify_time: float = 0.02
    approach_height: float = 0.05
    approach_clearance: float = 0.02
    approach_margin: float = 0.03
    descent_step: float = 0.01
    max_joint_jump: float = 0.15
    descent_speed: float = 0.10
    blend: bool = True
    blend_tolerance: float = 0.001
    wrist_turns: bool = True
    log_level: str = 'error'
    timing: TimingConfig = field(default_factory=TimingConfig)

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'padding', check_number('padding', self.padding, 0.0, 0.1))
        for name, low, high in (('planning_time', 0.0, 600.0), ('resolution', 0.0, 1.0),
                                ('check_resolution', 0.0, 1.0),
                                ('approach_height', 0.0, 0.5), ('descent_step', 0.0, 0.1),
                                ('max_joint_jump', 0.0, math.pi),
                                ('descent_speed', 0.0, 2.0)):
            object.__setattr__(self, name, check_number(name, getattr(self, name), low, high,
                                                        low_open=True))
        object.__setattr__(self, 'range', check_number('range', self.range, 0.0, 10.0))
        object.__setattr__(self, 'seeded_iterations', check_int(
            'seeded_iterations', self.seeded_iterations, 1, 10 ** 7))
        object.__setattr__(self, 'blend', check_flag('blend', self.blend))
        object.__setattr__(self, 'wrist_turns', check_flag('wrist_turns', self.wrist_turns))
        object.__setattr__(self, 'blend_tolerance', check_number(
            'blend_tolerance', self.blend_tolerance, 0.0, 0.05))
        for name in ('approach_clearance', 'approach_margin', 'retry_lift', 'retime_reserve'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 0.5))
        object.__setattr__(self, 'transit_attempts', check_int(
            'transit_attempts', self.transit_attempts, 1, 100))
        object.__setattr__(self, 'simplify_time',
                           check_number('simplify_time', self.simplify_time, 0.0, 60.0))
        if self.log_level not in _LOG_LEVELS:
            raise ConfigError(f'log_level must be one of {_LOG_LEVELS}, got {self.log_level!r}')
        if isinstance(self.timing, dict):
            object.__setattr__(self, 'timing', TimingConfig(**self.timing))


@dataclass(frozen=True, eq=False)
class MotionResult:
    """
    A planned motion, or why there is none.

    success, reason; path: (W, n) joint waypoints [rad] from start to placement (transit then
    descent); descent_index: index in path where the straight descent begins; trajectory;
    planning_time: transit planning wall time [s]; checks: collision queries.
    """

    success: bool
    reason: str
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    trajectory: JointTrajectory = field(default_factory=JointTrajectory)
    planning_time: float = 0.0
    checks: int = 0
    descent_index: int = 0


def interpolate_path(path: np.ndarray, resolution: float) -> np.ndarray:
    """
    Return path (W, n) with states inserted at most resolution [rad] apart.

    Distances are Euclidean in joint space.
    """
    path = np.asarray(path, dtype=np.float64)
    if len(path) < 2:
        return path
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        count = max(1, int(math.ceil(np.linalg.norm(b - a) / resolution)))
        t = np.arange(1, count + 1)[:, None] / count
        out.append(a + t * (b - a))
    return np.vstack(out)


def check_path(world: CollisionWorld, path: np.ndarray, resolution: float,
               attached: bool = True) -> str:
    """
    Return '' when the whole path (W, n) is free, else what is wrong where.

    The path is re-sampled every resolution [rad]; every state must be collision-free and
    inside the joint limits.
    """
    states = interpolate_path(path, resolution)
    inside = world.robot.rows_within_limits(states)
    for index, q in enumerate(states):
        if not inside[index]:
            return f'state {index} is outside the joint limits'
        hit = world.arm_collision(q, attached=attached)
        if hit:
            return f'state {index}: {hit}'
    return ''


def blend_corner(path_over: np.ndarray, path_down: np.ndarray, slow: int,
                 spacing: float = 0.05, samples: int = 8) -> tuple[np.ndarray, int, int]:
    """
    Return the transit and the descent joined by a rounded corner at the top of the descent.

    path_over: (T, n) transit ending where path_down (D, n) begins [rad]; slow: index in
    path_down where its last part (kept exactly) begins. The curve leaves the transit's last
    edge r before its end (r: half the shorter of that edge and the descent above slow, or
    half the edge when there is no descent above slow) and meets the descent at its first
    waypoint at least r below the top (at the top itself when slow is 0), tangent to both: a
    cubic Bezier curve of samples points. The transit's last edge gets points every spacing
    [rad], so that a spline through the result stays close to it.
    Return ((W, n) waypoints, index of the last transit waypoint (before the curve), index of
    path_down[slow]).
    """
    over = np.asarray(path_over, dtype=np.float64)
    down = np.asarray(path_down, dtype=np.float64)
    above = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(down[:slow + 1], axis=0),
                                                            axis=1))])
    edge = float(np.linalg.norm(over[-1] - over[-2])) if len(over) > 1 else 0.0
    r = 0.5 * (min(edge, float(above[-1])) if slow > 0 else edge)
    heading = down[min(len(down) - 1, max(1, slow))] - down[0] if len(down) > 1 else None
    if r <= 1e-6 or heading is None or np.linalg.norm(heading) < 1e-9:
        joined = np.vstack([over, down[1:]])
        return joined, len(over) - 1, len(over) - 1 + slow
    into = (over[-1] - over[-2]) / edge
    entry = over[-1] - r * into
    after = max(1, min(slow, int(np.searchsorted(above, r, side='left')))) if slow > 0 else 0
    goal = down[after]
    if after > 0:
        local = down[after] - down[after - 1]
    else:
        local = heading
    local = local / max(1e-12, float(np.linalg.norm(local)))
    steps = max(1, int(math.ceil((edge - r) / spacing)))
    lead = over[-2] + (np.arange(1, steps + 1)[:, None] / steps) * (entry - over[-2])
    reach = float(np.linalg.norm(goal - entry)) / 3.0
    first, second = entry + reach * into, goal - reach * local
    t = np.arange(1, samples)[:, None] / samples
    curve = ((1 - t) ** 3 * entry + 3 * t * (1 - t) ** 2 * first
             + 3 * t ** 2 * (1 - t) * second + t ** 3 * goal)
    joined = np.vstack([over[:-1], lead, curve, down[after:]])
    top = len(over) - 2 + len(lead)
    slow_at = len(joined) - (len(down) - slow)
    return joined, top, slow_at


class MotionPlanner:
    """
    Plans motions of one RobotModel.

    OMPL objects are built per call and released after it (so that nanobind finds nothing
    leaked at exit).
    """

    def __init__(self, robot: RobotModel, config: MotionConfig = MotionConfig(),
                 ik_config: IkConfig = IkConfig()) -> None:
        """Initialise; see the class docstring."""
        self.robot = robot
        self.config = config
        self.ik_config = ik_config
        levels = {'debug': ou.LogLevel.LOG_DEBUG, 'info': ou.LogLevel.LOG_INFO,
                  'warn': ou.LogLevel.LOG_WARN, 'error': ou.LogLevel.LOG_ERROR,
                  'none': ou.LogLevel.LOG_NONE}
        ou.setLogLevel(levels[config.log_level])

    # -- descent ------------------------------------------------------------------------------

    def descent_height(self, world: CollisionWorld, hull_world: np.ndarray | None) -> float:
        """
        Return how far above the placement the straight descent starts [m].

        hull_world: (V, 3) the held object's hull at the placement (world frame) or None.
        """
        config = self.config
        if hull_world is None or not len(hull_world):
            return config.approach_height
        low = hull_world[:, :2].min(axis=0) - config.approach_margin
        high = hull_world[:, :2].max(axis=0) + config.approach_margin
        centres, sizes = world.obstacle_centers, world.obstacle_sizes
        overlap = np.all((centres[:, :2] + sizes[:, :2] / 2 > low)
                         & (centres[:, :2] - sizes[:, :2] / 2 < high), axis=1)
        bottom = float(hull_world[:, 2].min())
        tops = centres[overlap, 2] + sizes[overlap, 2] / 2
        needed = float(tops.max()) + config.approach_clearance - bottom if len(tops) else 0.0
        return max(config.approach_height, needed)

    def descent(self, world: CollisionWorld, placement_q: np.ndarray,
                rng: np.random.Generator, height: float | None = None,
                ik_config: IkConfig | None = None) -> tuple[np.ndarray | None, str]:
        """
        Return the straight descent onto placement_q: ((W, n) states, '') or (None, reason).

        It starts height [m] (default approach_height) above the placement; ik_config: IK
        settings (default: this planner's). Each step's IK starts from the step below, a
        descent_step away, and is bounded by its iterations: its wall-clock limit is at least
        DESCENT_IK_TIME, so that a busy machine does not make a reachable descent fail.
        """
        robot, config = self.robot, self.config
        base = self.ik_config if ik_config is None else ik_config
        height = config.approach_height if height is None else float(height)
        bottom = robot.tool_pose(placement_q)
        steps = max(1, int(math.ceil(height / config.descent_step)))
        states = [np.asarray(placement_q, dtype=np.float64)]
        ik = IkConfig(time_limit=max(base.time_limit, DESCENT_IK_TIME),
                      max_iterations=base.max_iterations, restarts=0,
                      position_tolerance=base.position_tolerance,
                      orientation_tolerance=base.orientation_tolerance)
        for step in range(1, steps + 1):
            target = bottom.copy()
            target[2, 3] += height * step / steps
            solution = robot.ik(target, states[-1], rng, ik)
            if not solution.success:
                return None, (f'no IK {target[2, 3] - bottom[2, 3]:.3f} m above the placement'
                              f' ({solution.status.value})')
            if np.max(np.abs(solution.q - states[-1])) > config.max_joint_jump:
                return None, 'the arm would flip on the descent'
            states.append(solution.q)
        path = np.array(states[::-1])
        hit = check_path(world, path, config.check_resolution)
        if hit:
            return None, f'descent blocked: {hit}'
        return path, ''

    # -- transit ------------------------------------------------------------------------------

    def transit(self, world: CollisionWorld, start: np.ndarray, goal: np.ndarray,
                planning_time: float, seed: int = 0) -> tuple[np.ndarray | None, str, int]:
        """
        Return ((W, n) path, '', checks) from start to goal, or (None, reason, checks).

        seed > 0: OMPL's generators are seeded with it first, RRTConnect runs for
        config.seeded_iterations per call and the path simplifier until it converges, so that
        the same seed gives the same path whatever the machine's load (OMPL's seed is
        process-wide: two transits planned at the same time share its sequence); the time
        given (planning_time [s], math.inf for none) still ends the attempts.

        Planned against the world padded by config.padding (unless start or goal are not free
        there); the result is not re-checked against the real world (plan() does that).
        """
        robot, config = self.robot, self.config
        if seed > 0:
            seed_ompl(seed)
        padded = world.padded(config.padding)
        if padded is not world and (padded.arm_collision(start) or padded.arm_collision(goal)):
            padded = world
        world = padded
        dof = robot.dof
        space = ob.RealVectorStateSpace(dof)
        bounds = ob.RealVectorBounds(dof)
        for j in range(dof):
            bounds.setLow(j, float(robot.lower[j]))
            bounds.setHigh(j, float(robot.upper[j]))
        space.setBounds(bounds)
        info = ob.SpaceInformation(space)
        checker = _Validity(info, world, dof)
        info.setStateValidityChecker(checker)
        info.setStateValidityCheckingResolution(
            min(1.0, config.resolution / space.getMaximumExtent()))
        info.setup()
        setup = og.SimpleSetup(info)
        start_state, goal_state = space.allocState(), space.allocState()
        for j in range(dof):
            start_state[j] = float(start[j])
            goal_state[j] = float(goal[j])
        if info.checkMotion(start_state, goal_state):
            checks = checker.count
            del checker, info, space, start_state, goal_state, bounds, setup
            return np.array([start, goal], dtype=np.float64), '', checks
        setup.setStartAndGoalStates(start_state, goal_state)
        planner = og.RRTConnect(info)
        if config.range > 0:
            planner.setRange(config.range)
        setup.setPlanner(planner)
        path = None
        reason = ''
        try:
            # Up to transit_attempts calls of planning_time each (OMPL keeps its trees between
            # them), within the time given.
            began = time.perf_counter()
            ends = began + float(planning_time)
            for _ in range(config.transit_attempts):
                left = ends - time.perf_counter()
                if left <= 0:
                    break
                if seed > 0:
                    setup.solve(ob.PlannerTerminationCondition(
                        _iteration_limit(config.seeded_iterations)))
                else:
                    setup.solve(min(float(config.planning_time), left))
                if setup.haveExactSolutionPath():
                    break
            if setup.haveExactSolutionPath():
                solution = setup.getSolutionPath()
                if config.simplify_time > 0 and seed > 0:
                    setup.getPathSimplifier().simplifyMax(solution)
                elif config.simplify_time > 0:
                    setup.simplifySolution(config.simplify_time)
                    solution = setup.getSolutionPath()
                path = np.array([[state[j] for j in range(dof)]
                                 for state in solution.getStates()])
            else:
                reason = (f'RRTConnect found no path in '
                          f'{time.perf_counter() - began:.3f} s')
        finally:
            checks = checker.count
            setup.clear()
            del planner, setup, checker, info, space, start_state, goal_state, bounds
        return path, reason, checks

    # -- all of it ----------------------------------------------------------------------------

    def plan(self, world: CollisionWorld, start: np.ndarray, placement_q: np.ndarray,
             rng: np.random.Generator, deadline: float = math.inf,
             full_shape=None, contact_shape=None, tool_T_object=None,
             hull=None, descent_path: np.ndarray | None = None,
             ik_config: IkConfig | None = None, seed: int = 0) -> MotionResult:
        """
        Plan from start (n,) to placement_q (n,) [rad] before deadline [perf_counter s].

        full_shape / contact_shape: fcl geometry of the held object without / with its contact
        slab cut off, at tool_T_object (4, 4); hull: (V, 3) its vertices in the object frame
        (sets the descent's height); None plans for the bare arm. descent_path: (W, n) a
        descent already checked with the placement (used as it is), or None to compute it.
        seed > 0: seed OMPL with it (see transit).
        """
        config = self.config
        checks_before = world.checks
        start = np.asarray(start, dtype=np.float64)
        world.attach(full_shape, tool_T_object)
        hit = world.arm_collision(start, explain=True)
        if hit:
            return MotionResult(False, f'start configuration in collision: {hit}')
        hull_world = None
        if hull is not None and tool_T_object is not None:
            world_T_object = self.robot.tool_pose(placement_q) @ tool_T_object
            hull_world = np.asarray(hull) @ world_T_object[:3, :3].T + world_T_object[:3, 3]
        height = self.descent_height(world, hull_world)
        planning_time = 0.0
        path_over, path_down = None, None
        # The checked descent first; when RRTConnect finds no way to its top, once more from a
        # descent raised by retry_lift (its top further from the goods, easier to reach).
        first = ''
        for lift in (0.0, config.retry_lift) if config.retry_lift > 0 else (0.0,):
            if lift == 0.0 and descent_path is not None:
                path_down, reason = np.asarray(descent_path, dtype=np.float64), ''
            else:
                world.attach(contact_shape if contact_shape is not None else full_shape,
                             tool_T_object)
                path_down, reason = self.descent(world, placement_q, rng, height + lift,
                                                 ik_config)
                world.attach(full_shape, tool_T_object)
            if path_down is None:
                if lift > 0:
                    first += f'; from {lift:.2f} m higher: {reason}'
                    break
                return MotionResult(False, reason, checks=world.checks - checks_before)
            hit = world.arm_collision(path_down[0], explain=True)
            if hit:
                if lift > 0:
                    first += f'; from {lift:.2f} m higher the top is in collision'
                    break
                return MotionResult(False, f'top of the descent in collision: {hit}',
                                    checks=world.checks - checks_before)
            remaining = deadline - time.perf_counter() - config.retime_reserve
            # Seeded calls end by their iteration count; only the request's deadline cuts them,
            # so that a loaded machine does not skip an attempt that an idle one makes.
            budget = remaining if seed > 0 else min(
                config.planning_time * config.transit_attempts, remaining)
            if budget <= 0:
                if lift > 0:
                    first += '; no time left to try from higher'
                    break
                return MotionResult(False, 'no time left for motion planning',
                                    checks=world.checks - checks_before)
            began = time.perf_counter()
            path_over, why, _ = self.transit(world, start, path_down[0], budget, seed)
            planning_time += time.perf_counter() - began
            if path_over is not None:
                break
            first = why if lift == 0.0 else f'{first}; from {lift:.2f} m higher: {why}'
        if path_over is None:
            return MotionResult(False, first, planning_time=planning_time,
                                checks=world.checks - checks_before)
        hit = check_path(world, path_over, config.check_resolution)
        if hit:
            return MotionResult(False, f'simplified path invalid: {hit}',
                                planning_time=planning_time,
                                checks=world.checks - checks_before)
        try:
            trajectory, _ = self.retime(world, path_over, path_down, contact_shape,
                                        tool_T_object)
        except InputError as err:
            return MotionResult(False, f'no retiming within the limits: {err}',
                                planning_time=planning_time,
                                checks=world.checks - checks_before)
        path = np.vstack([path_over, path_down[1:]])
        return MotionResult(True, '', path, trajectory, planning_time,
                            world.checks - checks_before, len(path_over) - 1)

    def retime(self, world: CollisionWorld, path_over: np.ndarray, path_down: np.ndarray,
               contact_shape=None, tool_T_object=None) -> tuple[JointTrajectory, bool]:
        """
        Return the time-optimal trajectory along transit then descent, and whether it is smooth.

        Within the joint limits, the tool within descent_speed over the last approach_height.
        First choice: one spline through every waypoint, the arm stopping only at the
        placement (the transit blends into the descent, which slows to descent_speed without a
        stop). It is used when it is free (checked every check_resolution: the transit's part
        with the held object, the descent's with the contact shape) and keeps the tool within
        blend_tolerance of the straight descent's vertical line. Else the arm stops 5 cm above
        the placement, then also at the top of the descent, then also at every waypoint of a
        part whose spline touches an obstacle (straight, checked edges).
        """
        config = self.config
        robot = self.robot
        tools = np.array([robot.tool_pose(q)[:3, 3] for q in path_down])
        heights = tools[:, 2] - tools[-1, 2]
        slow = int(np.flatnonzero(heights <= config.approach_height + 1e-6)[0])
        upper, lower = path_down[:slow + 1], path_down[slow:]
        joint = np.linalg.norm(np.diff(lower, axis=0), axis=1)
        tool = np.linalg.norm(np.diff(tools[slow:], axis=0), axis=1)
        ratio = float(np.max(tool[joint > 1e-12] / joint[joint > 1e-12])) if np.any(
            joint > 1e-12) else 0.0
        descent_rate = config.descent_speed / ratio if ratio > 0 else 0.0
        line = tools[-1, :2]

        def free(waypoints: np.ndarray, parts=(), ends: str = 'clamped') -> bool:
            """
            Check the spline through waypoints every check_resolution.

            parts: (last waypoint index, shape or None for the held object, must stay on the
            descent's vertical line) of consecutive pieces; none: one piece, as held.
            """
            spline = segment_spline(waypoints, ends) if len(waypoints) > 2 else None
            if spline is None:
                return True
            low, high = spline.path_interval
            count = max(2, int(math.ceil((high - low) / config.check_resolution)) + 1)
            s = np.linspace(low, high, count)
            states = np.asarray(spline(s))
            lengths = np.concatenate([[0.0], np.cumsum(np.linalg.norm(
                np.diff(waypoints, axis=0), axis=1))])
            held = world.held()
            begin = 0
            try:
                for last, shape, on_line in parts or ((len(waypoints) - 1, None, False),):
                    end = min(count, int(np.searchsorted(s, lengths[last], side='right')) + 1)
                    piece = states[begin:end]
                    begin = max(begin, end - 1)
                    if not len(piece):
                        continue
                    if on_line and np.max(np.linalg.norm(np.array(
                            [robot.tool_pose(q)[:2, 3] for q in piece]) - line, axis=1)) > (
                                config.blend_tolerance):
                        return False
                    world.attach(*(held if shape is None else (shape, tool_T_object)))
                    if check_path(world, piece, config.check_resolution):
                        return False
                return True
            finally:
                world.attach(*held)

        robot_names, limits = robot.joint_names, robot.velocity_limits
        top = len(path_over) - 1
        contact = contact_shape if tool_T_object is not None else None
        # The transit as held, the upper descent with the whole object (it may leave the
        # vertical line), the last approach_height with the contact shape on the line.
        if config.blend:
            whole, top_at, slow_at = blend_corner(path_over, path_down, slow)
            pieces = ((top_at, None, False), (slow_at, None, False),
                      (len(whole) - 1, contact, True))
            if free(whole, pieces, 'natural'):
                # Never slower than stopping on the way (it drops two stops and a corner).
                try:
                    return time_parameterise([whole], robot_names, limits, config.timing,
                                             path_speeds=[descent_rate], slow_from=[slow_at],
                                             ends='natural'), True
                except InputError:
                    pass  # no parameterisation within the limits: stop on the way instead
        above = np.vstack([path_over, upper[1:]])
        if config.blend and len(upper) > 1 and free(above, ((top, None, False),
                                                            (len(above) - 1, None, False))):
            first = [above]
        else:
            first = [path_over] if free(path_over) else corner_stops([path_over])
            if len(upper) > 1:
                first += ([upper] if free(upper, ((len(upper) - 1, contact, False),))
                          else corner_stops([upper]))
        last = ([lower] if free(lower, ((len(lower) - 1, contact, False),))
                else corner_stops([lower]))
        smooth = len(first) <= 2 and len(last) == 1
        segments = first + last
        speeds = [0.0] * len(first) + [descent_rate] * len(last)
        trajectory = time_parameterise(segments, robot_names, limits, config.timing,
                                       path_speeds=speeds)
        return trajectory, smooth


class _Validity(ob.StateValidityChecker):
    """OMPL state validity from the collision world (joint limits are the space's bounds)."""

    def __init__(self, information, world: CollisionWorld, dof: int) -> None:
        """Initialise; see the class docstring."""
        super().__init__(information)
        self.count = 0
        self.world = world
        self.q = np.zeros(dof)
        self.dof = dof

    def isValid(self, state) -> bool:  # noqa: N802 - OMPL's name
        """Return True when the arm (and what it holds) is collision-free at state."""
        self.count += 1
        q = self.q
        for j in range(self.dof):
            q[j] = state[j]
        try:
            return self.world.arm_collision(q) == ''
        except Exception:  # noqa: BLE001 - an exception must not cross into OMPL
            return False
