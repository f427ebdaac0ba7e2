# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Writing synthetic frames as a rosbag2 that Jazzy's `ros2 bag info` and `ros2 bag play` accept.

Storage MCAP (rosbag2's default since Iron) with zstd chunk compression: the MCAP file carries
the compression per chunk, so metadata.yaml names no compression and any MCAP reader opens it.
rosbags compresses chunks at zstd's default level 3; a higher level (19 by default here) roughly
halves an organized cloud's bytes, so the writer's chunk compressor is set to it (the output is
ordinary zstd; only rosbags' writer is told another level).
"""

from __future__ import annotations

from collections.abc import Iterable
import functools
import pathlib

from placing_eval.sim.errors import SimConfigError
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import get_typestore, Stores

try:  # Python 3.14 has zstd in the standard library; rosbags needs backports.zstd before.
    from compression import zstd
except ImportError:  # pragma: no cover - depends on the interpreter
    from backports import zstd

__all__ = ['TOPIC', 'MSGTYPE', 'REALSENSE_QOS', 'BAG_VERSION', 'write_bag', 'typestore']

TOPIC = '/camera/camera/depth/color/points'
MSGTYPE = 'sensor_msgs/msg/PointCloud2'
BAG_VERSION = 9  # rosbag2 metadata version of Jazzy
_ZERO = QosTime(0, 0)
# realsense-ros 4.x publishes its clouds reliable, keep last 10, volatile.
REALSENSE_QOS = Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE,
                    _ZERO, _ZERO, QosLiveliness.AUTOMATIC, _ZERO, False)


@functools.lru_cache(maxsize=1)
def typestore():
    """Return rosbags' Jazzy typestore."""
    return get_typestore(Stores.ROS2_JAZZY)


def write_bag(path: str | pathlib.Path, messages: Iterable[tuple[int, bytes]], *,
              topic: str = TOPIC, msgtype: str = MSGTYPE, zstd_level: int = 19,
              custom_data: dict | None = None) -> int:
    """
    Write (timestamp [ns], CDR bytes) pairs to a new bag folder at path; return the count.

    zstd_level: 1..22, or 0 for no compression; custom_data: string pairs for metadata.yaml.
    """
    if not 0 <= int(zstd_level) <= 22:
        raise SimConfigError(f'zstd_level must be in 0..22, got {zstd_level}')
    writer = Writer(path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    if zstd_level:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    for key, value in sorted((custom_data or {}).items()):
        writer.set_custom_data(str(key), str(value))
    writer.open()
    count = 0
    try:
        if zstd_level and hasattr(writer.storage, 'compressor'):
            writer.storage.compressor = functools.partial(zstd.compress, level=int(zstd_level))
        connection = writer.add_connection(topic, msgtype, typestore=typestore(),
                                           offered_qos_profiles=[REALSENSE_QOS])
        for timestamp, data in messages:
            writer.write(connection, int(timestamp), data)
            count += 1
    except BaseException:
        writer.abort()
        raise
    writer.close()
    return count
