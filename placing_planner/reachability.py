# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Reachability of the container floor: which floor cells a top-down tool reaches free of collision.

A cell of a regular grid over the container's inner floor (world frame, floor top at z = 0) is
reachable when, for at least one of a few tool yaws, the tool pointing straight down
(tool_down_matrix) at the cell's centre and a given height has an IK solution within the joint
limits whose arm (links and tool, no held object) is free of the container and of itself. The
height is the one of the tool centre point when the catalog's tallest object stands on the
floor in a top grasp: the hardest case for a top-down tool near the walls.

The share counts the cells where an object can stand: those whose centre is at least
wall_margin from the walls (by default the catalog's smallest half base edge, see
object_margin; no object's centre can be closer, and no top-down tool wider than that fits
there whatever the arm). It is the figure the cell's base pose is chosen by (choose_base).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
from placing_common.cell import Container
from placing_common.geometry import Pose
from placing_planner.collision import ArmShapes, CollisionConfig, CollisionWorld
from placing_planner.errors import ConfigError
from placing_planner.robot import IkConfig, RobotConfig, RobotModel, tool_down_matrix
from placing_planner.validation import check_int, check_number

__all__ = ['ReachConfig', 'ReachMap', 'reach_map', 'tool_height', 'object_margin', 'choose_base',
           'BaseChoice']


@dataclass(frozen=True)
class ReachConfig:
    """
    Settings of a reachability map.

    grid_step: spacing of the floor grid [m] (cells are grid_step squares, centres inside
        the walls); yaws: tool yaws tried per cell, evenly spaced in [-pi/2, pi/2) [1] (the
        first one that works counts); seeds: IK starts per yaw beside the previous reachable
        cell's solution and the pre-place configuration, drawn uniformly within the limits
        (another branch of the arm may clear the walls) [1]; ik: the IK of each start;
    wall_margin: cells whose centre is closer than this to a wall are mapped but not counted
        in the share [m] (object_margin of the catalog);
    direct_ik: when set, also map the share of the yaws that this IK (the planner's) solves
        free of collision from the pre-place configuration alone, as the placement search
        does (ReachMap.direct); give it a large time_limit so that the map does not depend
        on the machine's load.
    """

    grid_step: float = 0.02
    yaws: int = 4
    seeds: int = 4
    wall_margin: float = 0.04
    ik: IkConfig = field(default_factory=lambda: IkConfig(
        time_limit=1.0, max_iterations=100, restarts=3))
    direct_ik: IkConfig | None = None

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'grid_step', check_number(
            'grid_step', self.grid_step, 0.001, 0.5))
        object.__setattr__(self, 'yaws', check_int('yaws', self.yaws, 1, 64))
        object.__setattr__(self, 'seeds', check_int('seeds', self.seeds, 0, 1000))
        object.__setattr__(self, 'wall_margin', check_number(
            'wall_margin', self.wall_margin, 0.0, 0.5))
        if not isinstance(self.ik, IkConfig):
            raise ConfigError(f'ik must be an IkConfig, got {self.ik!r}')
        if self.direct_ik is not None and not isinstance(self.direct_ik, IkConfig):
            raise ConfigError(f'direct_ik must be an IkConfig or None, got {self.direct_ik!r}')


@dataclass(frozen=True, eq=False)
class ReachMap:
    """
    A reachability map of the container floor.

    xs (nx,), ys (ny,): cell centres along world x and y [m]; reachable (ny, nx) bool
    (row = y); counted (ny, nx) bool: cells at least wall_margin from the walls; height: tool
    centre point height above the floor [m]; reasons (ny, nx) str: '' for reachable cells,
    else why not ('no IK' or the collision of the last solution); direct (ny, nx) float or
    None: share of the yaws solved by ReachConfig.direct_ik from the pre-place configuration.
    """

    xs: np.ndarray
    ys: np.ndarray
    reachable: np.ndarray
    counted: np.ndarray
    height: float
    reasons: np.ndarray
    direct: np.ndarray | None = None

    @property
    def share(self) -> float:
        """Return the share of reachable cells among the counted ones [1]."""
        if not np.any(self.counted):
            return 0.0
        return float(np.mean(self.reachable[self.counted]))

    @property
    def direct_share(self) -> float | None:
        """Return the mean direct share over the counted cells [1] (None if not mapped)."""
        if self.direct is None or not np.any(self.counted):
            return None
        return float(np.mean(self.direct[self.counted]))

    @property
    def share_all(self) -> float:
        """Return the share of reachable cells of the whole floor grid, walls included [1]."""
        return float(np.mean(self.reachable)) if self.reachable.size else 0.0

    def farthest_x(self) -> float | None:
        """Return the largest x [m] of a reachable cell (None when none is)."""
        columns = np.flatnonzero(np.any(self.reachable, axis=0))
        return float(self.xs[columns[-1]]) if len(columns) else None


def tool_height(catalog: dict, clearance: float = 0.0) -> float:
    """
    Return the tool height above the floor [m] for the catalog's tallest object.

    catalog: {name: ObjectModel}; a top grasp holds the object at its top face's centre, so
    the tool centre point is the object's height (+ clearance [m], the release gap) above the
    floor it stands on.
    """
    if not catalog:
        raise ConfigError('the catalog is empty')
    return max(float(model.size[2]) for model in catalog.values()) + float(clearance)


def object_margin(catalog: dict) -> float:
    """Return the smallest half base edge of the catalog's objects [m] (catalog: {name: model})."""
    if not catalog:
        raise ConfigError('the catalog is empty')
    return min(float(min(model.size[0], model.size[1])) / 2 for model in catalog.values())


def _grid(container: Container, step: float) -> tuple[np.ndarray, np.ndarray]:
    half = np.asarray(container.inner_size, dtype=np.float64) / 2
    axes = []
    for extent in half:
        count = max(1, int(math.floor(2 * extent / step + 1e-9)))
        axes.append((np.arange(count) - (count - 1) / 2) * step)
    return axes[0], axes[1]


def reach_map(robot: RobotModel, shapes: ArmShapes, container: Container, height: float,
              rng: np.random.Generator, config: ReachConfig = ReachConfig(),
              collision: CollisionConfig = CollisionConfig()) -> ReachMap:
    """
    Return the ReachMap of container's floor for robot at tool height [m] above the floor.

    The arm is checked against the container (floor and walls) and itself; its base link
    once (a base inside the container makes every cell unreachable). rng draws the IK's
    random restarts.
    """
    world = CollisionWorld(robot, shapes, np.zeros((0, 3)), np.zeros((0, 3)), container,
                           collision)
    xs, ys = _grid(container, config.grid_step)
    reachable = np.zeros((len(ys), len(xs)), dtype=bool)
    reasons = np.full((len(ys), len(xs)), '', dtype=object)
    half = np.asarray(container.inner_size, dtype=np.float64) / 2 - config.wall_margin
    counted = ((np.abs(xs)[None, :] <= half[0] + 1e-9) & (np.abs(ys)[:, None] <= half[1] + 1e-9))
    yaws = -math.pi / 2 + math.pi * np.arange(config.yaws) / config.yaws
    if world.base_collides:
        reasons[:] = 'the base hits the container'
        return ReachMap(xs, ys, reachable, counted, float(height), reasons)
    last = robot.preplace
    for row, y in enumerate(ys):
        # Boustrophedon order: the previous cell's solution is a neighbour's.
        columns = range(len(xs)) if row % 2 == 0 else range(len(xs) - 1, -1, -1)
        for column in columns:
            why = 'no IK'
            for yaw in yaws:
                target = tool_down_matrix((xs[column], y, height), float(yaw))
                for start in range(config.seeds + 2):
                    seed = ((last, robot.preplace)[start] if start < 2
                            else rng.uniform(robot.lower, robot.upper))
                    result = robot.ik(target, seed, rng, config.ik)
                    if not result.success:
                        continue
                    hit = world.arm_collision(result.q, attached=False)
                    if not hit:
                        break
                    why = hit
                else:
                    continue
                reachable[row, column] = True
                last = result.q
                why = ''
                break
            reasons[row, column] = why
    direct = None
    if config.direct_ik is not None:
        direct = np.zeros(reachable.shape)
        for row, column in zip(*np.nonzero(reachable)):
            solved = 0
            for yaw in yaws:
                target = tool_down_matrix((xs[column], ys[row], height), float(yaw))
                result = robot.ik(target, robot.preplace, rng, config.direct_ik)
                solved += result.success and not world.arm_collision(result.q, attached=False)
            direct[row, column] = solved / len(yaws)
    return ReachMap(xs, ys, reachable, counted, float(height), reasons, direct)


@dataclass(frozen=True, eq=False)
class BaseChoice:
    """
    The base pose chosen, its reach map at the first height, and every candidate's figures.

    tried: ((pose, ((share, direct share), ...) per height), ...).
    """

    base: Pose
    reach: ReachMap
    tried: tuple


def choose_base(robot_config: RobotConfig, container: Container, candidates, heights,
                rng: np.random.Generator, config: ReachConfig = ReachConfig(),
                collision: CollisionConfig = CollisionConfig()) -> BaseChoice:
    """
    Return the candidate base pose (Pose) whose floor maps have the largest shares.

    heights: tool heights above the floor [m], the deciding one first (e.g. the tallest
    object's, then the lowest object's to break ties). Candidates compare by, height after
    height, the share rounded to a percent, then the direct share (when config maps it);
    a remaining tie goes to the earlier candidate. A candidate whose pre-place configuration
    cannot be solved counts as share 0.
    """
    heights = tuple(float(h) for h in np.atleast_1d(heights))
    best = None
    tried = []
    for base in candidates:
        try:
            robot = RobotModel(robot_config, base)
        except ConfigError:
            tried.append((base, tuple((0.0, None) for _ in heights)))
            continue
        shapes = ArmShapes(robot)
        maps = [reach_map(robot, shapes, container, height, rng, config, collision)
                for height in heights]
        figures = tuple((found.share, found.direct_share) for found in maps)
        tried.append((base, figures))
        key = tuple(v for share, direct in figures for v in (round(share, 2), direct or 0.0))
        if best is None or key > best[2]:
            best = (base, maps[0], key)
    if best is None:
        raise ConfigError('no candidate base pose gives a robot model')
    return BaseChoice(best[0], best[1], tuple(tried))
