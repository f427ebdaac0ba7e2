# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Time parameterisation of joint-space paths within velocity and acceleration limits.

A path is a list of segments, each a polyline of joint waypoints (W, n) that the arm follows
without stopping; it stops between segments. Each segment is traversed with the cubic time
scaling s(t) = 3 (t/T)^2 - 2 (t/T)^3 of its normalised arc length (zero velocity at both ends),
whose peak rate is 1.5 / T and peak acceleration 6 / T^2: T is the shortest duration that keeps
every joint within its scaled limits (and the optional tool speed limit).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from placing_common.place import JointTrajectory
from placing_planner.errors import InputError
from placing_planner.validation import check_number, check_vector

__all__ = ['TimingConfig', 'time_parameterise', 'PANDA_ACCELERATION_LIMITS']

# Franka Emika Panda joint acceleration limits [rad/s^2] (datasheet).
PANDA_ACCELERATION_LIMITS = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)


@dataclass(frozen=True)
class TimingConfig:
    """
    Time parameterisation settings.

    velocity_scale, acceleration_scale: fractions of the limits used [1];
    acceleration_limits: (n,) [rad/s^2] (empty: velocity limits only);
    sample_period: trajectory points every this long within a segment [s].
    """

    velocity_scale: float = 0.5
    acceleration_scale: float = 0.5
    acceleration_limits: tuple = PANDA_ACCELERATION_LIMITS
    sample_period: float = 0.05

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        for name in ('velocity_scale', 'acceleration_scale'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 1.0,
                                                        low_open=True))
        limits = check_vector('acceleration_limits', self.acceleration_limits)
        if any(v <= 0 for v in limits):
            raise InputError('acceleration limits must be positive')
        object.__setattr__(self, 'acceleration_limits', limits)
        object.__setattr__(self, 'sample_period', check_number(
            'sample_period', self.sample_period, 0.0, 10.0, low_open=True))


def _segment_duration(waypoints: np.ndarray, velocity: np.ndarray,
                      acceleration: np.ndarray | None, minimum: float) -> float:
    steps = np.diff(waypoints, axis=0)
    lengths = np.linalg.norm(steps, axis=1)
    total = float(lengths.sum())
    if total <= 1e-12:
        return 0.0
    # Largest |dq_j / ds| over the polyline's pieces (s: arc length normalised to [0, 1]).
    keep = lengths > 1e-12
    rate = np.max(np.abs(steps[keep]) / lengths[keep, None], axis=0) * total
    duration = float(np.max(1.5 * rate / velocity))
    if acceleration is not None:
        duration = max(duration, float(np.max(np.sqrt(6.0 * rate / acceleration))))
    return max(duration, minimum)


def time_parameterise(segments: list, joint_names: tuple, velocity_limits: np.ndarray,
                      config: TimingConfig = TimingConfig(),
                      minimum_durations: list | None = None) -> JointTrajectory:
    """
    Return the JointTrajectory through segments (list of (W_i, n) arrays [rad]).

    velocity_limits: (n,) [rad/s]; minimum_durations: optional per-segment lower bounds [s]
    (e.g. from a tool speed limit).
    """
    velocity = np.asarray(velocity_limits, dtype=np.float64) * config.velocity_scale
    count = len(joint_names)
    if velocity.shape != (count,) or np.any(velocity <= 0):
        raise InputError(f'need {count} positive velocity limits, got {velocity_limits}')
    acceleration = None
    if config.acceleration_limits:
        acceleration = np.asarray(config.acceleration_limits) * config.acceleration_scale
        if acceleration.shape != (count,):
            raise InputError(f'need {count} acceleration limits, got '
                             f'{config.acceleration_limits}')
    times, positions, velocities = [0.0], [], []
    start = 0.0
    for index, segment in enumerate(segments):
        waypoints = np.asarray(segment, dtype=np.float64).reshape(-1, count)
        if not positions:
            positions.append(waypoints[0])
            velocities.append(np.zeros(count))
        minimum = minimum_durations[index] if minimum_durations else 0.0
        duration = _segment_duration(waypoints, velocity, acceleration, minimum)
        if duration == 0.0:
            continue
        lengths = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
        knots = np.concatenate([[0.0], np.cumsum(lengths)]) / lengths.sum()
        samples = max(2, int(math.ceil(duration / config.sample_period)) + 1)
        tau = np.linspace(0.0, 1.0, samples)[1:]
        s = 3 * tau ** 2 - 2 * tau ** 3
        s_rate = (6 * tau - 6 * tau ** 2) / duration
        piece = np.clip(np.searchsorted(knots, s, side='right') - 1, 0, len(lengths) - 1)
        local = (s - knots[piece]) / np.maximum(knots[piece + 1] - knots[piece], 1e-300)
        diffs = np.diff(waypoints, axis=0)
        points = waypoints[piece] + np.clip(local, 0, 1)[:, None] * diffs[piece]
        slopes = diffs[piece] / np.maximum(knots[piece + 1] - knots[piece], 1e-300)[:, None]
        positions.extend(points)
        velocities.extend(slopes * s_rate[:, None])
        times.extend(start + tau * duration)
        start += duration
    if not positions:
        return JointTrajectory(joint_names, np.zeros((0, count)), np.zeros((0, count)),
                               np.zeros(0))
    return JointTrajectory(joint_names, np.array(positions), np.array(velocities),
                           np.array(times[:len(positions)]))
