# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Recorded rosbag2 bags -> raw CDR messages or OrganizedClouds: the one bag reader (rosbags).

BagSource opens a bag for a player (its topics, types, counts and time span, and its messages in
order); raw_clouds and organized_clouds read the clouds for the tests and the evaluation.
"""

from __future__ import annotations

import pathlib
from typing import Iterator

from msg_adapters.errors import AdapterError
from msg_adapters.pointcloud import OrganizedCloud, pointcloud2_to_organized
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores

__all__ = ['BagSource', 'BagReadError', 'raw_clouds', 'organized_clouds', 'POINTCLOUD2']

POINTCLOUD2 = 'sensor_msgs/msg/PointCloud2'


class BagReadError(AdapterError):
    """A bag that is missing, unreadable, empty or lacks the topics asked for."""


class BagSource:
    """
    An open bag, limited to some topics: what it holds, and its messages in recorded order.

    count: messages on the kept topics; start_ns, end_ns: recorded times of the bag's first and
    last message [ns].

    bag: the rosbag2 folder (or a file rosbags reads); topics: recorded topic names to keep
    (empty: all). Raises BagReadError naming the problem. Use as a context manager or close().
    """

    def __init__(self, bag: str | pathlib.Path, topics=()) -> None:
        """Open; see the class docstring."""
        path = pathlib.Path(bag)
        if not path.exists():
            raise BagReadError(f'bag {path} does not exist')
        try:
            self._reader = AnyReader([path])
            self._reader.open()
        except Exception as err:  # noqa: B902 - rosbags raises several kinds; report one
            raise BagReadError(f'cannot open bag {path}: {err}') from err
        wanted = set(topics or ())
        self.connections = [c for c in self._reader.connections
                            if not wanted or c.topic in wanted]
        recorded = sorted({c.topic for c in self._reader.connections})
        missing = sorted(wanted - set(recorded))
        if missing or not self.connections:
            self.close()
            raise BagReadError(f'bag {path} lacks the topics {missing or sorted(wanted)}; it '
                               f'has {recorded or "no topics"}')
        self.count = sum(c.msgcount for c in self.connections)
        if self.count == 0:
            self.close()
            raise BagReadError(f'bag {path} has no messages on {sorted(wanted) or recorded}')
        self.path = path
        self.start_ns = int(self._reader.start_time)
        self.end_ns = int(self._reader.end_time) - 1  # rosbags: the last message's time + 1

    def messages(self) -> Iterator[tuple[object, int, bytes]]:
        """Yield (connection, recorded time [ns], CDR bytes) of the kept topics in order."""
        for connection, stamp, raw in self._reader.messages(connections=self.connections):
            yield connection, int(stamp), raw

    def close(self) -> None:
        """Close the bag."""
        reader, self._reader = self._reader, None
        if reader is not None:
            reader.close()

    def __enter__(self) -> BagSource:
        """Return self."""
        return self

    def __exit__(self, *exc) -> None:
        """Close the bag."""
        self.close()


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
