# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Equivalent wrist turns: the same placement reached with the last joint turned by k pi.

When the arm's last joint turns the tool about its own axis (tool z), adding 2 pi to it gives
the very same tool pose, and adding pi turns the held object half a turn about that axis: the
same space taken, the same footprint on the support, when the object (its convex hull in the
tool frame) maps onto itself under that half turn (a box grasped at the centre of its top face
does). The search finds its placements at whatever wrist angle IK returned; before the arm is
moved there, `nearest_turn` picks, among the turns allowed and within the joint limits, the one
whose descent starts nearest to the arm's start in time (largest joint move / its velocity
limit), which can save a long spin of the wrist. The caller checks the turned descent for
collisions (the gripper and the wrist link turn with it).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

__all__ = ['allowed_turns', 'object_half_turn_symmetric', 'last_joint_rolls_tool',
           'nearest_turn', 'turned_states', 'turned_pose']

# Two poses or hull vertex sets closer than this are the same [m; rad for rotations].
SAME_POSE = 1e-6
SAME_VERTEX = 1e-3


def _half_turn() -> np.ndarray:
    """Return the (4, 4) half turn about the tool's z axis."""
    turn = np.eye(4)
    turn[0, 0] = turn[1, 1] = -1.0
    return turn


def last_joint_rolls_tool(tool_pose, sample_q: np.ndarray) -> bool:
    """
    Return True when the last joint turns the tool about its own z axis.

    tool_pose: q (n,) [rad] -> world_T_tool (4, 4); sample_q: (S, n) configurations tried.
    """
    half = _half_turn()
    for q in np.atleast_2d(np.asarray(sample_q, dtype=np.float64)):
        turned = q.copy()
        turned[-1] += math.pi
        relative = np.linalg.inv(tool_pose(q)) @ tool_pose(turned)
        if not np.allclose(relative, half, atol=SAME_POSE):
            return False
    return True


def object_half_turn_symmetric(hull: np.ndarray, tool_T_object: np.ndarray,
                               tolerance: float = SAME_VERTEX) -> bool:
    """
    Return True when the object maps onto itself under a half turn about the tool's z axis.

    hull: (V, 3) its convex hull's vertices in the object frame [m]; tool_T_object: (4, 4).
    """
    hull = np.asarray(hull, dtype=np.float64)
    if len(hull) == 0:
        return False
    in_tool = hull @ tool_T_object[:3, :3].T + tool_T_object[:3, 3]
    turned = in_tool * np.array([-1.0, -1.0, 1.0])
    distance, _ = cKDTree(in_tool).query(turned)
    return bool(np.max(distance) <= tolerance)


def allowed_turns(rolls_tool: bool, symmetric: bool) -> tuple:
    """Return the multiples k of pi the last joint may be turned by (0 excluded)."""
    if not rolls_tool:
        return ()
    return (-2, -1, 1, 2) if symmetric else (-2, 2)


def _move_time(start: np.ndarray, goal: np.ndarray, velocity_limits: np.ndarray) -> float:
    """Return the largest joint move's time at its velocity limit [s] (a lower bound)."""
    return float(np.max(np.abs(goal - start) / velocity_limits))


def nearest_turn(start: np.ndarray, descent: np.ndarray, turns: tuple,
                 velocity_limits: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                 min_gain: float = 0.05) -> int:
    """
    Return the k of the turn (0: as it is) whose descent top is quickest to reach from start.

    start: (n,) [rad]; descent: (W, n) the descent's states from its top down [rad]; turns:
    allowed k (multiples of pi, see allowed_turns); velocity_limits, lower, upper: (n,)
    [rad/s, rad]; a turn is taken only when it saves more than min_gain [s] of the move's
    lower bound and keeps every state of the descent within the limits.
    """
    descent = np.asarray(descent, dtype=np.float64)
    best, best_time = 0, _move_time(start, descent[0], velocity_limits)
    for k in turns:
        last = descent[:, -1] + k * math.pi
        if np.any(last < lower[-1]) or np.any(last > upper[-1]):
            continue
        top = descent[0].copy()
        top[-1] = last[0]
        time = _move_time(start, top, velocity_limits)
        if time < best_time - min_gain:
            best, best_time = k, time
    return best


def turned_states(states: np.ndarray, k: int) -> np.ndarray:
    """Return states (W, n) [rad] with the last joint turned by k pi."""
    out = np.array(states, dtype=np.float64, copy=True)
    out[..., -1] += k * math.pi
    return out


def turned_pose(world_T_object: np.ndarray, tool_T_object: np.ndarray, k: int) -> np.ndarray:
    """Return the object's (4, 4) pose once the tool holding it turned by k pi about its z."""
    if k % 2 == 0:
        return np.array(world_T_object, dtype=np.float64, copy=True)
    object_T_tool = np.linalg.inv(tool_T_object)
    return world_T_object @ object_T_tool @ _half_turn() @ tool_T_object
