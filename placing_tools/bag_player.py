# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
A small rosbag2 player: msg_adapters.bags reads the bag, rclpy publishes each message's CDR bytes.

For machines without rosbag2 (the PyPI wheels of Jazzy have none). Its parameters are SCHEMA
below. The recorded gaps between messages are kept, divided by rate. Header stamps: as recorded
in the first round; with loop, each further round shifts them by the bag's length (so a looped
recording reads as one continuous stream, never going backwards); with restamp they are the
current time instead, like a live camera. Publishers are reliable, keep last 10, like
realsense-ros. At the end the player waits (up to 5 s) until subscribers have acknowledged
every message, then exits 0; a missing or empty bag, or one without the topics asked for, is
reported on stderr with exit code 1.

    ros2 run placing bag_player --ros-args -p bag:=<share>/bags/semi_filled -p loop:=true
    python -m placing_tools.bag_player --ros-args -p bag:=bags/toolbox
"""

from __future__ import annotations

import importlib
import sys
import time
from typing import NoReturn

from msg_adapters.bags import BagReadError, BagSource
from msg_adapters.cdr import header_stamp_ns, with_header_stamp
from msg_adapters.errors import AdapterError
from msg_adapters.executables import run_node
from msg_adapters.parameters import declare_parameters
from placing_common.parameters import ParameterSchema, ParameterSpec
import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future

__all__ = ['BagPlayer', 'BagPlayerError', 'SCHEMA', 'message_class', 'parse_remaps', 'main',
           'PLAYER_QOS']

PLAYER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
SCHEMA = ParameterSchema('bag_player', [
    ParameterSpec('bag', '', 'path of the rosbag2 folder to play', read_only=True),
    ParameterSpec('rate', 1.0, 'playback speed factor', '', 0.001, 1000.0, read_only=True),
    ParameterSpec('loop', False, 'start again after the last message; header stamps of each '
                  "round are shifted by the bag's length", read_only=True),
    ParameterSpec('restamp', False, 'set every header stamp to the current time, like a live '
                  'camera', read_only=True),
    ParameterSpec('topics', (), 'recorded topics to play; empty plays all', read_only=True),
    ParameterSpec('remap', (), "topic remaps 'from:=to'", read_only=True),
    ParameterSpec('wait_for_subscribers', 2.0, 'time to wait at the start for a subscriber '
                  'on every topic', 's', 0.0, 3600.0, read_only=True),
])
_TICK = 0.002  # [s] how often the player looks for due messages
_PROGRESS = 10.0  # [s] how often it logs progress, at most
_ACK_TIMEOUT = 5.0  # [s] how long it waits at the end for subscribers to acknowledge


class BagPlayerError(ValueError):
    """A parameter is out of range, the bag cannot be played or a message type is unknown."""


def message_class(msgtype: str):
    """Return the rclpy message class for a rosidl type name like 'sensor_msgs/msg/Image'."""
    parts = msgtype.split('/')
    if len(parts) != 3:
        raise BagPlayerError(f'a message type is package/msg/Name, got {msgtype!r}')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
    except (ImportError, AttributeError) as err:
        raise BagPlayerError(f'unknown message type {msgtype!r}: {err}') from err


def _starts_with_header(cls) -> bool:
    fields = list(cls.get_fields_and_field_types().values())
    return bool(fields) and fields[0] == 'std_msgs/Header'


def parse_remaps(entries) -> dict:
    """Return {from: to} from 'from:=to' strings."""
    remaps = {}
    for entry in entries:
        source, sep, target = str(entry).partition(':=')
        if not sep or not source.strip() or not target.strip():
            raise BagPlayerError(f"a remap is 'from:=to', got {entry!r}")
        remaps[source.strip()] = target.strip()
    return remaps


class BagPlayer(Node):
    """Publishes a bag's messages with their recorded timing; `finished` completes at the end."""

    def __init__(self, node_name: str = 'bag_player', *, context=None,
                 parameter_overrides: list | None = None) -> None:
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides)
        try:
            self.values = declare_parameters(self, SCHEMA)
        except ValueError as err:
            raise BagPlayerError(str(err)) from err
        if not self.values['bag']:
            raise BagPlayerError('parameter bag is empty: give the bag folder, -p bag:=PATH')
        self.rate, self.loop = self.values['rate'], self.values['loop']
        self.restamp = self.values['restamp']
        remaps = parse_remaps(self.values['remap'])
        self.finished = Future()
        try:
            self._source = BagSource(self.values['bag'], self.values['topics'])
        except BagReadError as err:
            raise BagPlayerError(str(err)) from err
        self._bag_publishers, self._topic_of, self._has_header = {}, {}, {}
        try:
            for connection in self._source.connections:
                cls = message_class(connection.msgtype)
                topic = remaps.get(connection.topic, connection.topic)
                if topic not in self._bag_publishers:
                    self._bag_publishers[topic] = self.create_publisher(cls, topic, PLAYER_QOS)
                self._topic_of[connection.id] = topic
                self._has_header[connection.id] = _starts_with_header(cls)
        except BagPlayerError:
            self._source.close()
            raise
        self.total = self._source.count
        span = self._source.end_ns - self._source.start_ns
        # One round's length: the recorded span plus one mean gap between messages.
        self.round_ns = span + (span // (self.total - 1) if self.total > 1 else 33_333_333)
        self.published = 0
        self.rounds = 0
        self._created = time.monotonic()
        self._last_progress = self._created
        self._started = False
        self._tick = self.create_timer(_TICK, self._play)
        self.get_logger().info(
            f'playing {self._source.path}: {self.total} messages on '
            f'{", ".join(sorted(self._bag_publishers))} at rate {self.rate:g}'
            f'{" in a loop" if self.loop else ""}{", restamped" if self.restamp else ""}')

    def _start_round(self) -> None:
        self._messages = self._source.messages()
        self._pending = next(self._messages, None)
        self._first_stamp = self._pending[1] if self._pending else 0
        self._wall_start = time.monotonic()
        self._in_round = 0

    def _ready(self) -> bool:
        waited = time.monotonic() - self._created
        if waited < self.values['wait_for_subscribers'] and any(
                p.get_subscription_count() == 0 for p in self._bag_publishers.values()):
            return False
        self._started = True
        self._start_round()
        return True

    def _stamped(self, connection, raw) -> bytes:
        """Return the bytes to publish: restamped or shifted by the rounds played."""
        if not self._has_header[connection.id] or not (self.restamp or self.rounds):
            return bytes(raw)
        try:
            if self.restamp:
                return with_header_stamp(raw, self.get_clock().now().nanoseconds)
            return with_header_stamp(raw, header_stamp_ns(raw) + self.rounds * self.round_ns)
        except AdapterError as err:
            self.get_logger().warn(f'published unchanged, cannot restamp: {err}',
                                   throttle_duration_sec=10.0)
            return bytes(raw)

    def _play(self) -> None:
        if self.finished.done() or (not self._started and not self._ready()):
            return
        now = time.monotonic()
        while self._pending is not None:
            connection, stamp, raw = self._pending
            due = self._wall_start + (stamp - self._first_stamp) * 1e-9 / self.rate
            if due > now:
                self._log_progress(now)
                return
            self._bag_publishers[self._topic_of[connection.id]].publish(
                self._stamped(connection, raw))
            self.published += 1
            self._in_round += 1
            self._pending = next(self._messages, None)
        self.rounds += 1
        if self.loop and self._in_round:
            # The next round starts one mean gap after this one's last message.
            self._start_round()
            self._wall_start += (self.round_ns - (self._source.end_ns - self._source.start_ns)
                                 ) * 1e-9 / self.rate
            return
        for publisher in self._bag_publishers.values():
            publisher.wait_for_all_acked(Duration(seconds=_ACK_TIMEOUT))
        self.get_logger().info(f'done: {self.published} messages published')
        self.finished.set_result(self.published)

    def _log_progress(self, now: float) -> None:
        if now - self._last_progress >= _PROGRESS:
            self._last_progress = now
            self.get_logger().info(f'round {self.rounds + 1}: {self._in_round} / {self.total} '
                                   f'messages published ({self.published} in all)')

    def destroy_node(self) -> None:
        """Close the bag, then destroy the node."""
        source, self._source = getattr(self, '_source', None), None
        if source is not None:
            source.close()
        super().destroy_node()


def main(args=None) -> NoReturn:
    """Play the bag until its end (or forever with loop:=true); end with the exit code."""
    run_node(BagPlayer, lambda node: rclpy.spin_until_future_complete(node, node.finished),
             (BagPlayerError,), args)


if __name__ == '__main__':
    sys.exit(main())
