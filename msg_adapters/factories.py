# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Message builders for rclpy's generated classes and for rosbags' message dataclasses.

Readers in msg_adapters work on either kind by their common field names; writers take a factory
that knows how to construct the kind wanted.
"""

from __future__ import annotations

import array

from builtin_interfaces.msg import Time
from msg_adapters.errors import MessageContentError
import numpy as np
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

__all__ = ['RclpyFactory', 'RosbagsFactory', 'stamp_to_ns', 'ns_to_stamp', 'RCLPY']

_NS = 1_000_000_000
_MAX_SEC = 2**31


def stamp_to_ns(stamp) -> int:
    """Return builtin_interfaces/Time (sec, nanosec) as integer nanoseconds."""
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def ns_to_stamp(stamp_ns: int) -> tuple[int, int]:
    """Return integer nanoseconds as (sec, nanosec); negative stamps are refused."""
    stamp_ns = int(stamp_ns)
    if not 0 <= stamp_ns < _MAX_SEC * _NS:
        raise MessageContentError(f'a ROS time is 0 to 2^31 s (sec is int32), got {stamp_ns} ns')
    return stamp_ns // _NS, stamp_ns % _NS


class RclpyFactory:
    """Builds rclpy messages (sensor_msgs, std_msgs, builtin_interfaces)."""

    def __init__(self) -> None:
        self._time, self._header = Time, Header
        self._cloud, self._field = PointCloud2, PointField

    def header(self, frame_id: str, stamp_ns: int):
        """Return a std_msgs/Header."""
        sec, nanosec = ns_to_stamp(stamp_ns)
        return self._header(stamp=self._time(sec=sec, nanosec=nanosec), frame_id=frame_id)

    def pointcloud2(self, *, header, height: int, width: int, fields: list, is_bigendian: bool,
                    point_step: int, row_step: int, data: np.ndarray, is_dense: bool):
        """Return a sensor_msgs/PointCloud2; fields are (name, offset, datatype, count)."""
        msg = self._cloud(
            header=header, height=height, width=width,
            fields=[self._field(name=n, offset=o, datatype=d, count=c) for n, o, d, c in fields],
            is_bigendian=is_bigendian, point_step=point_step, row_step=row_step,
            is_dense=is_dense)
        buffer = array.array('B')
        buffer.frombytes(np.ascontiguousarray(data).view(np.uint8).reshape(-1).data)
        msg.data = buffer
        return msg


class RosbagsFactory:
    """Builds rosbags message dataclasses from a typestore (e.g. Stores.ROS2_JAZZY)."""

    def __init__(self, typestore) -> None:
        types = typestore.types
        self._time = types['builtin_interfaces/msg/Time']
        self._header = types['std_msgs/msg/Header']
        self._cloud = types['sensor_msgs/msg/PointCloud2']
        self._field = types['sensor_msgs/msg/PointField']

    def header(self, frame_id: str, stamp_ns: int):
        """Return a std_msgs/Header dataclass."""
        sec, nanosec = ns_to_stamp(stamp_ns)
        return self._header(stamp=self._time(sec=sec, nanosec=nanosec), frame_id=frame_id)

    def pointcloud2(self, *, header, height: int, width: int, fields: list, is_bigendian: bool,
                    point_step: int, row_step: int, data: np.ndarray, is_dense: bool):
        """Return a sensor_msgs/PointCloud2 dataclass; fields are (name, offset, type, count)."""
        return self._cloud(
            header=header, height=height, width=width,
            fields=[self._field(name=n, offset=o, datatype=d, count=c) for n, o, d, c in fields],
            is_bigendian=is_bigendian, point_step=point_step, row_step=row_step,
            data=np.ascontiguousarray(data).view(np.uint8).reshape(-1), is_dense=is_dense)


class _LazyRclpy:
    """The rclpy factory, imported on first use so that rosbags-only users need no ROS."""

    _instance: RclpyFactory | None = None

    def __getattr__(self, name):
        if _LazyRclpy._instance is None:
            _LazyRclpy._instance = RclpyFactory()
        return getattr(_LazyRclpy._instance, name)


RCLPY = _LazyRclpy()
