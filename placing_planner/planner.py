# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The placement planner: a Scene and a PlaceRequest -> a PlaceResult.

1. Validate the request (object by catalog name or box size, grasp, budget, candidates).
2. Build (once per scene) the collision world and the support cloud's bucket grid.
3. Search placements until the search's share of the budget is spent: the Monte Carlo tree
   search (benchmarks hand the planner another Searcher: placing_eval.planner.baselines).
   Deadline mode (rollout_budget 0) is anytime: it returns the best placement found when the
   budget runs out, so the answer may change with the machine's load. Rollout mode
   (rollout_budget > 0) stops after that many checked placements and never looks at the clock
   during the search or when it picks the candidates to plan a motion for (IK is bounded by
   iterations only): the same seed, scene and request give
   the same placements and status, and the same trajectory (OMPL is seeded from the seed)
   when RRTConnect finds its path within its seeded_iterations.
4. Rank the distinct feasible placements; plan the arm motion to the best one, falling back to
   the next ones when no motion is found.

Endings: NO_PLACEMENT only when the search refuted every cell of its lattice (every region x
cell_step grid cell x yaw cell) or pruned it by the objective bound; a search stopped earlier
answers TIMEOUT with the share of the cells it searched. A feasible placement's approach and
descent are checked with it, so NO_MOTION means that the transit planner (OMPL) found no path.
An unexpected exception or a scene in another frame answers INTERNAL_ERROR.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
import math
import pathlib
import time
from typing import Callable

import numpy as np
from placing_common.cell import Cell
from placing_common.geometry import Pose
from placing_common.place import (JointTrajectory, PlacementCandidate, PlaceRequest,
                                  PlaceResult, PlaceStatus, PlanningStatistics)
from placing_common.resources import config_file
from placing_common.scene import Scene
from placing_planner.catalog import DEFAULT_CATALOG_FILE, load_catalog
from placing_planner.collision import ArmShapes, CollisionConfig, CollisionWorld
from placing_planner.errors import ConfigError, InputError
from placing_planner.kernels import load_kernels
from placing_planner.mcts import MctsConfig, run_mcts
from placing_planner.motion import check_path, MotionConfig, MotionPlanner
from placing_planner.object_model import box_object, MAX_OBJECT_EDGE, ObjectModel
from placing_planner.objective import make_objective, ObjectiveConfig
from placing_planner.outcome import Found, SearchOutcome
from placing_planner.placement import PlacementConfig, PlacementEvaluator, PlacementProblem
from placing_planner.robot import IkConfig, RobotConfig, RobotModel
from placing_planner.search_tree import Lattice, SearchSpace, SearchTreeConfig
from placing_planner.support import SupportChecker, SupportConfig
from placing_planner.surface import surface_points
from placing_planner.timing import TimingConfig
from placing_planner.validation import check_int, check_number, config_from_mapping
from placing_planner.wrist_turns import allowed_turns, last_joint_rolls_tool, nearest_turn, \
    object_half_turn_symmetric, turned_pose, turned_states
import yaml

__all__ = ['PlannerConfig', 'PlacementPlanner', 'load_planner_config', 'Searcher',
           'DEFAULT_PLANNER_FILE', 'MAX_TIME_BUDGET', 'MAX_CANDIDATES']

# A placement search: (scene, evaluator, deadline [perf_counter s], rng, wanted, started
# [perf_counter s, where its times count from]) -> outcome. The planner runs the tree search;
# benchmarks hand it another one (placing_eval's baselines).
Searcher = Callable[[Scene, PlacementEvaluator, float, np.random.Generator, int, float],
                    SearchOutcome]
MAX_TIME_BUDGET = 600.0
MAX_CANDIDATES = 100
DEFAULT_PLANNER_FILE = config_file('planner.yaml')
_SECTIONS = {'robot': RobotConfig, 'ik': IkConfig, 'collision': CollisionConfig,
             'support': SupportConfig, 'placement': PlacementConfig, 'tree': SearchTreeConfig,
             'mcts': MctsConfig, 'objective': ObjectiveConfig, 'motion': MotionConfig}


@dataclass(frozen=True)
class PlannerConfig:
    """
    All of the planner's settings; see each section's dataclass for its fields and units.

    motion_fraction: share of a request's budget kept for motion
    planning [1], at most max_motion_time [s]; max_motion_attempts: candidates tried for a
    motion [1]; candidate_separation: two candidates on one region must be this far apart [m];
    motion_tie: the placements whose objective lies within this of the best one's (m for the
    lowest objective: 0.5 mm, below the sensor's noise) are tried in the order of the arm's
    move to them, quickest first (a lower bound from the joint speed limits) [objective];
    default_mass: mass of a box given by its size [kg]; rollout_budget: 0 for deadline mode
    (anytime), else the search checks this many placements whatever the clock says and the
    answer is deterministic for a seed [1]; deterministic_ik_time: IK's time limit in rollout
    mode, high enough that only its iteration count binds [s];
    catalog: objects file ('' = the package's config/objects.yaml).
    """

    robot: RobotConfig = field(default_factory=RobotConfig)
    ik: IkConfig = field(default_factory=IkConfig)
    collision: CollisionConfig = field(default_factory=CollisionConfig)
    support: SupportConfig = field(default_factory=SupportConfig)
    placement: PlacementConfig = field(default_factory=PlacementConfig)
    tree: SearchTreeConfig = field(default_factory=SearchTreeConfig)
    mcts: MctsConfig = field(default_factory=MctsConfig)
    objective: ObjectiveConfig = field(default_factory=ObjectiveConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    motion_fraction: float = 0.3
    max_motion_time: float = 5.0
    max_motion_attempts: int = 3
    candidate_separation: float = 0.02
    motion_tie: float = 0.0005
    default_mass: float = 1.0
    rollout_budget: int = 0
    deterministic_ik_time: float = 1.0
    catalog: str = ''

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'motion_fraction',
                           check_number('motion_fraction', self.motion_fraction, 0.0, 0.9))
        object.__setattr__(self, 'max_motion_time', check_number(
            'max_motion_time', self.max_motion_time, 0.0, MAX_TIME_BUDGET))
        object.__setattr__(self, 'max_motion_attempts',
                           check_int('max_motion_attempts', self.max_motion_attempts, 1, 100))
        object.__setattr__(self, 'candidate_separation', check_number(
            'candidate_separation', self.candidate_separation, 0.0, 1.0))
        object.__setattr__(self, 'motion_tie',
                           check_number('motion_tie', self.motion_tie, 0.0, 1.0))
        object.__setattr__(self, 'default_mass', check_number(
            'default_mass', self.default_mass, 0.0, 1000.0, low_open=True))
        object.__setattr__(self, 'rollout_budget',
                           check_int('rollout_budget', self.rollout_budget, 0))
        object.__setattr__(self, 'deterministic_ik_time', check_number(
            'deterministic_ik_time', self.deterministic_ik_time, 0.0, 60.0, low_open=True))

    @classmethod
    def from_mapping(cls, data: dict | None) -> PlannerConfig:
        """Build from {section: {field: value}, method: ..., ...} (see config/planner.yaml)."""
        data = dict(data or {})
        values = {}
        for name, section in _SECTIONS.items():
            if name in data:
                entry = dict(data.pop(name) or {})
                if name == 'motion' and isinstance(entry.get('timing'), dict):
                    entry['timing'] = config_from_mapping(TimingConfig, entry['timing'],
                                                          'motion.timing')
                values[name] = config_from_mapping(section, entry, name)
        plain = {f.name for f in fields(cls)} - set(_SECTIONS)
        unknown = sorted(set(data) - plain)
        if unknown:
            raise ConfigError(f'planner config: unknown keys {unknown}; known: '
                              f'{sorted(plain | set(_SECTIONS))}')
        return cls(**values, **data)


def load_planner_config(path: str | pathlib.Path = DEFAULT_PLANNER_FILE) -> PlannerConfig:
    """Read a planner config file (see config/planner.yaml)."""
    try:
        with open(path, encoding='utf-8') as stream:
            data = yaml.safe_load(stream) or {}
    except (OSError, yaml.YAMLError) as err:
        raise ConfigError(f'cannot read {path}: {err}') from err
    return PlannerConfig.from_mapping(data.get('planner', data))


class _SceneData:
    """What is built once per scene: the collision world and the support checker."""

    def __init__(self, scene: Scene, world: CollisionWorld, support: SupportChecker) -> None:
        """Initialise; see the class docstring."""
        self.scene = scene
        self.world = world
        self.support = support


class PlacementPlanner:
    """
    Plans placements in the given cell; build once, call plan() per request.

    Not thread-safe: one request at a time.
    """

    def __init__(self, config: PlannerConfig = PlannerConfig(), cell: Cell = Cell(),
                 catalog: dict | None = None) -> None:
        """Initialise; see the class docstring."""
        self.config = config
        self.cell = cell
        self.robot = RobotModel(config.robot, cell.robot_base)
        self.shapes = ArmShapes(self.robot)
        load_kernels()
        self.motion = MotionPlanner(self.robot, config.motion, config.ik)
        self._rolls_tool = config.motion.wrist_turns and last_joint_rolls_tool(
            self.robot.tool_pose, np.stack([self.robot.preplace,
                                            (self.robot.lower + self.robot.upper) / 2]))
        if catalog is None:
            catalog = load_catalog(config.catalog or DEFAULT_CATALOG_FILE,
                                   config.support.com_margin)
        self.catalog = dict(catalog)
        self.searcher: Searcher | None = None
        self._scene_data = None

    # -- per scene ----------------------------------------------------------------------------

    def scene_data(self, scene: Scene) -> _SceneData:
        """Return the collision world and support checker of scene (cached for the last one)."""
        if self._scene_data is None or self._scene_data.scene is not scene:
            world = CollisionWorld(self.robot, self.shapes, scene.obstacle_centers,
                                   scene.obstacle_sizes, self.cell.container,
                                   self.config.collision)
            support = surface_points(scene.support_points, scene.regions,
                                     self.config.support.smoothing)
            self._scene_data = _SceneData(scene, world, SupportChecker(support,
                                                                       self.config.support))
        return self._scene_data

    # -- the request --------------------------------------------------------------------------

    def object_for(self, request: PlaceRequest) -> ObjectModel:
        """Return the request's object (catalog name or box size); InputError if invalid."""
        if request.object_name:
            if request.object_name not in self.catalog:
                raise InputError(f'unknown object {request.object_name!r}; the catalog has '
                                 f'{sorted(self.catalog)}')
            return self.catalog[request.object_name]
        size = np.asarray(request.object_size, dtype=np.float64)
        if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
            raise InputError(f'object_size must be three positive finite lengths [m], got '
                             f'{size.tolist()}')
        if np.any(size > MAX_OBJECT_EDGE):
            raise InputError(f'object_size {size.tolist()} m: edges above {MAX_OBJECT_EDGE} m '
                             'are not plausible')
        return box_object(size, self.config.default_mass, None, 'box',
                          self.config.support.com_margin)

    def _validate(self, request: PlaceRequest, world: CollisionWorld
                  ) -> tuple[PlacementProblem, int]:
        budget = request.time_budget
        if not math.isfinite(budget) or budget <= 0 or budget > MAX_TIME_BUDGET:
            raise InputError(f'time_budget must be in (0, {MAX_TIME_BUDGET:.0f}] s, got {budget}')
        wanted = request.max_candidates or 1
        if not 1 <= wanted <= MAX_CANDIDATES:
            raise InputError(f'max_candidates must be in [0, {MAX_CANDIDATES}], got '
                             f'{request.max_candidates}')
        model = self.object_for(request)
        if model.mass > self.robot.max_object_mass:
            tool = self.config.robot.tool
            less = f" less the tool's {tool.mass:g} kg" if tool is not None and tool.mass else ''
            raise InputError(f'the object {model.name!r} weighs {model.mass:g} kg, more than the '
                             f'{self.robot.max_object_mass:g} kg the robot can carry (payload '
                             f'{self.config.robot.payload:g} kg{less})')
        problem = PlacementProblem(model, request.grasp, self.config.placement)
        if world.hand_overlaps(problem.full_shape, problem.tool_T_object):
            raise InputError('the grasp puts the object through the gripper: it overlaps the '
                             'hand; move it along the tool z axis (e.g. placing_planner.'
                             'object_model.top_grasp)')
        return problem, wanted

    # -- planning -----------------------------------------------------------------------------

    def plan(self, scene: Scene, request: PlaceRequest, rng: np.random.Generator) -> PlaceResult:
        """
        Answer one request for scene; never raises.

        Bad requests get INVALID_REQUEST, a fault of the planner (an exception, a scene in
        another frame) INTERNAL_ERROR.
        """
        started = time.perf_counter()
        frame = self.cell.world_frame
        stamp = getattr(scene, 'stamp_ns', 0)
        if scene.frame_id and scene.frame_id != frame:
            return PlaceResult(PlaceStatus.INTERNAL_ERROR, f'frame mismatch: the scene is in '
                               f'frame {scene.frame_id!r}, the planner works in {frame!r} '
                               '(perception and planner disagree on the world frame)',
                               frame, stamp)
        try:
            return self._plan(scene, request, rng, started)
        except Exception as err:  # noqa: B902 - any fault gets its own status, not a crash
            return PlaceResult(PlaceStatus.INTERNAL_ERROR,
                               f'internal error: {type(err).__name__}: {err}', frame, stamp,
                               statistics=PlanningStatistics(total_time=_since(started)))

    def _plan(self, scene: Scene, request: PlaceRequest, rng: np.random.Generator,
              started: float) -> PlaceResult:
        data = self.scene_data(scene)
        refused = self._refusal(scene, request, data, started)
        if isinstance(refused, PlaceResult):
            return refused
        problem, wanted = refused
        deadline = started + request.time_budget
        motion_reserve = min(self.config.motion_fraction * request.time_budget,
                             self.config.max_motion_time)
        checks_before, support_before = data.world.checks, data.support.checks
        search_deadline = (math.inf if self.config.rollout_budget
                           else deadline - motion_reserve)
        outcome, evaluator = self.search(scene, problem, rng, search_deadline, wanted=wanted)
        ranked = self.rank(outcome.feasible, problem)
        counts = {'rollouts': outcome.rollouts,
                  'ik_calls': evaluator.ik_calls + evaluator.approach_checks,
                  'support_checks': data.support.checks - support_before,
                  'feasible_placements': len(outcome.feasible),
                  'search_time': outcome.elapsed}
        if not ranked:
            stats = PlanningStatistics(total_time=_since(started),
                                       collision_checks=data.world.checks - checks_before,
                                       **counts)
            return self._nothing_found(outcome, scene.stamp_ns, stats)
        motion_began = time.perf_counter()
        chosen, trajectory, reasons, timed_out, tried = self._motion(data, problem, ranked,
                                                                     deadline, rng)
        stats = PlanningStatistics(
            time_to_first_feasible=outcome.first.time if outcome.first else -1.0,
            time_to_best=(ranked[chosen] if chosen is not None else ranked[0]).time,
            motion_time=_since(motion_began), total_time=_since(started),
            collision_checks=data.world.checks - checks_before, **counts)
        return self._answer(outcome, ranked, chosen, trajectory, reasons, timed_out, tried,
                            wanted, scene.stamp_ns, stats)

    def _refusal(self, scene: Scene, request: PlaceRequest, data: _SceneData,
                 started: float) -> PlaceResult | tuple:
        """Return the answer to a request that cannot be searched, else (problem, wanted)."""
        frame, stamp = self.cell.world_frame, scene.stamp_ns
        try:
            problem, wanted = self._validate(request, data.world)
        except InputError as err:
            return PlaceResult(PlaceStatus.INVALID_REQUEST, str(err), frame, stamp,
                               statistics=PlanningStatistics(total_time=_since(started)))
        data.world.attach(problem.full_shape, problem.tool_T_object)
        start_hit = data.world.arm_collision(self.robot.preplace, explain=True)
        if start_hit:
            return PlaceResult(PlaceStatus.NO_MOTION, 'the pre-place configuration is in '
                               f'collision: {start_hit}', frame, stamp,
                               statistics=PlanningStatistics(total_time=_since(started)))
        if not scene.regions:
            return PlaceResult(PlaceStatus.NO_PLACEMENT, 'the scene has no horizontal regions',
                               frame, stamp,
                               statistics=PlanningStatistics(total_time=_since(started)))
        return problem, wanted

    def _nothing_found(self, outcome: SearchOutcome, stamp: int,
                       stats: PlanningStatistics) -> PlaceResult:
        """NO_PLACEMENT when the search refuted every cell, else TIMEOUT with the share seen."""
        frame = self.cell.world_frame
        if outcome.stopped == 'exhausted':
            return PlaceResult(PlaceStatus.NO_PLACEMENT,
                               'no feasible placement: every cell of the search space was '
                               f'refuted; {outcome.summary()}', frame, stamp, statistics=stats)
        share = (f'{100 * outcome.coverage:.1f} % of the search space searched'
                 if outcome.coverage >= 0 else 'the search space was not searched through')
        limit = ('the rollout budget ran out' if outcome.stopped == 'rollouts'
                 else 'the budget ran out')
        return PlaceResult(PlaceStatus.TIMEOUT, f'{limit} before a feasible placement was '
                           f'found ({share}): {outcome.summary()}', frame, stamp,
                           statistics=stats)

    def _motion(self, data: _SceneData, problem: PlacementProblem, ranked: list,
                deadline: float, rng: np.random.Generator) -> tuple:
        """
        Plan the motion to the best ranked placements in turn until one succeeds.

        Return (index of the placement reached or None, trajectory, failure reasons, whether
        the budget ran out, indices tried).
        """
        chosen, trajectory, reasons, timed_out = None, JointTrajectory(), [], False
        tried = set()
        attempts = ranked[:self.config.max_motion_attempts]
        # Rollout mode: OMPL is seeded from the request's generator, so the motion repeats too,
        # and no candidate is skipped because a loaded machine spent the budget on the search.
        seed = int(rng.integers(1, 2 ** 31 - 1)) if self.config.rollout_budget else 0
        if self.config.rollout_budget:
            deadline = math.inf
        for index, found in enumerate(attempts):
            now = time.perf_counter()
            if now >= deadline:
                timed_out = True
                break
            tried.add(index)
            found = ranked[index] = self._quickest_turn(data.world, problem, found)
            # Each candidate gets an equal share of what is left, so one hard transit does not
            # use up the time of the next candidates.
            share = now + (deadline - now) / (len(attempts) - index)
            result = self.motion.plan(
                data.world, self.robot.preplace, found.evaluation.q, rng,
                math.inf if self.config.rollout_budget else share,
                problem.full_shape, problem.descent_shape, problem.tool_T_object,
                problem.model.hull, descent_path=found.evaluation.descent,
                ik_config=self._ik_config(), seed=seed)
            if result.success:
                chosen, trajectory = index, result.trajectory
                break
            reasons.append(result.reason)
            timed_out = timed_out or 'no time left' in result.reason or (
                time.perf_counter() >= deadline)
        return chosen, trajectory, reasons, timed_out, tried

    def _quickest_turn(self, world: CollisionWorld, problem: PlacementProblem,
                       found: Found) -> Found:
        """
        Return found, or the same placement with the wrist turned by k pi if that is quicker.

        The turned descent is checked against the world as the descent was (see
        placing_planner.wrist_turns); the placement's pose and yaw follow the turn.
        """
        evaluation = found.evaluation
        if not self._rolls_tool or evaluation.descent is None or len(evaluation.descent) == 0:
            return found
        turns = allowed_turns(True, object_half_turn_symmetric(problem.model.hull,
                                                               problem.tool_T_object))
        robot = self.robot
        k = nearest_turn(robot.preplace, evaluation.descent, turns, robot.velocity_limits,
                         robot.lower, robot.upper)
        if k == 0:
            return found
        descent = turned_states(evaluation.descent, k)
        world.attach(problem.descent_shape, problem.tool_T_object)
        try:
            if check_path(world, descent, self.config.motion.check_resolution):
                return found
        finally:
            world.attach(problem.full_shape, problem.tool_T_object)
        yaw = math.remainder(evaluation.yaw + k * math.pi, 2 * math.pi)
        turned = replace(evaluation, q=turned_states(evaluation.q, k), descent=descent,
                         world_T_object=turned_pose(evaluation.world_T_object,
                                                    problem.tool_T_object, k), yaw=yaw)
        return replace(found, evaluation=turned)

    def _answer(self, outcome: SearchOutcome, ranked: list, chosen: int | None, trajectory,
                reasons: list, timed_out: bool, tried: set, wanted: int, stamp: int,
                stats: PlanningStatistics) -> PlaceResult:
        """SUCCESS with the reached placement first, else NO_MOTION or TIMEOUT with the rest."""
        frame = self.cell.world_frame
        if chosen is None:
            status = PlaceStatus.TIMEOUT if timed_out else PlaceStatus.NO_MOTION
            what = 'the budget ran out' if timed_out else 'no motion found'
            return PlaceResult(status, f'{len(ranked)} placements found, {what}: '
                               + '; '.join(reasons), frame, stamp,
                               candidates=self._candidates(ranked, None, tried, wanted),
                               statistics=stats)
        candidates = self._candidates(ranked, chosen, tried, wanted)
        reason = (f'placed on region {candidates[0].region_id} at objective '
                  f'{candidates[0].objective:.4f}; {outcome.summary()}')
        return PlaceResult(PlaceStatus.SUCCESS, reason, frame, stamp, candidates, trajectory,
                           stats)

    def search(self, scene: Scene, problem: PlacementProblem, rng: np.random.Generator,
               deadline: float, wanted: int = 1, searcher: Searcher | None = None
               ) -> tuple[SearchOutcome, PlacementEvaluator]:
        """
        Search placements until deadline: the given searcher, this planner's, or the tree.

        deadline: time.perf_counter() value [s]; wanted: candidates asked for (the tree search
        may stop once it has them). Every searcher's times (first feasible, best) count from
        this call, the set-up they share (the scene's data, the evaluator) and their own
        included.
        """
        began = time.perf_counter()
        data = self.scene_data(scene)
        objective = make_objective(self.config.objective, data.world.obstacle_centers,
                                   data.world.obstacle_sizes, self.cell.container)
        ik_config = self._ik_config()
        evaluator = PlacementEvaluator(self.robot, data.world, data.support, problem, objective,
                                       scene.regions, ik_config,
                                       approach=self._approach(data.world, problem, ik_config),
                                       approach_margin=self.config.motion.approach_margin)
        searcher = searcher or self.searcher
        if searcher is not None:
            return searcher(scene, evaluator, deadline, rng, wanted, began), evaluator
        tree = self.config.tree
        rollouts = self.config.rollout_budget or self.config.mcts.max_rollouts
        space = SearchSpace(scene.regions, scene.support_points, tree)
        lattice = Lattice(scene.regions, scene.support_points, tree.cell_step,
                          tree.cell_yaws, rng, _sweep_priority(evaluator, scene.regions))
        outcome = run_mcts(space, evaluator, deadline, rng,
                           replace(self.config.mcts, max_rollouts=rollouts), wanted, lattice,
                           began)
        return outcome, evaluator

    def _ik_config(self) -> IkConfig:
        """IK settings of the current mode (rollout mode: bounded by iterations only)."""
        if self.config.rollout_budget:
            return replace(self.config.ik, time_limit=self.config.deterministic_ik_time)
        return self.config.ik

    def _approach(self, world: CollisionWorld, problem: PlacementProblem, ik_config: IkConfig):
        """Return the evaluator's approach check: the straight descent onto a placement."""
        motion = self.motion

        def approach(q: np.ndarray, world_T_object: np.ndarray, rng: np.random.Generator):
            hull = problem.model.hull @ world_T_object[:3, :3].T + world_T_object[:3, 3]
            world.attach(problem.descent_shape, problem.tool_T_object)
            try:
                return motion.descent(world, q, rng, motion.descent_height(world, hull),
                                      ik_config)
            finally:
                world.attach(problem.full_shape, problem.tool_T_object)

        return approach

    def rank(self, feasible: list, problem: PlacementProblem | None = None) -> list:
        """
        Return distinct feasible placements (list of Found), best objective first.

        Two placements are distinct when they stand on different regions or their positions
        are more than candidate_separation apart. Those within motion_tie of the best come
        first in the order of the arm's move to them (_move_bound; problem: the object, for
        its wrist turns, None for full turns only).
        """
        order = sorted(range(len(feasible)),
                       key=lambda i: (-feasible[i].evaluation.objective, i))
        kept = []
        separation = self.config.candidate_separation
        for index in order:
            found = feasible[index]
            position = found.evaluation.world_T_object[:2, 3]
            region = found.evaluation.region_index
            if all(other.evaluation.region_index != region
                   or np.linalg.norm(other.evaluation.world_T_object[:2, 3] - position)
                   > separation for other in kept):
                kept.append(found)
        if not kept:
            return kept
        best = kept[0].evaluation.objective
        tied = sum(found.evaluation.objective >= best - self.config.motion_tie for found in kept)
        turns = allowed_turns(True, problem is not None and object_half_turn_symmetric(
            problem.model.hull, problem.tool_T_object))
        quickest = sorted(range(tied), key=lambda i: (self._move_bound(kept[i], turns), i))
        return [kept[i] for i in quickest] + kept[tied:]

    def _move_bound(self, found: Found, turns: tuple) -> float:
        """
        Return a lower bound of the arm's move from pre-place to a placement's descent [s].

        The slowest joint at its speed limit, the wrist turned as _quickest_turn may turn it
        (turns: the allowed multiples of pi; before the turned descent's collision check).
        """
        robot = self.robot
        descent = found.evaluation.descent
        if descent is None or not len(descent):
            top = np.asarray(found.evaluation.q, dtype=np.float64)
        else:
            top = np.array(descent[0], dtype=np.float64)
            if self._rolls_tool:
                top[-1] += math.pi * nearest_turn(robot.preplace, descent, turns,
                                                  robot.velocity_limits, robot.lower,
                                                  robot.upper)
        return float(np.max(np.abs(top - robot.preplace) / robot.velocity_limits))

    def _candidates(self, ranked: list, chosen: int | None, tried: set, wanted: int) -> tuple:
        """Candidates for the result: the one with a motion first, then untried ones."""
        order = ([chosen] if chosen is not None else []) + [
            i for i in range(len(ranked)) if i != chosen and (i not in tried or chosen is None)]
        out = []
        for index in order[:wanted]:
            evaluation = ranked[index].evaluation
            region = self._region_id(evaluation.region_index)
            out.append(PlacementCandidate(Pose.from_matrix(evaluation.world_T_object),
                                          evaluation.objective, region, evaluation.q))
        return tuple(out)

    def _region_id(self, index: int) -> int:
        scene = self._scene_data.scene if self._scene_data else None
        return int(scene.regions[index].id) if scene is not None else int(index)

    def with_config(self, **changes) -> PlacementPlanner:
        """
        Return a planner with some search settings replaced (for benchmarks).

        It shares this one's robot, motion planner and scene cache, so only mcts, tree,
        objective, ik, support and placement may change.
        """
        if 'robot' in changes or 'motion' in changes or 'collision' in changes:
            raise ConfigError('with_config cannot change robot, motion or collision settings')
        other = object.__new__(PlacementPlanner)
        other.__dict__.update(self.__dict__)
        other.config = replace(self.config, **changes)
        other._scene_data = self._scene_data
        return other

    def with_searcher(self, searcher: Searcher | None) -> PlacementPlanner:
        """Return a planner that searches with searcher (None: the tree search)."""
        other = self.with_config()
        other.searcher = searcher
        return other


def _sweep_priority(evaluator: PlacementEvaluator, regions: tuple) -> np.ndarray:
    """Sweep order of the regions: highest objective bound first, then most points."""
    counts = np.array([len(r.point_indices) for r in regions], dtype=np.float64)
    return evaluator.region_bounds() + 1e-9 * counts / max(1.0, counts.max(initial=0.0))


def _since(start: float) -> float:
    return time.perf_counter() - start
