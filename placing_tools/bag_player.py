# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
A small rosbag2 player: rosbags reads the bag, rclpy publishes each message's CDR bytes.

For machines without rosbag2 (the PyPI wheels of Jazzy have none). Parameters:
bag (path of the bag folder), rate (playback speed factor, > 0), loop (start again after the
last message), topics (recorded topic names to play, empty = all), remap ('from:=to' strings),
wait_for_subscribers (seconds to wait at the start until every topic has a subscriber, so that
the first frames are not published before discovery; 0 starts at once). Publishers are reliable,
keep last 10, like realsense-ros. The recorded gaps between messages are kept, divided by rate;
header stamps stay as recorded. At the end the player waits (up to 5 s) until subscribers have
acknowledged every message, then finishes.

    ros2 run placing bag_player --ros-args -p bag:=bags/toolbox -p loop:=true
    python -m placing_tools.bag_player --ros-args -p bag:=bags/toolbox
"""

from __future__ import annotations

import importlib
import pathlib
import time

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import ParameterUninitializedException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosbags.highlevel import AnyReader

__all__ = ['BagPlayer', 'BagPlayerError', 'message_class', 'parse_remaps', 'main',
           'PLAYER_QOS']

PLAYER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
_TICK = 0.002  # [s] how often the player looks for due messages
_PROGRESS = 1.0  # [s] how often it logs progress
_ACK_TIMEOUT = 5.0  # [s] how long it waits at the end for subscribers to acknowledge


class BagPlayerError(ValueError):
    """A parameter is out of range, the bag cannot be read or a message type is unknown."""


def message_class(msgtype: str):
    """Return the rclpy message class for a rosidl type name like 'sensor_msgs/msg/Image'."""
    try:
        from rosidl_runtime_py.utilities import get_message
    except ImportError:
        get_message = None
    if get_message is not None:
        try:
            return get_message(msgtype)
        except (AttributeError, ModuleNotFoundError, ValueError) as err:
            raise BagPlayerError(f'unknown message type {msgtype!r}: {err}') from err
    parts = msgtype.split('/')
    if len(parts) != 3:
        raise BagPlayerError(f'a message type is package/msg/Name, got {msgtype!r}')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
    except (ImportError, AttributeError) as err:
        raise BagPlayerError(f'unknown message type {msgtype!r}: {err}') from err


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
        self.declare_parameter('bag', '', ParameterDescriptor(
            description='path of the rosbag2 folder to play'))
        self.declare_parameter('rate', 1.0, ParameterDescriptor(
            description='playback speed factor (> 0)',
            floating_point_range=[FloatingPointRange(from_value=1e-3, to_value=1000.0)]))
        self.declare_parameter('loop', False, ParameterDescriptor(
            description='start again after the last message'))
        self.declare_parameter('topics', Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            description='recorded topics to play; empty plays all'))
        self.declare_parameter('remap', Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            description="topic remaps 'from:=to'"))
        self.declare_parameter('wait_for_subscribers', 2.0, ParameterDescriptor(
            description='seconds to wait at the start for a subscriber on every topic',
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=3600.0)]))
        bag = str(self.get_parameter('bag').value)
        self.rate = float(self.get_parameter('rate').value)
        self.loop = bool(self.get_parameter('loop').value)
        self.wait_for_subscribers = float(self.get_parameter('wait_for_subscribers').value)
        topics = self._strings('topics')
        remaps = parse_remaps(self._strings('remap'))
        if not bag:
            raise BagPlayerError('parameter bag is empty: give the bag folder, -p bag:=PATH')
        if not self.rate > 0:
            raise BagPlayerError(f'parameter rate must be positive, got {self.rate}')
        self.finished = Future()
        try:
            self._reader = AnyReader([pathlib.Path(bag)])
            self._reader.open()
        except Exception as err:  # rosbags raises several kinds; report them as one
            raise BagPlayerError(f'cannot open bag {bag}: {err}') from err
        self._connections = [c for c in self._reader.connections
                             if not topics or c.topic in topics]
        if not self._connections:
            self._reader.close()
            raise BagPlayerError(f'bag {bag} has none of the topics {topics}')
        self._bag_publishers = {}
        try:
            for connection in self._connections:
                topic = remaps.get(connection.topic, connection.topic)
                if topic not in self._bag_publishers:
                    self._bag_publishers[topic] = self.create_publisher(
                        message_class(connection.msgtype), topic, PLAYER_QOS)
        except BagPlayerError:
            self._reader.close()
            raise
        self._topic_of = {c.id: remaps.get(c.topic, c.topic) for c in self._connections}
        self.total = sum(c.msgcount for c in self._connections)
        self.published = 0
        self.rounds = 0
        self._created = time.monotonic()
        self._started = False
        self._tick = self.create_timer(_TICK, self._play)
        self._progress = self.create_timer(_PROGRESS, self._log_progress)
        self.get_logger().info(
            f'playing {bag}: {self.total} messages on '
            f'{", ".join(sorted(self._bag_publishers))} at rate {self.rate:g}'
            f'{" in a loop" if self.loop else ""}')

    def _strings(self, name: str) -> list:
        try:
            return [str(v) for v in (self.get_parameter(name).value or [])]
        except ParameterUninitializedException:  # declared with a type and no default
            return []

    def _start_round(self) -> None:
        self._messages = self._reader.messages(connections=self._connections)
        self._pending = next(self._messages, None)
        self._first_stamp = self._pending[1] if self._pending else 0
        self._wall_start = time.monotonic()
        self._in_round = 0

    def _ready(self) -> bool:
        waited = time.monotonic() - self._created
        if waited < self.wait_for_subscribers and any(
                p.get_subscription_count() == 0 for p in self._bag_publishers.values()):
            return False
        self._started = True
        self._start_round()
        return True

    def _play(self) -> None:
        if self.finished.done() or (not self._started and not self._ready()):
            return
        now = time.monotonic()
        while self._pending is not None:
            connection, stamp, raw = self._pending
            due = self._wall_start + (stamp - self._first_stamp) * 1e-9 / self.rate
            if due > now:
                return
            self._bag_publishers[self._topic_of[connection.id]].publish(bytes(raw))
            self.published += 1
            self._in_round += 1
            self._pending = next(self._messages, None)
        self.rounds += 1
        if self.loop and self._in_round:
            self._start_round()
            return
        for publisher in self._bag_publishers.values():
            publisher.wait_for_all_acked(Duration(seconds=_ACK_TIMEOUT))
        self.get_logger().info(f'done: {self.published} messages published')
        self.finished.set_result(self.published)

    def _log_progress(self) -> None:
        if self._started and not self.finished.done():
            self.get_logger().info(
                f'round {self.rounds + 1}: {self._in_round} / {self.total} messages published')

    def destroy_node(self) -> None:
        """Close the bag, then destroy the node."""
        reader, self._reader = getattr(self, '_reader', None), None
        if reader is not None:
            reader.close()
        super().destroy_node()


def main(args=None) -> None:
    """Run the player until the bag ends (or forever with loop:=true)."""
    rclpy.init(args=args)
    node = None
    try:
        node = BagPlayer()
        rclpy.spin_until_future_complete(node, node.finished)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except BagPlayerError as err:
        print(f'bag_player: {err}')
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
