# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Serialized messages: header stamps rewritten in place, PointCloud2 read without a copy."""

from msg_adapters.cdr import (header_stamp_ns, pointcloud2_from_cdr, set_header_stamp,
                              with_header_stamp)
from msg_adapters.errors import MessageContentError
from msg_adapters.factories import RosbagsFactory
from msg_adapters.pointcloud import organized_to_pointcloud2, pointcloud2_to_organized
import numpy as np
import pytest
from rosbags.typesys import get_typestore, Stores

STORE = get_typestore(Stores.ROS2_JAZZY)
CLOUD = 'sensor_msgs/msg/PointCloud2'


def serialized(frame_id='camera_depth_optical_frame', little=True, shape=(6, 10), stamp=7):
    rng = np.random.default_rng(len(frame_id))
    xyz = rng.normal(size=shape + (3,)).astype(np.float32)
    rgb = rng.integers(0, 255, size=shape + (3,), dtype=np.uint8)
    msg = organized_to_pointcloud2(xyz, rgb, frame_id=frame_id, stamp_ns=stamp,
                                   factory=RosbagsFactory(STORE))
    return bytes(STORE.serialize_cdr(msg, CLOUD, little_endian=little)), xyz, rgb


@pytest.mark.parametrize('frame_id', ['', 'c', 'abc', 'camera_depth_optical_frame'])
@pytest.mark.parametrize('little', [True, False])
def test_pointcloud2_from_cdr_matches_rosbags(frame_id, little):
    raw, xyz, rgb = serialized(frame_id, little, stamp=1_500_000_123)
    ours, theirs = pointcloud2_from_cdr(raw), STORE.deserialize_cdr(raw, CLOUD)
    assert ours.header.frame_id == theirs.header.frame_id == frame_id
    assert (ours.header.stamp.sec, ours.header.stamp.nanosec) == (1, 500_000_123)
    assert (ours.height, ours.width, ours.point_step, ours.row_step, ours.is_bigendian,
            ours.is_dense) == (theirs.height, theirs.width, theirs.point_step, theirs.row_step,
                               theirs.is_bigendian, theirs.is_dense)
    assert [(f.name, f.offset, f.datatype, f.count) for f in ours.fields] == [
        (f.name, f.offset, f.datatype, f.count) for f in theirs.fields]
    np.testing.assert_array_equal(ours.data, theirs.data)
    assert np.shares_memory(ours.data, np.frombuffer(raw, np.uint8))  # a view, not a copy
    cloud = pointcloud2_to_organized(ours, stride=2)
    np.testing.assert_array_equal(cloud.xyz, xyz[::2, ::2])
    np.testing.assert_array_equal(cloud.rgb, rgb[::2, ::2])


def test_truncated_or_foreign_bytes_are_refused():
    raw, _, _ = serialized()
    for cut in (3, 11, 40, len(raw) // 2):
        with pytest.raises(MessageContentError):
            pointcloud2_from_cdr(raw[:cut])
    with pytest.raises(MessageContentError, match='encapsulation'):
        pointcloud2_from_cdr(b'\x00\x07' + raw[2:])


def test_header_stamp_is_rewritten_in_place():
    raw, _, _ = serialized(stamp=5)
    assert header_stamp_ns(raw) == 5
    moved = with_header_stamp(raw, 3_000_000_001)
    assert header_stamp_ns(moved) == 3_000_000_001 and len(moved) == len(raw)
    assert moved[12:] == raw[12:]
    big, _, _ = serialized(little=False, stamp=9)
    assert header_stamp_ns(with_header_stamp(big, 10)) == 10
    assert STORE.deserialize_cdr(with_header_stamp(big, 10), CLOUD).header.stamp.nanosec == 10


def test_header_stamp_is_patched_in_a_bytearray():
    for little in (True, False):
        raw, _, _ = serialized(little=little, stamp=5)
        buffer = bytearray(raw)
        set_header_stamp(buffer, 4_000_000_003)
        assert header_stamp_ns(buffer) == 4_000_000_003 and buffer[12:] == raw[12:]
        assert STORE.deserialize_cdr(bytes(buffer), CLOUD).header.stamp.sec == 4
    with pytest.raises(MessageContentError):
        set_header_stamp(bytearray(raw), -1)
