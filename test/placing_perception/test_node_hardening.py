# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Every kind of bad cloud gets an error naming the problem; the node keeps its last good scene.

Each case publishes one bad cloud after a good frame of a recorded bag and checks that the node
is still alive, counted the cloud as rejected (or, for padding, byte order and partial NaN,
processed it), logged what was wrong, and still serves the last good scene to a late subscriber.
"""

import copy
import pathlib
import time

from msg_adapters.scene import msg_to_scene
import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent


def _graph_module():
    import importlib.util
    spec = importlib.util.spec_from_file_location('perception_node_graph', HERE / 'test_node.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


GRAPH = _graph_module()


def good_frames():
    from sensor_msgs.msg import PointCloud2
    return [deserialize_message(raw, PointCloud2) for raw in GRAPH.raw_frames('toolbox')[:3]]


def points_of(msg):
    flat = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    return flat.reshape(msg.height, msg.width, msg.point_step)


def with_data(msg, data, **fields):
    out = copy.deepcopy(msg)
    for name, value in fields.items():
        setattr(out, name, value)
    out.data = np.ascontiguousarray(data, dtype=np.uint8).tobytes()
    return out


def drop_field(msg, name):
    out = copy.deepcopy(msg)
    out.fields = [f for f in out.fields if f.name != name]
    return out


def retype(msg, name, datatype):
    out = copy.deepcopy(msg)
    for field in out.fields:
        if field.name == name:
            field.datatype = datatype
    return out


def padded(msg):
    rows = points_of(msg).reshape(msg.height, -1)
    pad = np.zeros((msg.height, 12), np.uint8)
    return with_data(msg, np.hstack([rows, pad]), row_step=msg.row_step + 12)


def big_endian(msg):
    raw = points_of(msg).copy()
    for offset in (0, 4, 8, 16):
        raw[..., offset:offset + 4] = raw[..., offset:offset + 4][..., ::-1]
    return with_data(msg, raw, is_bigendian=True)


def set_xyz(msg, value, share=1.0):
    raw = points_of(msg).copy()
    xyz = raw[..., :12].view(np.float32)
    rows = int(round(share * msg.height))
    xyz[:rows] = value
    return with_data(msg, raw)


def restamp(msg, stamp_ns):
    out = copy.deepcopy(msg)
    out.header.stamp.sec, out.header.stamp.nanosec = divmod(int(stamp_ns), 10**9)
    return out


def stamp_ns(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


# (name, how to break the frame after the good ones, processed?, words the log must contain)
CASES = [
    ('missing z', lambda m: drop_field(m, 'z'), False, 'no field z'),
    ('integer x', lambda m: retype(m, 'x', 4), False, 'field x has datatype 4'),
    ('short data', lambda m: with_data(m, points_of(m).reshape(-1)[:-100]), False,
     'data holds'),
    ('unorganized', lambda m: with_data(m, points_of(m).reshape(-1), height=1,
                                        width=m.width * m.height, row_step=m.row_step
                                        * m.height), False, 'unorganized'),
    ('empty', lambda m: with_data(m, np.zeros(0), height=0, width=0, row_step=0), False,
     'empty'),
    ('every point invalid', lambda m: set_xyz(m, 0.0), False, 'every point'),
    ('all NaN', lambda m: set_xyz(m, np.nan), False, 'every point'),
    ('all inf', lambda m: set_xyz(m, np.inf), False, 'every point'),
    ('foreign frame', lambda m: _frame(m, 'map'), False, "frame_id 'map'"),
    ('too large', lambda m: with_data(m, np.zeros(720 * 1281 * 20), height=720, width=1281,
                                      row_step=1281 * 20), False, 'exceeds max_points'),
    ('stamp backwards', lambda m: restamp(m, stamp_ns(m) - 10**9), False, 'backwards'),
    ('row padding', padded, True, ''),
    ('big-endian', big_endian, True, ''),
    ('some NaN', lambda m: set_xyz(m, np.nan, share=0.3), True, ''),
]


def _frame(msg, frame_id):
    out = copy.deepcopy(msg)
    out.header.frame_id = frame_id
    return out


@pytest.mark.parametrize('name, breaker, processed, words', CASES, ids=[c[0] for c in CASES])
def test_bad_cloud(ros_context, capfd, name, breaker, processed, words):
    frames = good_frames()
    graph = GRAPH.Graph(ros_context, [Parameter('process_latest_only', value=False),
                                      Parameter('max_points', value=1280 * 720),
                                      Parameter('error_log_period', value=0.0)])
    try:
        graph.publish(frames[0])
        graph.publish(frames[1])
        assert graph.node.counters.published == 2
        good_stamp = stamp_ns(frames[1])
        bad = breaker(restamp(frames[2], stamp_ns(frames[2])) if name != 'stamp backwards'
                      else frames[2])
        graph.publish(bad)
        counters = graph.node.counters
        if processed:
            assert counters.published == 3 and counters.rejected == 0
        else:
            assert counters.published == 2 and counters.rejected == 1
            assert words in capfd.readouterr().err
        from placing_interfaces.msg import Scene
        late = rclpy.create_node('late_listener', context=ros_context)
        graph.executor.add_node(late)
        seen = []
        late.create_subscription(Scene, '/perception_node/scene', seen.append, QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        assert graph.spin_until(lambda: seen)
        scene = msg_to_scene(seen[-1])
        assert scene.stamp_ns == (stamp_ns(bad) if processed else good_stamp)
        assert scene.regions
        follow_up = restamp(frames[2], stamp_ns(bad) + 1)
        if name == 'stamp backwards':
            follow_up = frames[2]
        graph.publish(follow_up)
        assert graph.node.counters.published == (4 if processed else 3)
    finally:
        graph.close()


def test_resolution_change_restarts_the_temporal_filter(ros_context, capfd):
    frames = good_frames()
    graph = GRAPH.Graph(ros_context, [Parameter('process_latest_only', value=False)])
    try:
        graph.publish(frames[0])
        raw = points_of(frames[1])[::2, ::2]
        half = with_data(frames[1], raw, height=raw.shape[0], width=raw.shape[1],
                         row_step=raw.shape[1] * frames[1].point_step)
        graph.publish(half)
        assert graph.node.counters.published == 2
        assert 'resolution changed from 848x480 to 424x240' in capfd.readouterr().err
    finally:
        graph.close()


def test_stale_clouds_are_dropped_when_max_age_is_set(ros_context, capfd):
    frames = good_frames()  # recorded in 2020: far older than 5 s
    graph = GRAPH.Graph(ros_context, [Parameter('max_age', value=5.0)])
    try:
        graph.publish(frames[0])
        assert graph.node.counters.rejected == 1 and graph.node.counters.published == 0
        assert 'stale cloud' in capfd.readouterr().err
    finally:
        graph.close()


def test_ctrl_c_inside_a_kernel_stops_the_node_and_is_no_fault(ros_context, capfd):
    # Ctrl-C while a compiled kernel runs comes back from numba as a SystemError whose cause
    # is the KeyboardInterrupt: the node must stop as on any Ctrl-C, not log an internal fault
    graph = GRAPH.Graph(ros_context)
    try:
        def interrupted(*args, **kwargs):
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as stop:
                raise SystemError('returned a result with an exception set') from stop

        graph.node._pipeline.process = interrupted
        raw = GRAPH.raw_frames('toolbox')[0]
        with pytest.raises(KeyboardInterrupt):
            graph.node._on_cloud(raw, {})
        assert 'unexpected' not in capfd.readouterr().err
        assert graph.node.counters.rejected == 0
    finally:
        graph.close()


class _Context:
    """A context that goes down after a while (rclpy's signal thread shutting it down)."""

    def __init__(self, down_after: float) -> None:
        self._down = time.monotonic() + down_after

    def ok(self) -> bool:
        return time.monotonic() < self._down


def test_a_stop_signal_inside_a_compiled_kernel_is_the_stop_not_a_fault():
    from placing_perception.node import _interrupted, _stopping
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as cause:
            raise SystemError('CPUDispatcher(<function _window_means>) returned a result '
                              'with an exception set') from cause
    except SystemError as err:
        assert _interrupted(err)
    interrupted_call = SystemError('CPUDispatcher(<function f>) returned a result with an '
                                   'exception set')
    assert not _interrupted(interrupted_call)
    # the context goes down a moment after the signal: the stop
    assert _stopping(interrupted_call, _Context(0.05))
    # it stays up: a fault, reported
    assert not _stopping(interrupted_call, _Context(10.0), wait=0.1)
    assert not _stopping(ValueError('bad'), _Context(0.0))
