# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""placing_interfaces/PlaceObject request and response <-> placing_common.place dataclasses."""

from __future__ import annotations

import array

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Pose as PoseMsg, PoseStamped, Quaternion, Vector3
from msg_adapters.errors import MessageContentError
from msg_adapters.factories import ns_to_stamp, stamp_to_ns
import numpy as np
from placing_common.geometry import Pose
from placing_common.place import (JointTrajectory, PlacementCandidate, PlaceRequest, PlaceResult,
                                  PlaceStatus, PlanningStatistics)
from placing_interfaces.msg import (PlacementCandidate as CandidateMsg,
                                    PlanningStatistics as StatisticsMsg)
from placing_interfaces.srv import PlaceObject
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory as TrajectoryMsg, JointTrajectoryPoint

__all__ = ['pose_to_msg', 'msg_to_pose', 'request_to_msg', 'msg_to_request', 'result_to_msg',
           'msg_to_result', 'trajectory_to_msg', 'msg_to_trajectory']

_NS = 1_000_000_000


def pose_to_msg(pose: Pose):
    """Return a geometry_msgs/Pose."""
    p, q = pose.position, pose.orientation
    return PoseMsg(position=Point(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                   orientation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                          w=float(q[3])))


def msg_to_pose(msg) -> Pose:
    """Return a Pose for a geometry_msgs/Pose; raises MessageContentError if it is not one."""
    p, q = msg.position, msg.orientation
    try:
        return Pose([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])
    except ValueError as err:
        raise MessageContentError(f'pose: {err}') from err


def request_to_msg(request: PlaceRequest):
    """Return a PlaceObject.Request."""
    size = np.asarray(request.object_size, dtype=np.float64).reshape(3)
    return PlaceObject.Request(
        object_name=request.object_name,
        object_size=Vector3(x=float(size[0]), y=float(size[1]), z=float(size[2])),
        grasp=pose_to_msg(request.grasp), time_budget=float(request.time_budget),
        max_candidates=max(0, int(request.max_candidates)))


def msg_to_request(msg) -> PlaceRequest:
    """Return a PlaceRequest; sizes and budget are kept as sent (the planner validates them)."""
    size = msg.object_size
    return PlaceRequest(object_name=str(msg.object_name),
                        object_size=np.array([size.x, size.y, size.z], dtype=np.float64),
                        grasp=msg_to_pose(msg.grasp), time_budget=float(msg.time_budget),
                        max_candidates=int(msg.max_candidates))


def _duration(seconds: float):
    nanoseconds = int(round(float(seconds) * _NS))
    return Duration(sec=nanoseconds // _NS, nanosec=nanoseconds % _NS)


def trajectory_to_msg(trajectory: JointTrajectory, frame_id: str, stamp_ns: int):
    """Return a trajectory_msgs/JointTrajectory."""
    sec, nanosec = ns_to_stamp(stamp_ns)
    points = []
    for index, seconds in enumerate(trajectory.time_from_start):
        point = JointTrajectoryPoint(time_from_start=_duration(seconds))
        point.positions = array.array('d', trajectory.positions[index].tobytes())
        point.velocities = array.array('d', trajectory.velocities[index].tobytes())
        points.append(point)
    return TrajectoryMsg(header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame_id),
                         joint_names=list(trajectory.joint_names), points=points)


def msg_to_trajectory(msg) -> JointTrajectory:
    """Return a JointTrajectory for a trajectory_msgs/JointTrajectory."""
    names = tuple(msg.joint_names)
    count = len(msg.points)
    positions = np.zeros((count, len(names)))
    velocities = np.zeros((count, len(names)))
    times = np.zeros(count)
    for index, point in enumerate(msg.points):
        if len(point.positions) != len(names):
            raise MessageContentError(
                f'trajectory point {index} has {len(point.positions)} positions for '
                f'{len(names)} joints')
        positions[index] = point.positions
        if len(point.velocities) == len(names):
            velocities[index] = point.velocities
        times[index] = point.time_from_start.sec + point.time_from_start.nanosec / _NS
    return JointTrajectory(names, positions, velocities, times)


def _candidate_to_msg(candidate: PlacementCandidate):
    msg = CandidateMsg(pose=pose_to_msg(candidate.pose), objective=float(candidate.objective),
                       region_id=int(candidate.region_id))
    msg.joint_positions = array.array('d', candidate.joint_positions.tobytes())
    return msg


def _statistics_fields() -> tuple:
    return tuple(PlanningStatistics.__dataclass_fields__)


def result_to_msg(result: PlaceResult):
    """Return a PlaceObject.Response."""
    sec, nanosec = ns_to_stamp(result.stamp_ns)
    header = Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=result.frame_id)
    placement = PoseStamped(header=header)
    if result.placement is not None:
        placement.pose = pose_to_msg(result.placement)
    statistics = StatisticsMsg(**{name: getattr(result.statistics, name)
                                  for name in _statistics_fields()})
    return PlaceObject.Response(
        status=int(result.status), reason=result.reason, placement=placement,
        candidates=[_candidate_to_msg(c) for c in result.candidates],
        trajectory=trajectory_to_msg(result.trajectory, result.frame_id, result.stamp_ns),
        statistics=statistics)


def msg_to_result(msg) -> PlaceResult:
    """Return a PlaceResult for a PlaceObject.Response (rclpy or rosbags)."""
    try:
        status = PlaceStatus(int(msg.status))
    except ValueError as err:
        raise MessageContentError(f'unknown place status {msg.status}') from err
    candidates = tuple(
        PlacementCandidate(pose=msg_to_pose(c.pose), objective=float(c.objective),
                           region_id=int(c.region_id),
                           joint_positions=np.asarray(c.joint_positions, dtype=np.float64))
        for c in msg.candidates)
    statistics = PlanningStatistics(**{name: type(getattr(PlanningStatistics(), name))(
        getattr(msg.statistics, name)) for name in _statistics_fields()})
    return PlaceResult(status=status, reason=str(msg.reason),
                       frame_id=str(msg.placement.header.frame_id),
                       stamp_ns=stamp_to_ns(msg.placement.header.stamp), candidates=candidates,
                       trajectory=msg_to_trajectory(msg.trajectory), statistics=statistics)
