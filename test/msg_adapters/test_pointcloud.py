# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""PointCloud2 <-> numpy on clouds built independently of the adapter's own writer."""

import warnings

from msg_adapters.errors import CloudFieldError, CloudLayoutError, UnorganizedCloudError
from msg_adapters.factories import RosbagsFactory
from msg_adapters.pointcloud import (organized_to_pointcloud2, pointcloud2_to_organized,
                                     pointcloud2_to_points, PointFieldType,
                                     points_to_pointcloud2, REALSENSE_POINT_STEP, valid_mask)
import numpy as np
import pytest
from rosbags.typesys import get_typestore, Stores

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
CLOUD = 'sensor_msgs/msg/PointCloud2'
F32, F64, U16 = PointFieldType.FLOAT32, PointFieldType.FLOAT64, PointFieldType.UINT16


def hand_built(xyz, *, offsets=(0, 4, 8), types=(F32, F32, F32), point_step=16,
               row_pad=0, big_endian=False, rgb=None, rgb_offset=12, height=None):
    """Encode (H, W, 3) points with numpy's structured dtypes, not with msg_adapters."""
    xyz = np.asarray(xyz)
    h, w = xyz.shape[:2]
    order = '>' if big_endian else '<'
    names, formats, offs = [], [], []
    for name, offset, datatype in zip('xyz', offsets, types):
        names.append(name)
        formats.append(order + ('f4' if datatype == F32 else 'f8' if datatype == F64 else 'u2'))
        offs.append(offset)
    if rgb is not None:
        names.append('rgb')
        formats.append(order + 'u4')
        offs.append(rgb_offset)
    dtype = np.dtype({'names': names, 'formats': formats, 'offsets': offs,
                      'itemsize': point_step})
    row_step = w * point_step + row_pad
    data = np.zeros(h * row_step, dtype=np.uint8)
    rows = np.ndarray((h, w), dtype=dtype, buffer=data, strides=(row_step, point_step))
    for axis, name in enumerate('xyz'):
        rows[name] = xyz[..., axis]
    if rgb is not None:
        rgb = rgb.astype(np.uint32)
        rows['rgb'] = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    types_store = TYPESTORE.types
    fields = [types_store['sensor_msgs/msg/PointField'](name=n, offset=o, datatype=d, count=1)
              for n, o, d in zip('xyz', offsets, types)]
    if rgb is not None:
        fields.append(types_store['sensor_msgs/msg/PointField'](
            name='rgb', offset=rgb_offset, datatype=F32, count=1))
    header = types_store['std_msgs/msg/Header'](
        stamp=types_store['builtin_interfaces/msg/Time'](sec=12, nanosec=345), frame_id='cam')
    return types_store[CLOUD](header=header, height=h if height is None else height, width=w,
                              fields=fields, is_bigendian=big_endian, point_step=point_step,
                              row_step=row_step, data=data, is_dense=False)


@pytest.fixture
def points():
    rng = np.random.default_rng(7)
    xyz = rng.uniform(-2, 2, size=(6, 5, 3)).astype(np.float32)
    xyz[..., 2] = np.abs(xyz[..., 2]) + 0.3
    return xyz


def test_realsense_layout_round_trip_with_rgb(points):
    rgb = np.random.default_rng(1).integers(0, 256, size=points.shape, dtype=np.uint8)
    msg = organized_to_pointcloud2(points, rgb, frame_id='camera_depth_optical_frame',
                                   stamp_ns=1_700_000_000_123_456_789,
                                   factory=RosbagsFactory(TYPESTORE))
    assert msg.point_step == REALSENSE_POINT_STEP and msg.row_step == 20 * points.shape[1]
    layout = [(f.name, f.offset) for f in msg.fields]
    assert layout == [('x', 0), ('y', 4), ('z', 8), ('rgb', 16)]
    cloud = pointcloud2_to_organized(msg)
    np.testing.assert_array_equal(cloud.xyz, points)
    np.testing.assert_array_equal(cloud.rgb, rgb)
    assert cloud.valid.all()
    assert cloud.frame_id == 'camera_depth_optical_frame'
    assert cloud.stamp_ns == 1_700_000_000_123_456_789


def test_round_trip_without_rgb_through_cdr(points):
    msg = organized_to_pointcloud2(points, frame_id='cam', stamp_ns=5,
                                   factory=RosbagsFactory(TYPESTORE))
    raw = TYPESTORE.serialize_cdr(msg, CLOUD)
    cloud = pointcloud2_to_organized(TYPESTORE.deserialize_cdr(raw, CLOUD))
    np.testing.assert_array_equal(cloud.xyz, points)
    assert cloud.rgb is None


def test_reader_is_a_view_of_the_message_buffer(points):
    msg = hand_built(points)
    cloud = pointcloud2_to_organized(msg)
    assert np.shares_memory(cloud.xyz, msg.data)
    assert not cloud.xyz.flags.writeable


def test_row_padding_and_point_padding(points):
    msg = hand_built(points, point_step=28, row_pad=13)
    np.testing.assert_array_equal(pointcloud2_to_organized(msg).xyz, points)


def test_shuffled_offsets_and_mixed_datatypes(points):
    msg = hand_built(points, offsets=(16, 0, 8), types=(F32, F64, F32), point_step=24)
    cloud = pointcloud2_to_organized(msg)
    np.testing.assert_allclose(cloud.xyz, points, rtol=0, atol=1e-6)


@pytest.mark.parametrize('big_endian', [False, True])
def test_both_byte_orders(points, big_endian):
    rgb = np.full(points.shape, 200, dtype=np.uint8)
    rgb[..., 1] = 17
    msg = hand_built(points, big_endian=big_endian, rgb=rgb, point_step=20, rgb_offset=16)
    cloud = pointcloud2_to_organized(msg)
    np.testing.assert_array_equal(cloud.xyz, points)
    np.testing.assert_array_equal(cloud.rgb, rgb)
    assert cloud.xyz.dtype == np.float32 and cloud.xyz.dtype.isnative


def test_realsense_zero_points_and_nan_are_invalid(points):
    points[0, 0] = 0.0
    points[1, 2] = np.nan
    points[2, 3, 0] = np.inf
    points[3, 1] = (0.0, 0.0, 0.7)
    cloud = pointcloud2_to_organized(hand_built(points))
    expected = np.ones(points.shape[:2], dtype=bool)
    expected[0, 0] = expected[1, 2] = expected[2, 3] = False
    np.testing.assert_array_equal(cloud.valid, expected)


def test_writer_marks_invalid_points_as_zero(points):
    valid = np.ones(points.shape[:2], dtype=bool)
    valid[2, 2] = False
    msg = organized_to_pointcloud2(points, frame_id='cam', stamp_ns=0, valid=valid,
                                   factory=RosbagsFactory(TYPESTORE))
    cloud = pointcloud2_to_organized(msg)
    np.testing.assert_array_equal(cloud.xyz[2, 2], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(cloud.valid, valid)
    assert not msg.is_dense


def test_stride_is_plain_subsampling(points):
    msg = hand_built(points, row_pad=8)
    cloud = pointcloud2_to_organized(msg, stride=4)
    np.testing.assert_array_equal(cloud.xyz, points[::4, ::4])
    # only the kept points are copied, into one contiguous array
    assert cloud.xyz.flags.c_contiguous and not np.shares_memory(cloud.xyz, msg.data)
    assert cloud.xyz.nbytes == points[::4, ::4].nbytes


def _special_points(shape, seed):
    """(H, W, 3) float32 points with NaN, inf, (0, 0, 0), -0 and tiny coordinates mixed in."""
    rng = np.random.default_rng(seed)
    xyz = rng.normal(size=shape).astype(np.float32)
    special = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 1e-30, 3e38, 2.0], np.float32)
    chosen = rng.random(shape) < 0.3
    xyz[chosen] = rng.choice(special, size=int(chosen.sum()))
    xyz[rng.random(shape[:2]) < 0.1] = 0.0
    return xyz


@pytest.mark.filterwarnings('ignore:overflow encountered')  # 3e38 + 3e38: invalid
@pytest.mark.parametrize('stride', [2, 3, 4, 5])
@pytest.mark.parametrize('layout', [
    {'point_step': 20, 'rgb_offset': 16},  # realsense-ros: the compiled strided read
    {'point_step': 16, 'row_pad': 8},  # padded rows, still the compiled read
    {'point_step': 24, 'offsets': (4, 8, 12)},  # x not at 0, still the compiled read
    {'point_step': 16, 'offsets': (2, 6, 10)},  # x not 4-byte aligned: numpy's read
    {'point_step': 20, 'rgb_offset': 16, 'big_endian': True},  # byte-swapped: numpy's read
])
def test_stride_read_equals_full_read_subsampled(stride, layout):
    xyz = _special_points((23, 37, 3), seed=stride)
    rgb = np.random.default_rng(3).integers(0, 256, size=xyz.shape, dtype=np.uint8)
    msg = hand_built(xyz, rgb=rgb if 'rgb_offset' in layout else None, **layout)
    full = pointcloud2_to_organized(msg)
    cloud = pointcloud2_to_organized(msg, stride=stride)
    np.testing.assert_array_equal(cloud.xyz, full.xyz[::stride, ::stride])
    np.testing.assert_array_equal(cloud.valid, full.valid[::stride, ::stride])
    np.testing.assert_array_equal(cloud.valid, valid_mask(cloud.xyz))
    if 'rgb_offset' in layout:
        np.testing.assert_array_equal(cloud.rgb, rgb[::stride, ::stride])
    assert cloud.xyz.flags.c_contiguous and cloud.xyz.dtype == np.float32
    assert cloud.xyz.dtype.isnative


def test_valid_mask_matches_its_definition():
    rng = np.random.default_rng(7)
    xyz = rng.normal(size=(2000, 3)).astype(np.float32)
    special = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 1e-30, 3.0], np.float32)
    xyz[:1500] = rng.choice(special, size=(1500, 3))
    expected = np.isfinite(xyz).all(axis=-1) & np.any(xyz != 0, axis=-1)
    np.testing.assert_array_equal(valid_mask(xyz), expected)
    np.testing.assert_array_equal(valid_mask(xyz.astype(np.float64)), expected)
    np.testing.assert_array_equal(valid_mask(xyz.reshape(40, 50, 3)), expected.reshape(40, 50))


def test_valid_mask_refuses_huge_coordinates_without_a_warning():
    xyz = np.array([[3e38, 3e38, 3e38], [1.0, 2.0, 3.0], [np.inf, 0.0, 1.0]], np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        np.testing.assert_array_equal(valid_mask(xyz), [False, True, False])


def test_unorganized_cloud_is_refused_with_advice(points):
    msg = hand_built(points.reshape(1, -1, 3))
    with pytest.raises(UnorganizedCloudError, match='ordered_pc'):
        pointcloud2_to_organized(msg)
    flat, valid = pointcloud2_to_points(msg)
    np.testing.assert_array_equal(flat, points.reshape(-1, 3))
    assert valid.all()


def test_missing_field_is_named(points):
    msg = hand_built(points)
    msg.fields = [f for f in msg.fields if f.name != 'y']
    with pytest.raises(CloudFieldError, match='no field y'):
        pointcloud2_to_organized(msg)


def test_integer_coordinates_are_refused(points):
    msg = hand_built(points, types=(U16, F32, F32))
    with pytest.raises(CloudFieldError, match='field x has datatype 4'):
        pointcloud2_to_organized(msg)


def test_short_data_is_refused(points):
    msg = hand_built(points)
    msg.data = msg.data[:-17]
    with pytest.raises(CloudLayoutError, match='data holds'):
        pointcloud2_to_organized(msg)


def test_row_step_smaller_than_a_row_is_refused(points):
    msg = hand_built(points)
    msg.row_step = msg.point_step * msg.width - 1
    with pytest.raises(CloudLayoutError, match='row_step'):
        pointcloud2_to_organized(msg)


def test_field_beyond_point_step_is_refused(points):
    msg = hand_built(points)
    msg.point_step = 8
    msg.row_step = 8 * msg.width
    with pytest.raises(CloudLayoutError, match='does not fit'):
        pointcloud2_to_organized(msg)


def test_empty_cloud():
    msg = points_to_pointcloud2(np.zeros((0, 3)), frame_id='world', stamp_ns=0,
                                factory=RosbagsFactory(TYPESTORE))
    flat, valid = pointcloud2_to_points(msg)
    assert flat.shape == (0, 3) and valid.shape == (0,)
    with pytest.raises(CloudLayoutError, match='empty'):
        pointcloud2_to_organized(msg)


def test_rclpy_messages_are_read_alike(points):
    pytest.importorskip('rclpy')
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2
    raw = TYPESTORE.serialize_cdr(hand_built(points, row_pad=4), CLOUD)
    msg = deserialize_message(bytes(raw), PointCloud2)
    np.testing.assert_array_equal(pointcloud2_to_organized(msg).xyz, points)
    rebuilt = organized_to_pointcloud2(points, frame_id='cam', stamp_ns=3)
    assert isinstance(rebuilt, PointCloud2)
    np.testing.assert_array_equal(pointcloud2_to_organized(rebuilt).xyz, points)
