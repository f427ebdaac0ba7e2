# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""A place request and its answer, as plain data (mirrors placing_interfaces/srv/PlaceObject)."""

from __future__ import annotations

from dataclasses import dataclass, field
import enum

import numpy as np

from placing_common.geometry import Pose

__all__ = ['PlaceRequest', 'PlaceResult', 'PlaceStatus', 'PlacementCandidate',
           'PlanningStatistics', 'JointTrajectory']


class PlaceStatus(enum.IntEnum):
    """Outcome of a place request; values match PlaceObject.Response.STATUS_*."""

    SUCCESS = 0
    NO_SCENE = 1
    STALE_SCENE = 2
    INVALID_REQUEST = 3
    NO_PLACEMENT = 4
    NO_MOTION = 5
    TIMEOUT = 6
    INTERNAL_ERROR = 7


@dataclass(frozen=True, eq=False)
class PlaceRequest:
    """
    What a task executive asks for.

    object_name: catalog name, or '' to use object_size; object_size: (3,) box edge lengths [m];
    grasp: object frame in the tool frame; time_budget: [s]; max_candidates: how many ranked
    placements to return (0 means 1).
    Values are kept as given: the planner validates them and answers INVALID_REQUEST.
    """

    object_name: str = ''
    object_size: np.ndarray = field(default_factory=lambda: np.zeros(3))
    grasp: Pose = field(default_factory=Pose)
    time_budget: float = 1.0
    max_candidates: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, 'object_size',
                           np.asarray(self.object_size, dtype=np.float64).reshape(-1))
        object.__setattr__(self, 'time_budget', float(self.time_budget))
        object.__setattr__(self, 'max_candidates', int(self.max_candidates))


@dataclass(frozen=True, eq=False)
class PlacementCandidate:
    """
    A feasible placement.

    pose: object pose (world); objective: higher is better; region_id: the supporting region;
    joint_positions: (n,) [rad or m], the arm at the placement in the trajectory's joint order.
    """

    pose: Pose
    objective: float
    region_id: int
    joint_positions: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        object.__setattr__(self, 'objective', float(self.objective))
        object.__setattr__(self, 'region_id', int(self.region_id))
        object.__setattr__(self, 'joint_positions',
                           np.asarray(self.joint_positions, dtype=np.float64).reshape(-1))


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """
    Time-parameterised arm motion.

    joint_names: n names; positions, velocities: (T, n) [rad, rad/s];
    time_from_start: (T,) non-decreasing [s].
    """

    joint_names: tuple = ()
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    velocities: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    time_from_start: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.joint_names)
        count = len(self.time_from_start)
        positions = np.asarray(self.positions, dtype=np.float64).reshape(count, len(names))
        velocities = np.asarray(self.velocities, dtype=np.float64)
        velocities = (np.zeros_like(positions) if velocities.size == 0
                      else velocities.reshape(count, len(names)))
        object.__setattr__(self, 'joint_names', names)
        object.__setattr__(self, 'positions', positions)
        object.__setattr__(self, 'velocities', velocities)
        object.__setattr__(self, 'time_from_start',
                           np.asarray(self.time_from_start, dtype=np.float64).reshape(-1))

    @property
    def duration(self) -> float:
        """Time of the last point [s], 0 for an empty trajectory."""
        return float(self.time_from_start[-1]) if len(self.time_from_start) else 0.0


@dataclass(frozen=True)
class PlanningStatistics:
    """How a request was answered; times in wall-clock seconds, -1 where it never happened."""

    time_to_first_feasible: float = -1.0
    time_to_best: float = -1.0
    search_time: float = 0.0
    motion_time: float = 0.0
    total_time: float = 0.0
    rollouts: int = 0
    collision_checks: int = 0
    support_checks: int = 0
    ik_calls: int = 0
    feasible_placements: int = 0


@dataclass(frozen=True, eq=False)
class PlaceResult:
    """The planner's answer: a status with a reason a person can read, and what was found."""

    status: PlaceStatus
    reason: str
    frame_id: str = 'world'
    stamp_ns: int = 0
    candidates: tuple = ()
    trajectory: JointTrajectory = field(default_factory=JointTrajectory)
    statistics: PlanningStatistics = field(default_factory=PlanningStatistics)

    def __post_init__(self) -> None:
        object.__setattr__(self, 'status', PlaceStatus(self.status))
        object.__setattr__(self, 'candidates', tuple(self.candidates))

    @property
    def placement(self) -> Pose | None:
        """Return the best placement, the first candidate, or None when there is none."""
        return self.candidates[0].pose if self.candidates else None
