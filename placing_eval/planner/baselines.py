# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Baselines with the same checks as the tree search.

Uniform random sampling, an exhaustive grid, and the fine reference: every cell of the tree
search's own lattice (search_tree.Lattice: 1 cm x 2 pi / 32 by default), checked at its centre
(the reference optimum for benchmarks). They are not options of the runtime planner: hand one to
it as a Searcher, `planner.with_searcher(random_searcher())` or
`planner.search(..., searcher=fine_searcher(planner.config.tree))`.

For the motion, the retiming the planner had when issue 13 was filed (`stop_at_every_waypoint`:
the arm stops at every transit waypoint, each piece on a cubic time scaling), so that a
benchmark can time it on the same paths as today's, and `fastest_possible`: a lower bound on the
duration of any retiming of a path within the same limits, which bounds the ratio any retiming
can reach against the filing's.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import time

import numpy as np

from placing_planner.motion import MotionConfig
from placing_planner.outcome import Recorder, SearchOutcome
from placing_planner.placement import PlacementEvaluator
from placing_planner.planner import Searcher
from placing_planner.search_tree import Lattice, SearchTreeConfig
from placing_planner.validation import check_int, check_number

__all__ = ['GridConfig', 'run_random', 'run_grid', 'run_fine', 'random_searcher',
           'grid_searcher', 'fine_searcher', 'stop_at_every_waypoint', 'fastest_possible']


@dataclass(frozen=True)
class GridConfig:
    """step: grid spacing over each region's points [m]; yaw_steps: yaws over [-pi, pi) [1]."""

    step: float = 0.01
    yaw_steps: int = 16

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'step', check_number('step', self.step, 0.0, 1.0,
                                                      low_open=True))
        object.__setattr__(self, 'yaw_steps', check_int('yaw_steps', self.yaw_steps, 1, 4096))


def run_random(regions: tuple, support_points: np.ndarray, evaluator: PlacementEvaluator,
               deadline: float, rng: np.random.Generator, max_rollouts: int = 0,
               improvement_tolerance: float = 1e-4, started: float | None = None
               ) -> SearchOutcome:
    """
    Sample a region (probability by point count), one of its points and a yaw uniformly.

    started: time.perf_counter() value the outcome's times count from (None: now).
    """
    recorder = Recorder('random', improvement_tolerance, started=started)
    points = np.asarray(support_points, dtype=np.float64)
    indices = [np.asarray(r.point_indices, dtype=np.int64) for r in regions]
    counts = np.array([len(i) for i in indices], dtype=np.float64)
    if counts.sum() == 0:
        return recorder.finish('exhausted')
    weights = counts / counts.sum()
    stopped = 'budget'
    while time.perf_counter() < deadline:
        if max_rollouts and recorder.outcome.rollouts >= max_rollouts:
            stopped = 'rollouts'
            break
        region = int(rng.choice(len(indices), p=weights))
        point = points[indices[region][int(rng.integers(len(indices[region])))]]
        yaw = float(rng.uniform(-math.pi, math.pi))
        recorder.record(evaluator.evaluate(region, float(point[0]), float(point[1]), yaw, rng))
    return recorder.finish(stopped)


def grid_positions(points_xy: np.ndarray, step: float) -> np.ndarray:
    """
    Return (G, 2) grid nodes (spacing step [m]) near the points points_xy (M, 2).

    A node is kept when a point lies within half a step of it.
    """
    cells = np.unique(np.round(points_xy / step).astype(np.int64), axis=0)
    return cells.astype(np.float64) * step


def run_grid(regions: tuple, support_points: np.ndarray, evaluator: PlacementEvaluator,
             rng: np.random.Generator, config: GridConfig = GridConfig(),
             deadline: float = math.inf, improvement_tolerance: float = 1e-4,
             started: float | None = None) -> SearchOutcome:
    """Check every grid position of every region at every grid yaw (until the deadline)."""
    recorder = Recorder('grid', improvement_tolerance, started=started)
    points = np.asarray(support_points, dtype=np.float64)
    yaws = -math.pi + 2 * math.pi * np.arange(config.yaw_steps) / config.yaw_steps
    for region_index, region in enumerate(regions):
        ids = np.asarray(region.point_indices, dtype=np.int64)
        if not len(ids):
            continue
        for x, y in grid_positions(points[ids, :2], config.step):
            for yaw in yaws:
                if time.perf_counter() >= deadline:
                    return recorder.finish('budget')
                recorder.record(evaluator.evaluate(region_index, float(x), float(y),
                                                   float(yaw), rng))
    return recorder.finish('exhausted')


def run_fine(lattice: Lattice, evaluator: PlacementEvaluator, rng: np.random.Generator,
             deadline: float = math.inf, improvement_tolerance: float = 1e-4,
             chunk: int = 512, started: float | None = None) -> SearchOutcome:
    """Screen every open cell of lattice at its centre and check each survivor exactly."""
    recorder = Recorder('fine', improvement_tolerance, started=started)
    while True:
        region, cells, xs, ys, yaws = lattice.next_open(chunk)
        if region < 0:
            break
        codes = evaluator.screen(region, xs, ys, yaws)
        recorder.record_screened(codes)
        for index in np.flatnonzero(codes == 0):
            if time.perf_counter() >= deadline:
                outcome = recorder.finish('budget')
                outcome.coverage, outcome.cells = lattice.covered(), lattice.size
                return outcome
            evaluation = evaluator.evaluate(region, float(xs[index]), float(ys[index]),
                                            float(yaws[index]), rng, screen=False)
            recorder.record(evaluation)
            lattice.mark(int(cells[index]),
                         Lattice.FEASIBLE if evaluation.feasible else Lattice.REFUTED)
        lattice.refute(cells[codes > 0])
    outcome = recorder.finish('exhausted')
    outcome.coverage, outcome.cells = lattice.covered(), lattice.size
    return outcome


def random_searcher(max_rollouts: int = 0, improvement_tolerance: float = 1e-4) -> Searcher:
    """Return uniform random sampling as a placing_planner.planner.Searcher."""
    def search(scene, evaluator, deadline, rng, wanted, started=None):
        return run_random(scene.regions, scene.support_points, evaluator, deadline, rng,
                          max_rollouts, improvement_tolerance, started)
    return search


def grid_searcher(config: GridConfig = GridConfig(),
                  improvement_tolerance: float = 1e-4) -> Searcher:
    """Return the exhaustive grid as a placing_planner.planner.Searcher."""
    def search(scene, evaluator, deadline, rng, wanted, started=None):
        return run_grid(scene.regions, scene.support_points, evaluator, rng, config, deadline,
                        improvement_tolerance, started)
    return search


def fine_searcher(tree: SearchTreeConfig = SearchTreeConfig(),
                  improvement_tolerance: float = 1e-4) -> Searcher:
    """Return the fine reference (every lattice cell of the tree's resolution) as a Searcher."""
    def search(scene, evaluator, deadline, rng, wanted, started=None):
        lattice = Lattice(scene.regions, scene.support_points, tree.cell_step, tree.cell_yaws,
                          rng, evaluator.region_bounds())
        return run_fine(lattice, evaluator, rng, deadline, improvement_tolerance,
                        started=started)
    return search


def _cubic_scaling_duration(waypoints: np.ndarray, velocity: np.ndarray,
                            acceleration: np.ndarray, minimum: float) -> float:
    """
    Return the duration [s] of one piece on s(t) = 3 (t/T)^2 - 2 (t/T)^3 of its arc length.

    waypoints: (W, n) [rad]; the scaling's peak rate is 1.5 / T and peak acceleration 6 / T^2,
    so T is the shortest that keeps every joint's largest |dq/ds| within velocity (n,)
    [rad/s] and acceleration (n,) [rad/s^2], and at least minimum [s].
    """
    steps = np.diff(waypoints, axis=0)
    lengths = np.linalg.norm(steps, axis=1)
    total = float(lengths.sum())
    if total <= 1e-12:
        return 0.0
    keep = lengths > 1e-12
    rate = np.max(np.abs(steps[keep]) / lengths[keep, None], axis=0) * total
    duration = max(float(np.max(1.5 * rate / velocity)),
                   float(np.max(np.sqrt(6.0 * rate / acceleration))))
    return max(duration, minimum)


def _scaled_limits(velocity_limits: np.ndarray, config: MotionConfig) -> tuple:
    """
    Return the (n,) velocity [rad/s] and acceleration [rad/s^2] limits, scaled by config.timing.

    Without acceleration limits in the config, 4 x the velocity limits [1/s].
    """
    timing = config.timing
    limits = np.asarray(velocity_limits, dtype=np.float64)
    acceleration = (np.asarray(timing.acceleration_limits, dtype=np.float64)
                    if timing.acceleration_limits else 4.0 * limits)
    return limits * timing.velocity_scale, acceleration * timing.acceleration_scale


def stop_at_every_waypoint(path: np.ndarray, descent_index: int, tool_positions: np.ndarray,
                           velocity_limits: np.ndarray, config: MotionConfig) -> float:
    """
    Return the duration [s] of the retiming of the filing of issue 13 along a planned path.

    path: (W, n) transit then descent [rad] (MotionResult.path), the descent from
    descent_index on; tool_positions: (W, 3) the tool's along it [m]. As placing_planner.timing
    did then: every transit edge is one piece and the descent another, the arm stopping
    between them; the descent lasts at least 1.5 x its height / descent_speed (its tool speed
    limit at the cubic scaling's peak). The scaled limits are config.timing's, as today's
    retiming uses (no acceleration limits there: 4 x the velocity limits [1/s]).
    """
    path = np.asarray(path, dtype=np.float64)
    velocity, acceleration = _scaled_limits(velocity_limits, config)
    over, down = path[:descent_index + 1], path[descent_index:]
    pieces = [np.array([a, b]) for a, b in zip(over[:-1], over[1:])]
    height = float(np.linalg.norm(tool_positions[descent_index] - tool_positions[-1]))
    minimums = [0.0] * len(pieces) + [1.5 * height / config.descent_speed]
    pieces.append(down)
    return float(sum(_cubic_scaling_duration(piece, velocity, acceleration, minimum)
                     for piece, minimum in zip(pieces, minimums)))


def _from_rest(distance: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
               arrival: np.ndarray) -> np.ndarray:
    """
    Return (n,) the least time [s] to move each joint by distance (n,) [rad] from rest.

    Within velocity [rad/s] and acceleration [rad/s^2], arriving at a speed of at most
    arrival (n,) [rad/s] (0: at rest; at least velocity: free).
    """
    arrival = np.minimum(arrival, velocity)
    # Only accelerating reaches at most this speed over the distance.
    direct = np.sqrt(2.0 * acceleration * distance)
    # Else accelerate to a peak, brake to the arrival speed, cruising at the limit if needed.
    peak = np.minimum(np.sqrt(acceleration * distance + arrival ** 2 / 2.0), velocity)
    ramps = (2.0 * peak ** 2 - arrival ** 2) / (2.0 * acceleration)
    braked = (2.0 * peak - arrival) / acceleration + np.maximum(0.0, distance - ramps) / velocity
    return np.where(direct <= arrival, direct / acceleration, braked)


def fastest_possible(path: np.ndarray, descent_index: int, tool_positions: np.ndarray,
                     velocity_limits: np.ndarray, config: MotionConfig) -> float:
    """
    Return a lower bound [s] on the duration of any retiming of a planned path.

    path: (W, n) transit then descent [rad] (MotionResult.path), the descent from
    descent_index on; tool_positions: (W, 3) the tool's along it [m]. Any time
    parameterisation of this polyline from rest to rest within config.timing's scaled limits
    moves every joint j by at least its total variation sum |dq_j| and keeps the tool within
    descent_speed over the descent's last approach_height, where joint j then moves at most
    descent_speed x |dq_j| / |dx| of that part's edges. So it lasts at least the longer of
    (a) the slowest joint's rest-to-rest time over its total variation and (b) the slowest
    joint's time from rest over its variation down to where the last approach_height begins,
    arriving there that slowly, plus the tool's path over that height at descent_speed. A
    spline that cuts the polyline's corners moves a little less than it.
    """
    path = np.asarray(path, dtype=np.float64)
    velocity, acceleration = _scaled_limits(velocity_limits, config)
    tools = np.asarray(tool_positions, dtype=np.float64)
    heights = tools[descent_index:, 2] - tools[-1, 2]
    slow = descent_index + int(np.flatnonzero(heights <= config.approach_height + 1e-6)[0])
    steps = np.abs(np.diff(path, axis=0))
    tool_steps = np.linalg.norm(np.diff(tools, axis=0), axis=1)
    zero = np.zeros(path.shape[1])
    whole = float(np.max(_from_rest(steps.sum(axis=0), velocity, acceleration, zero)))
    moving = slow + np.flatnonzero(tool_steps[slow:] > 1e-9)
    arrival = (config.descent_speed * np.max(steps[moving] / tool_steps[moving, None], axis=0)
               if len(moving) else velocity)
    before = float(np.max(_from_rest(steps[:slow].sum(axis=0), velocity, acceleration,
                                     arrival)))
    return max(whole, before + float(tool_steps[slow:].sum()) / config.descent_speed)
