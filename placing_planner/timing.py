# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Time-optimal time parameterisation of joint-space paths within velocity and acceleration limits.

A path is a list of segments, each a polyline of joint waypoints (W, n) that the arm follows
without stopping; it stops between segments. Each segment becomes a cubic spline through its
waypoints (parameterised by joint-space chord length; two waypoints give the straight line) and
TOPP-RA (toppra: Pham and Pham 2018) finds the fastest traversal within the joint velocity and
acceleration limits (and an optional bound on the path speed, used for the descent's tool speed).
The spline leaves the polyline between waypoints: the caller checks the returned path
(placing_planner.motion does, densely, against the collision world) and can fall back to
`corner_stops`, which stops at every waypoint.

`resample` evaluates a returned trajectory the way a joint trajectory controller does (cubic
Hermite between its points from positions and velocities) so that `limit_violations` can check
it at 1 kHz.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from placing_common.place import JointTrajectory
from placing_planner.errors import InputError
from placing_planner.validation import check_number, check_vector
import toppra
import toppra.algorithm as toppra_algorithm
import toppra.constraint as toppra_constraint

__all__ = ['TimingConfig', 'time_parameterise', 'corner_stops', 'segment_spline', 'resample',
           'limit_violations', 'PANDA_ACCELERATION_LIMITS']

# Franka Emika Panda joint acceleration limits [rad/s^2] (datasheet).
PANDA_ACCELERATION_LIMITS = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)


@dataclass(frozen=True)
class TimingConfig:
    """
    Time parameterisation settings.

    velocity_scale, acceleration_scale: fractions of the limits used [1];
    acceleration_limits: (n,) [rad/s^2] (empty: velocity limits only, for which the
    acceleration limit is taken as 4 x the velocity limit [1/s]);
    sample_period: trajectory points every this long within a segment [s];
    headroom: TOPP-RA plans within this fraction of the scaled limits, so that a controller's
    cubic interpolation between the points stays within them [1];
    gridpoints, min_gridpoints: TOPP-RA's discretisation of a segment: 8 points per waypoint
    within these bounds (a coarser grid is faster and a little slower to run) [1].
    """

    velocity_scale: float = 0.5
    acceleration_scale: float = 0.5
    acceleration_limits: tuple = PANDA_ACCELERATION_LIMITS
    sample_period: float = 0.01
    headroom: float = 0.95
    gridpoints: int = 200
    min_gridpoints: int = 50

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        for name in ('velocity_scale', 'acceleration_scale', 'headroom'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 1.0,
                                                        low_open=True))
        limits = check_vector('acceleration_limits', self.acceleration_limits)
        if any(v <= 0 for v in limits):
            raise InputError('acceleration limits must be positive')
        object.__setattr__(self, 'acceleration_limits', limits)
        object.__setattr__(self, 'sample_period', check_number(
            'sample_period', self.sample_period, 0.0, 10.0, low_open=True))
        gridpoints = int(self.gridpoints)
        if not 10 <= gridpoints <= 100000:
            raise InputError(f'gridpoints must be in [10, 100000], got {self.gridpoints}')
        object.__setattr__(self, 'gridpoints', gridpoints)
        least = int(self.min_gridpoints)
        if not 10 <= least <= gridpoints:
            raise InputError(f'min_gridpoints must be in [10, gridpoints], got {least}')
        object.__setattr__(self, 'min_gridpoints', least)


def _limits(velocity_limits: np.ndarray, count: int,
            config: TimingConfig) -> tuple[np.ndarray, np.ndarray]:
    """Return the scaled (n,) velocity [rad/s] and acceleration [rad/s^2] limits."""
    velocity = np.asarray(velocity_limits, dtype=np.float64) * config.velocity_scale
    if velocity.shape != (count,) or np.any(velocity <= 0):
        raise InputError(f'need {count} positive velocity limits, got {velocity_limits}')
    if config.acceleration_limits:
        acceleration = np.asarray(config.acceleration_limits) * config.acceleration_scale
        if acceleration.shape != (count,):
            raise InputError(f'need {count} acceleration limits, got '
                             f'{config.acceleration_limits}')
    else:
        acceleration = 4.0 * np.asarray(velocity_limits, dtype=np.float64) * \
            config.acceleration_scale
    return velocity, acceleration


def _distinct(waypoints: np.ndarray) -> np.ndarray:
    """Drop waypoints that repeat the previous one."""
    keep = np.concatenate([[True], np.linalg.norm(np.diff(waypoints, axis=0), axis=1) > 1e-9])
    return waypoints[keep]


def segment_spline(waypoints: np.ndarray, ends: str = 'clamped'):
    """
    Return the toppra path through waypoints (W, n) [rad], or None for a single point.

    Parameterised by joint-space chord length [rad]; two waypoints give the straight segment
    between them, more a cubic spline with ends `ends` (scipy's bc_type: 'clamped', zero
    slope, or 'natural', no curvature, which keeps the rate near 1 up to the ends).
    """
    points = _distinct(np.asarray(waypoints, dtype=np.float64))
    if len(points) < 2:
        return None
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    # Two waypoints: the straight line at a constant rate (natural ends).
    return toppra.SplineInterpolator(ss, points,
                                     bc_type='natural' if len(points) == 2 else ends)


def _toppra(path, velocity: np.ndarray, acceleration: np.ndarray, path_speed: float,
            gridpoints: int, slow_from: float = -math.inf):
    """
    Return the time-optimal trajectory along path (a toppra spline), or None.

    path_speed > 0 bounds the joint-space speed [rad/s] from the path position slow_from
    [rad] on (a grid interval earlier, so that the bound holds between the grid points too).
    """
    algorithm, constraint = toppra_algorithm, toppra_constraint
    toppra.setup_logging('CRITICAL')
    low, high = path.path_interval
    velocity_constraint = constraint.JointVelocityConstraint(
        np.column_stack([-velocity, velocity]))
    if path_speed > 0:
        # Bound the path speed with one more coordinate equal to the path parameter itself.
        # The joint-space speed is |dq/ds| ds/dt: bound ds/dt by path_speed / max |dq/ds|.
        ss = np.linspace(low, high, gridpoints)
        start = slow_from - 2 * (high - low) / max(1, gridpoints - 1)
        slope = float(np.max(np.linalg.norm(np.asarray(path(ss[ss >= start], 1)), axis=1),
                             initial=1e-9))
        limit = path_speed / max(slope, 1e-9)
        augmented = np.column_stack([path(ss), ss])
        path = toppra.SplineInterpolator(ss, augmented, bc_type='natural')
        fast = np.column_stack([-velocity, velocity])
        if start <= low:
            velocity_constraint = constraint.JointVelocityConstraint(
                np.vstack([fast, [[-limit, limit]]]))
        else:
            # Before start only the joint limits bind (the extra coordinate moves freely).
            unbounded = float(np.max(velocity)) * 1e3 + 1e3 * limit

            def bounds(s: float) -> np.ndarray:
                extra = limit if s >= start else unbounded
                return np.vstack([fast, [[-extra, extra]]])

            velocity_constraint = constraint.JointVelocityConstraintVarying(bounds)
        acceleration = np.append(acceleration, 1e3 * limit)
    constraints = [velocity_constraint, constraint.JointAccelerationConstraint(
        np.column_stack([-acceleration, acceleration]))]
    grid = np.linspace(path.path_interval[0], path.path_interval[1], gridpoints)
    instance = algorithm.TOPPRA(constraints, path, gridpoints=grid,
                                parametrizer='ParametrizeConstAccel')
    return instance.compute_trajectory(0.0, 0.0)


def time_parameterise(segments: list, joint_names: tuple, velocity_limits: np.ndarray,
                      config: TimingConfig = TimingConfig(),
                      minimum_durations: list | None = None,
                      path_speeds: list | None = None,
                      slow_from: list | None = None, ends: str = 'clamped') -> JointTrajectory:
    """
    Return the time-optimal JointTrajectory through segments (list of (W_i, n) arrays [rad]).

    velocity_limits: (n,) [rad/s]; minimum_durations: optional per-segment lower bounds [s]
    (time is stretched uniformly, which keeps every limit); path_speeds: optional per-segment
    bounds on the joint-space speed |dq/dt| [rad/s] (0: none); slow_from: optional
    per-segment index of the waypoint from which its path speed bound holds (0: the whole
    segment; the arm does not stop there); ends: the splines' end conditions
    (segment_spline). The arm stops at the end of each
    segment. The result is resampled at 1 kHz (limit_violations); while it exceeds a limit
    between its points it is planned again on a finer grid, then with more headroom. Raises
    InputError when TOPP-RA finds no parameterisation within the limits.
    """
    count = len(joint_names)
    velocity, acceleration = _limits(velocity_limits, count, config)
    full = config.gridpoints
    # (grid points, headroom): the adaptive grid first, then finer grids with more headroom.
    for grid, headroom in ((0, 1.0), (full, 1.0), (full, 0.9), (2 * full, 0.8)):
        trajectory = _parameterise(segments, joint_names, velocity * config.headroom * headroom,
                                   acceleration * config.headroom * headroom, config,
                                   minimum_durations, path_speeds, grid, slow_from, ends)
        if limit_violations(trajectory, velocity_limits, config) == 0:
            return trajectory
    raise InputError('the retimed trajectory keeps exceeding the limits between its points; '
                     'lower sample_period')


def _parameterise(segments: list, joint_names: tuple, velocity: np.ndarray,
                  acceleration: np.ndarray, config: TimingConfig,
                  minimum_durations: list | None, path_speeds: list | None,
                  gridpoints: int = 0, slow_from: list | None = None,
                  ends: str = 'clamped') -> JointTrajectory:
    """Parameterise every segment; gridpoints 0: 8 per waypoint within the config's bounds."""
    count = len(joint_names)
    times, positions, velocities = [0.0], [], []
    start = 0.0
    for index, segment in enumerate(segments):
        waypoints = np.asarray(segment, dtype=np.float64).reshape(-1, count)
        if not positions:
            positions.append(waypoints[0])
            velocities.append(np.zeros(count))
        path = segment_spline(waypoints, ends)
        if path is None:
            continue
        speed = path_speeds[index] if path_speeds else 0.0
        # A few grid points per waypoint are enough for a short segment.
        grid = gridpoints or int(min(config.gridpoints,
                                     max(config.min_gridpoints, 8 * len(waypoints))))
        begin = -math.inf
        if speed > 0 and slow_from and slow_from[index] > 0:
            points = _distinct(waypoints[:slow_from[index] + 1])
            begin = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
        trajectory = _toppra(path, velocity, acceleration, speed, grid, begin)
        if trajectory is None:
            raise InputError(f'TOPP-RA found no time parameterisation of segment {index}')
        duration = float(trajectory.duration)
        minimum = minimum_durations[index] if minimum_durations else 0.0
        stretch = max(1.0, minimum / duration) if duration > 0 else 1.0
        local = _sample_times(trajectory, duration, config.sample_period / stretch)
        points = np.asarray(trajectory(local))[:, :count]
        rates = np.asarray(trajectory(local, 1))[:, :count]
        points[0], points[-1] = waypoints[0], waypoints[-1]
        rates[0], rates[-1] = 0.0, 0.0
        # TOPP-RA holds the limits at its grid points only, and a controller interpolates
        # between the samples: stretch the segment's time uniformly (velocities / k,
        # accelerations / k^2) until its 1 kHz resampling is within them.
        piece = JointTrajectory(joint_names, points, rates, local)
        _, _, qd, qdd = resample(piece, 1000.0)
        if len(qd):
            excess = max(float(np.max(np.abs(qd) / velocity)),
                         math.sqrt(float(np.max(np.abs(qdd) / acceleration))))
            stretch = max(stretch, excess * (1 + 1e-6))
        positions.extend(points[1:])
        velocities.extend(rates[1:] / stretch)
        times.extend(start + local[1:] * stretch)
        start += duration * stretch
    if not positions:
        return JointTrajectory(joint_names, np.zeros((0, count)), np.zeros((0, count)),
                               np.zeros(0))
    return JointTrajectory(joint_names, np.array(positions), np.array(velocities),
                           np.array(times[:len(positions)]))


def _sample_times(trajectory, duration: float, period: float) -> np.ndarray:
    """
    Return the times [s] at which to sample a TOPP-RA trajectory, at most period apart.

    Every instant where its path acceleration switches (TOPP-RA's grid points, constant
    acceleration between them) is one of them, so that a controller's cubic interpolation
    between two samples follows one constant-acceleration piece instead of rounding a switch.
    """
    switches = np.asarray(getattr(trajectory, '_ts', None) if hasattr(trajectory, '_ts')
                          else [0.0, duration], dtype=np.float64)
    if switches.ndim != 1 or len(switches) < 2 or not np.isclose(switches[-1], duration):
        switches = np.array([0.0, duration])
    pieces = [np.zeros(1)]
    for begin, end in zip(switches[:-1], switches[1:]):
        if end - begin <= 1e-12:
            continue
        count = max(1, int(math.ceil((end - begin) / period)))
        pieces.append(begin + (end - begin) * np.arange(1, count + 1) / count)
    return np.concatenate(pieces)


def corner_stops(segments: list) -> list:
    """Split every segment (W, n) into its straight pieces, so that the arm stops at corners."""
    out = []
    for segment in segments:
        waypoints = _distinct(np.asarray(segment, dtype=np.float64))
        out.extend(np.array([a, b]) for a, b in zip(waypoints[:-1], waypoints[1:]))
    return out


def resample(trajectory: JointTrajectory, rate: float = 1000.0
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """
    Return (t (S,), q, qd, qdd (S, n)) of the trajectory sampled at rate [Hz].

    Between two points the controller's cubic Hermite interpolation of positions and
    velocities (as ROS's joint_trajectory_controller does without accelerations).
    """
    t = np.asarray(trajectory.time_from_start, dtype=np.float64)
    q, v = trajectory.positions, trajectory.velocities
    if len(t) < 2:
        return t, q, v, np.zeros_like(q)
    samples = np.arange(0.0, t[-1], 1.0 / rate)
    piece = np.clip(np.searchsorted(t, samples, side='right') - 1, 0, len(t) - 2)
    h = (t[piece + 1] - t[piece])[:, None]
    u = (samples - t[piece])[:, None] / h
    q0, q1, v0, v1 = q[piece], q[piece + 1], v[piece] * h, v[piece + 1] * h
    # Hermite basis and its derivatives in u.
    pos = ((2 * u ** 3 - 3 * u ** 2 + 1) * q0 + (u ** 3 - 2 * u ** 2 + u) * v0
           + (-2 * u ** 3 + 3 * u ** 2) * q1 + (u ** 3 - u ** 2) * v1)
    vel = ((6 * u ** 2 - 6 * u) * q0 + (3 * u ** 2 - 4 * u + 1) * v0
           + (-6 * u ** 2 + 6 * u) * q1 + (3 * u ** 2 - 2 * u) * v1) / h
    acc = ((12 * u - 6) * q0 + (6 * u - 4) * v0 + (-12 * u + 6) * q1
           + (6 * u - 2) * v1) / h ** 2
    return samples, pos, vel, acc


def limit_violations(trajectory: JointTrajectory, velocity_limits: np.ndarray,
                     config: TimingConfig = TimingConfig(), rate: float = 1000.0,
                     tolerance: float = 1e-6) -> int:
    """
    Return how many 1/rate samples of trajectory exceed the scaled limits on any joint.

    The limits are those time_parameterise plans within (velocity_scale, acceleration_scale of
    the limits), so this checks the planner's own promise; tolerance is relative [1].
    """
    count = len(trajectory.joint_names)
    velocity, acceleration = _limits(velocity_limits, count, config)
    _, _, qd, qdd = resample(trajectory, rate)
    if not len(qd):
        return 0
    bad = np.any(np.abs(qd) > velocity * (1 + tolerance), axis=1) | np.any(
        np.abs(qdd) > acceleration * (1 + tolerance), axis=1)
    return int(np.count_nonzero(bad))
