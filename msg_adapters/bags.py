# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Recorded rosbag2 clouds -> raw CDR messages or OrganizedClouds, through rosbags."""

from __future__ import annotations

import pathlib
from typing import Iterator

from msg_adapters.pointcloud import OrganizedCloud, pointcloud2_to_organized
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores

__all__ = ['raw_clouds', 'organized_clouds', 'POINTCLOUD2']

POINTCLOUD2 = 'sensor_msgs/msg/PointCloud2'


def raw_clouds(bag: str | pathlib.Path, limit: int | None = None,
               topic: str | None = None) -> Iterator[tuple[bytes, object]]:
    """
    Yield (CDR bytes, rosbags connection) of a bag's PointCloud2 messages, at most limit.

    topic: only that topic (None: every PointCloud2 topic). The bytes can be published as
    they are (rclpy accepts serialized messages) or deserialized with the connection's type.
    """
    with AnyReader([pathlib.Path(bag)]) as reader:
        connections = [c for c in reader.connections if c.msgtype == POINTCLOUD2
                       and (topic is None or c.topic == topic)]
        if not connections:  # rosbags reads every connection when given none
            return
        for count, (connection, _, raw) in enumerate(reader.messages(connections=connections)):
            if limit is not None and count >= limit:
                return
            yield bytes(raw), connection


def organized_clouds(bag: str | pathlib.Path, limit: int | None = None,
                     topic: str | None = None) -> Iterator[OrganizedCloud]:
    """Yield a bag's PointCloud2 messages as OrganizedClouds (without rgb), at most limit."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    for raw, _ in raw_clouds(bag, limit, topic):
        yield pointcloud2_to_organized(typestore.deserialize_cdr(raw, POINTCLOUD2),
                                       with_rgb=False)
