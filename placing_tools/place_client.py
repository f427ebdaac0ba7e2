# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
place_client: call the planner's place service from a task executive or a shell.

    ros2 run placing place_client --object box_26x16 --budget 1.0 --candidates 3

Python:

    client = PlaceClient(node)                      # any rclpy node
    result = client.place('box_26x16', time_budget=1.0, max_candidates=3)
    if result.status is PlaceStatus.SUCCESS: execute(result.trajectory)

The grasp defaults to a top-down grasp on the centre of the object's top face (the planner's
object_model.top_grasp), which is what the catalog objects are placed with in the thesis.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time

from msg_adapters.place import msg_to_result, request_to_msg
import numpy as np
from placing_common.geometry import Pose
from placing_common.place import PlaceRequest, PlaceResult, PlaceStatus
from placing_interfaces.srv import PlaceObject
from placing_planner.catalog import load_catalog
from placing_planner.object_model import box_object, top_grasp
import rclpy
from rclpy.qos import QoSProfile
from scipy.spatial.transform import Rotation

__all__ = ['PlaceClient', 'format_result', 'default_grasp', 'main']

SERVICE = 'planner_node/place'  # relative: resolved in the calling node's namespace


def default_grasp(object_name: str, object_size) -> Pose:
    """Return tool_T_object for a top-down grasp on the centre of the object's top face."""
    if object_name:
        catalog = load_catalog()
        if object_name in catalog:
            return top_grasp(catalog[object_name])
        return Pose()  # the planner answers INVALID_REQUEST for the unknown name
    size = np.asarray(object_size, dtype=np.float64)
    if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
        return Pose()  # the planner answers INVALID_REQUEST for the size
    return top_grasp(box_object(size, 1.0, None, 'box', 0.01))


class PlaceClient:
    """A blocking client of the place service for task executives."""

    def __init__(self, node, service: str = SERVICE) -> None:
        self.node = node
        self.client = node.create_client(PlaceObject, service, qos_profile=QoSProfile(depth=100))
        self.service = self.client.service_name  # resolved in the node's namespace

    def place(self, object_name: str = '', object_size=(0.0, 0.0, 0.0), grasp: Pose | None = None,
              time_budget: float = 1.0, max_candidates: int = 3, executor=None,
              wait_for_service: float = 10.0) -> PlaceResult:
        """
        Ask for a placement and wait for the answer.

        object_name: catalog name, or '' with object_size (3,) [m]; grasp: tool_T_object (None:
        a top-down grasp); time_budget [s]; executor: the one spinning self.node (None: spin
        the node here). Waits up to wait_for_service [s] for the server and time_budget + 10 s
        for the answer; raises TimeoutError otherwise.
        """
        if grasp is None:
            grasp = default_grasp(object_name, object_size)
        request = PlaceRequest(object_name=object_name, object_size=object_size, grasp=grasp,
                               time_budget=time_budget, max_candidates=max_candidates)
        spin = executor.spin_once if executor is not None else (
            lambda timeout_sec: rclpy.spin_once(self.node, timeout_sec=timeout_sec))
        deadline = time.monotonic() + wait_for_service
        while not self.client.service_is_ready():
            if time.monotonic() > deadline:
                raise TimeoutError(f'no place service at {self.service} after '
                                   f'{wait_for_service:.0f} s: is planner_node running?')
            spin(timeout_sec=0.05)
        future = self.client.call_async(request_to_msg(request))
        budget = time_budget if math.isfinite(time_budget) and time_budget > 0 else 0.0
        deadline = time.monotonic() + min(budget, 600.0) + 10.0
        while not future.done():
            if time.monotonic() > deadline:
                raise TimeoutError(f'{self.service} did not answer within the budget + 10 s')
            spin(timeout_sec=0.05)
        return msg_to_result(future.result())


def format_result(result: PlaceResult, object_label: str) -> str:
    """Return a few lines a person reads at a glance."""
    lines = [f'{object_label}: {result.status.name} - {result.reason}']
    if result.candidates:
        best = result.candidates[0]
        yaw = Rotation.from_quat(best.pose.orientation).as_euler('xyz')[2]
        x, y, z = best.pose.position
        lines.append(f'  placement ({result.frame_id}): x {x:+.3f} m, y {y:+.3f} m, '
                     f'z {z:.3f} m (object centre), yaw {math.degrees(yaw):+.1f} deg, '
                     f'region {best.region_id}')
        for rank, candidate in enumerate(result.candidates, start=1):
            cx, cy, cz = candidate.pose.position
            lines.append(f'  #{rank}: objective {candidate.objective:+.4f}  at ({cx:+.3f}, '
                         f'{cy:+.3f}, {cz:.3f}) m on region {candidate.region_id}')
    stats = result.statistics
    lines.append(f'  planning: first feasible {1e3 * stats.time_to_first_feasible:.0f} ms, '
                 f'best {1e3 * stats.time_to_best:.0f} ms, search {1e3 * stats.search_time:.0f}'
                 f' ms, motion {1e3 * stats.motion_time:.0f} ms, call '
                 f'{1e3 * stats.total_time:.0f} ms; {stats.rollouts} rollouts, '
                 f'{stats.collision_checks} collision checks, {stats.ik_calls} IK calls')
    trajectory = result.trajectory
    if len(trajectory.time_from_start):
        path = float(np.sum(np.linalg.norm(np.diff(trajectory.positions, axis=0), axis=1)))
        lines.append(f'  trajectory: {len(trajectory.time_from_start)} points, '
                     f'{trajectory.duration:.2f} s, joint-space length {path:.2f} rad')
    return '\n'.join(lines)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description='Ask planner_node for a placement.')
    parser.add_argument('--object', default='', help='catalog name (config/objects.yaml)')
    parser.add_argument('--size', type=float, nargs=3, metavar=('X', 'Y', 'Z'),
                        help='box edge lengths [m], instead of --object')
    parser.add_argument('--budget', type=float, default=1.0, help='time budget [s]')
    parser.add_argument('--candidates', type=int, default=3, help='ranked candidates wanted')
    parser.add_argument('--service', default=SERVICE,
                        help='place service; relative names resolve in the namespace '
                        '(--ros-args -r __ns:=/cell1)')
    parser.add_argument('--json', action='store_true', help='print the result as JSON too')
    return parser


def result_summary(result: PlaceResult) -> dict:
    """Return the result as plain JSON-able values."""
    return {
        'status': result.status.name, 'reason': result.reason,
        'candidates': [{'position': c.pose.position.tolist(),
                        'orientation': c.pose.orientation.tolist(),
                        'objective': c.objective, 'region_id': c.region_id}
                       for c in result.candidates],
        'trajectory_points': int(len(result.trajectory.time_from_start)),
        'trajectory_duration': result.trajectory.duration,
        'statistics': dataclasses.asdict(result.statistics),
    }


def main(argv=None) -> int:
    """Call the service once and print the answer; exit 0 on success, 1 otherwise."""
    raw = sys.argv if argv is None else argv
    args = _parser().parse_args(rclpy.utilities.remove_ros_args(raw)[1:])
    if not args.object and args.size is None:
        _parser().error('name an --object or give a --size')
    rclpy.init(args=raw)  # --ros-args (a namespace, remaps) apply to the client's node
    node = rclpy.create_node('place_client')
    try:
        result = PlaceClient(node, args.service).place(
            args.object, args.size or (0.0, 0.0, 0.0), time_budget=args.budget,
            max_candidates=args.candidates)
    except TimeoutError as err:
        print(f'place_client: {err}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    label = args.object or 'box {:.3f} x {:.3f} x {:.3f} m'.format(*args.size)
    print(format_result(result, label))
    if args.json:
        print(json.dumps(result_summary(result)))
    return 0 if result.status is PlaceStatus.SUCCESS else 1


if __name__ == '__main__':
    sys.exit(main())
