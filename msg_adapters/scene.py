# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""placing_interfaces/Scene <-> placing_common.scene.Scene."""

from __future__ import annotations

import array

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Point32, Vector3
from msg_adapters.errors import AdapterError, MessageContentError
from msg_adapters.factories import ns_to_stamp, RCLPY, stamp_to_ns
from msg_adapters.pointcloud import pointcloud2_to_points, points_to_pointcloud2
import numpy as np
from placing_common.scene import Region, Scene
from placing_interfaces.msg import HorizontalRegion, Scene as SceneMsg
from std_msgs.msg import Header

__all__ = ['scene_to_msg', 'msg_to_scene', 'region_to_msg', 'msg_to_region']


def _doubles(values: np.ndarray) -> array.array:
    out = array.array('d')
    out.frombytes(np.ascontiguousarray(values, dtype='=f8').reshape(-1).view(np.uint8).data)
    return out


def _uints(values: np.ndarray) -> array.array:
    out = array.array('I')
    out.frombytes(np.ascontiguousarray(values, dtype='=u4').reshape(-1).view(np.uint8).data)
    return out


def _rows(values, name: str) -> np.ndarray:
    flat = np.asarray(values, dtype=np.float64).reshape(-1)
    if flat.size % 3:
        raise MessageContentError(f'{name} holds {flat.size} numbers; a multiple of 3 '
                                  '(x, y, z per box) is expected')
    return flat.reshape(-1, 3)


def _vector(msg_vector) -> np.ndarray:
    return np.array([msg_vector.x, msg_vector.y, msg_vector.z], dtype=np.float64)


def region_to_msg(region: Region):
    """Return a placing_interfaces/HorizontalRegion for a Region."""
    height = float(region.height)
    return HorizontalRegion(
        id=int(region.id), height=height,
        centroid=Point(x=float(region.centroid[0]), y=float(region.centroid[1]),
                       z=float(region.centroid[2])),
        major_axis=Vector3(x=float(region.major_axis[0]), y=float(region.major_axis[1]),
                           z=float(region.major_axis[2])),
        minor_axis=Vector3(x=float(region.minor_axis[0]), y=float(region.minor_axis[1]),
                           z=float(region.minor_axis[2])),
        area=float(region.area), tilt=float(region.tilt), curvature=float(region.curvature),
        outline=[Point32(x=float(x), y=float(y), z=height) for x, y in region.outline],
        point_indices=_uints(region.point_indices))


def msg_to_region(msg) -> Region:
    """Return a Region for a HorizontalRegion message (rclpy or rosbags)."""
    outline = np.array([[p.x, p.y] for p in msg.outline], dtype=np.float64).reshape(-1, 2)
    try:
        return Region(id=int(msg.id), height=float(msg.height), centroid=_vector(msg.centroid),
                      major_axis=_vector(msg.major_axis), minor_axis=_vector(msg.minor_axis),
                      area=float(msg.area), tilt=float(msg.tilt),
                      curvature=float(msg.curvature), outline=outline,
                      point_indices=np.asarray(msg.point_indices, dtype=np.int64))
    except ValueError as err:
        raise MessageContentError(f'region {msg.id}: {err}') from err


def scene_to_msg(scene: Scene, factory=RCLPY):
    """Return a placing_interfaces/Scene (rclpy) for a Scene."""
    sec, nanosec = ns_to_stamp(scene.stamp_ns)
    msg = SceneMsg(
        header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=scene.frame_id),
        source_frame_id=scene.source_frame_id,
        regions=[region_to_msg(region) for region in scene.regions],
        support_cloud=points_to_pointcloud2(scene.support_points, frame_id=scene.frame_id,
                                            stamp_ns=scene.stamp_ns, factory=factory),
        processing_time=float(scene.processing_time))
    msg.obstacle_centers = _doubles(scene.obstacle_centers)
    msg.obstacle_sizes = _doubles(scene.obstacle_sizes)
    return msg


def msg_to_scene(msg) -> Scene:
    """Return a Scene for a placing_interfaces/Scene message (rclpy or rosbags)."""
    points, _ = pointcloud2_to_points(msg.support_cloud)
    regions = tuple(msg_to_region(region) for region in msg.regions)
    try:
        return Scene(frame_id=str(msg.header.frame_id), stamp_ns=stamp_to_ns(msg.header.stamp),
                     source_frame_id=str(msg.source_frame_id),
                     obstacle_centers=_rows(msg.obstacle_centers, 'obstacle_centers'),
                     obstacle_sizes=_rows(msg.obstacle_sizes, 'obstacle_sizes'),
                     regions=regions, support_points=np.array(points, dtype=np.float32),
                     processing_time=float(msg.processing_time))
    except AdapterError:
        raise
    except ValueError as err:
        raise MessageContentError(f'scene: {err}') from err
