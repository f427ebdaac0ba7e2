# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
sensor_msgs/PointCloud2 <-> numpy, for organized (H x W) and unorganized clouds.

Readers accept rclpy messages and rosbags' dataclasses alike. They honour each field's offset and
datatype, point_step, row_step padding and is_bigendian, and return a view of the message's
buffer (no copy) when the layout allows: native byte order and x, y, z float32 side by side.
Invalid points are NaN, inf or (0, 0, 0) (realsense-ros's mark for no depth). A strided read of
native float32 x, y, z at 4-byte aligned offsets (realsense-ros's layout) is one compiled pass
(numba, cached on disk like perception's kernels; warm_up_reader loads it) that gathers the kept
points and their validity together.
"""

from __future__ import annotations

from dataclasses import dataclass
import sys

from msg_adapters.errors import (AdapterError, CloudFieldError, CloudLayoutError,
                                 UnorganizedCloudError)
from msg_adapters.factories import RCLPY, stamp_to_ns
import numba
import numpy as np

__all__ = ['OrganizedCloud', 'pointcloud2_to_organized', 'pointcloud2_to_points',
           'organized_to_pointcloud2', 'points_to_pointcloud2', 'PointFieldType',
           'REALSENSE_POINT_STEP', 'valid_mask', 'warm_up_reader']


class PointFieldType:
    """sensor_msgs/PointField datatype codes."""

    INT8, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 = range(1, 9)


_DTYPES = {
    PointFieldType.INT8: 'i1', PointFieldType.UINT8: 'u1', PointFieldType.INT16: 'i2',
    PointFieldType.UINT16: 'u2', PointFieldType.INT32: 'i4', PointFieldType.UINT32: 'u4',
    PointFieldType.FLOAT32: 'f4', PointFieldType.FLOAT64: 'f8',
}
_FLOATS = (PointFieldType.FLOAT32, PointFieldType.FLOAT64)
REALSENSE_POINT_STEP = 20
_NATIVE_BIG = sys.byteorder == 'big'
_ROWS_AT_ONCE = 4


@dataclass(frozen=True, eq=False)
class OrganizedCloud:
    """
    An organized cloud as arrays, in the cloud's own frame.

    xyz: (H, W, 3) float32 [m], possibly a read-only view of the message buffer;
    valid: (H, W) bool, False where a point is NaN, inf or (0, 0, 0);
    rgb: (H, W, 3) uint8 or None when the cloud has no rgb/rgba field;
    frame_id: header.frame_id; stamp_ns: header.stamp in nanoseconds.
    """

    xyz: np.ndarray
    valid: np.ndarray
    rgb: np.ndarray | None
    frame_id: str
    stamp_ns: int

    @property
    def shape(self) -> tuple[int, int]:
        """Return (height, width)."""
        return self.xyz.shape[:2]


def _field_table(msg) -> dict:
    table = {}
    for field in msg.fields:
        table[str(field.name)] = (int(field.offset), int(field.datatype), int(field.count))
    return table


def _buffer(msg) -> np.ndarray:
    data = msg.data
    if isinstance(data, np.ndarray):
        return data.view(np.uint8).reshape(-1)
    try:
        return np.frombuffer(data, dtype=np.uint8)
    except TypeError:
        return np.asarray(data, dtype=np.uint8)


def _check_layout(msg, table: dict, names: tuple) -> tuple[int, int, int, int]:
    height, width = int(msg.height), int(msg.width)
    point_step, row_step = int(msg.point_step), int(msg.row_step)
    if width <= 0 or height <= 0:
        raise CloudLayoutError(f'the cloud is empty (height {height}, width {width})')
    missing = [name for name in names if name not in table]
    if missing:
        raise CloudFieldError(
            f'the cloud has no field {", ".join(missing)} (fields: {", ".join(table) or "none"})'
            '; x, y and z are needed')
    for name in names:
        offset, datatype, count = table[name]
        if datatype not in _FLOATS:
            raise CloudFieldError(
                f'field {name} has datatype {datatype}; FLOAT32 (7) or FLOAT64 (8) expected')
        if count != 1:
            raise CloudFieldError(f'field {name} has count {count}; 1 expected')
        size = np.dtype(_DTYPES[datatype]).itemsize
        if offset < 0 or offset + size > point_step:
            raise CloudLayoutError(
                f'field {name} at offset {offset} ({size} bytes) does not fit in point_step '
                f'{point_step}')
    if row_step < width * point_step:
        raise CloudLayoutError(
            f'row_step {row_step} is less than width {width} x point_step {point_step}')
    return height, width, point_step, row_step


def _strided(buffer: np.ndarray, offset: int, dtype: np.dtype, shape: tuple,
             strides: tuple) -> np.ndarray:
    view = np.ndarray(shape=shape, dtype=dtype, buffer=buffer, offset=offset, strides=strides)
    view.flags.writeable = False
    return view


def _xyz(msg, table: dict, buffer: np.ndarray, height: int, width: int, point_step: int,
         row_step: int, gather: bool = False) -> np.ndarray:
    """
    Return the (H, W, 3) points: a view of buffer when the layout allows, else a copy.

    gather: return a contiguous copy; when x, y, z are float32 side by side, one strided copy
    of 12-byte records (a per-point memcpy instead of numpy's loop over 3-element rows).
    """
    order = '>' if msg.is_bigendian else '<'
    (ox, tx, _), (oy, ty, _), (oz, tz, _) = table['x'], table['y'], table['z']
    if tx == ty == tz == PointFieldType.FLOAT32 and oy == ox + 4 and oz == ox + 8:
        if gather:
            records = _strided(buffer, ox, np.dtype((np.void, 12)), (height, width),
                               (row_step, point_step))
            xyz = np.ascontiguousarray(records).view(order + 'f4').reshape(height, width, 3)
        else:
            xyz = _strided(buffer, ox, np.dtype(order + 'f4'), (height, width, 3),
                           (row_step, point_step, 4))
        return xyz if bool(msg.is_bigendian) == _NATIVE_BIG else xyz.astype(np.float32)
    xyz = np.empty((height, width, 3), dtype=np.float32)
    for axis, (offset, datatype, _) in enumerate((table['x'], table['y'], table['z'])):
        dtype = np.dtype(order + _DTYPES[datatype])
        xyz[..., axis] = _strided(buffer, offset, dtype, (height, width),
                                  (row_step, point_step))
    return xyz


def _rgb(msg, table: dict, buffer: np.ndarray, height: int, width: int, point_step: int,
         row_step: int) -> np.ndarray | None:
    name = 'rgb' if 'rgb' in table else 'rgba' if 'rgba' in table else None
    if name is None:
        return None
    offset, datatype, _ = table[name]
    if datatype not in (PointFieldType.FLOAT32, PointFieldType.UINT32, PointFieldType.INT32):
        raise CloudFieldError(f'field {name} has datatype {datatype}; a packed 32-bit colour '
                              '(FLOAT32 or UINT32) expected')
    if offset < 0 or offset + 4 > point_step:
        raise CloudLayoutError(f'field {name} at offset {offset} does not fit in point_step '
                               f'{point_step}')
    order = '>' if msg.is_bigendian else '<'
    packed = _strided(buffer, offset, np.dtype(order + 'u4'), (height, width),
                      (row_step, point_step))
    rgb = np.empty((height, width, 3), dtype=np.uint8)
    rgb[..., 0] = (packed >> 16) & 0xFF
    rgb[..., 1] = (packed >> 8) & 0xFF
    rgb[..., 2] = packed & 0xFF
    return rgb


_ONES = {np.dtype(np.float32): np.ones(3, np.float32), np.dtype(np.float64): np.ones(3)}


def valid_mask(xyz: np.ndarray) -> np.ndarray:
    """
    Return (...,) bool for (..., 3) points: finite and not realsense's (0, 0, 0).

    One pass and a matrix-vector product: s = |x| + |y| + |z| is NaN or inf when a coordinate
    is, and 0 only for (0, 0, 0), so a point is valid where 0 < s < inf (coordinates beyond
    1e38 m, whose sum overflows, count as invalid too).
    """
    xyz = np.asarray(xyz)
    if xyz.dtype not in _ONES:
        xyz = xyz.astype(np.float64)
    with np.errstate(over='ignore', invalid='ignore'):  # the overflow is the test
        total = np.abs(xyz).reshape(-1, 3) @ _ONES[xyz.dtype]
    return ((total > 0) & (total < np.inf)).reshape(xyz.shape[:-1])


def _read(msg, with_rgb: bool, stride: int = 1):
    """Return the (H, W, 3) points (a view when stride is 1), their rgb and validity or None."""
    table = _field_table(msg)
    height, width, point_step, row_step = _check_layout(msg, table, ('x', 'y', 'z'))
    buffer = _buffer(msg)
    needed = (height - 1) * row_step + width * point_step
    if buffer.size < needed:
        raise CloudLayoutError(
            f'data holds {buffer.size} bytes; height {height} x row_step {row_step} needs '
            f'{height * row_step} ({needed} without padding after the last row)')
    if stride > 1:
        # Plain subsampling (thesis Eq. 3.1) by reading every stride-th row and column.
        height, width = -(-height // stride), -(-width // stride)
        point_step, row_step = point_step * stride, row_step * stride
        words = _float_words(msg, table, buffer, point_step, row_step)
        if words is not None:
            xyz = np.empty((height, width, 3), np.float32)
            valid = np.empty((height, width), bool)
            _gather_points(words, table['x'][0] // 4, row_step // 4, point_step // 4, xyz,
                           valid)
            rgb = (_rgb(msg, table, buffer, height, width, point_step, row_step) if with_rgb
                   else None)
            return xyz, rgb, valid
    xyz = _xyz(msg, table, buffer, height, width, point_step, row_step, gather=stride > 1)
    rgb = _rgb(msg, table, buffer, height, width, point_step, row_step) if with_rgb else None
    return xyz, rgb, None


def _float_words(msg, table: dict, buffer: np.ndarray, point_step: int,
                 row_step: int) -> np.ndarray | None:
    """
    Return buffer as aligned native float32 words when x, y, z can be read from them, or None.

    That is: x, y, z float32 side by side at a 4-byte multiple offset, in native byte order,
    with point_step and row_step multiples of 4.
    """
    (ox, tx, _), (oy, ty, _), (oz, tz, _) = table['x'], table['y'], table['z']
    if not (tx == ty == tz == PointFieldType.FLOAT32 and oy == ox + 4 and oz == ox + 8):
        return None
    if bool(msg.is_bigendian) != _NATIVE_BIG or (ox | point_step | row_step) % 4:
        return None
    usable = buffer.size - buffer.size % 4
    if not buffer.flags.c_contiguous or buffer.ctypes.data % 4:
        return None
    words = buffer[:usable].view(np.float32)
    words.flags.writeable = False  # one kernel signature whether the message owns its data
    return words if words.flags.aligned else None


@numba.njit(cache=True, nogil=True)
def _gather_points(words, first, row_words, point_words, xyz, valid):
    """
    Copy the (h, w) points at words[first + i * row_words + j * point_words + 0..2] into xyz.

    valid: (h, w) bool, valid_mask's rule: 0 < |x| + |y| + |z| < inf in float32. Four rows
    are read side by side, column by column: four streams of cache lines in flight at once
    read a strided message 1.5 times faster than one.
    """
    height, width = valid.shape
    for top in range(0, height, _ROWS_AT_ONCE):
        bottom = min(top + _ROWS_AT_ONCE, height)
        for j in range(width):
            for i in range(top, bottom):
                k = first + i * row_words + j * point_words
                x, y, z = words[k], words[k + 1], words[k + 2]
                xyz[i, j, 0] = x
                xyz[i, j, 1] = y
                xyz[i, j, 2] = z
                total = (abs(x) + abs(y)) + abs(z)
                valid[i, j] = total > 0 and total < np.inf


def warm_up_reader() -> None:
    """Load (or compile, the first time) the strided read's kernel, as a node does at start."""
    words = np.zeros(8 * 8 * 4, np.float32)
    words.flags.writeable = False
    _gather_points(words, 0, 8 * 4 * 2, 4 * 2, np.empty((4, 4, 3), np.float32),
                   np.empty((4, 4), bool))


def pointcloud2_to_organized(msg, *, with_rgb: bool = True, stride: int = 1) -> OrganizedCloud:
    """
    Return an organized PointCloud2 as an OrganizedCloud.

    stride > 1 keeps every stride-th row and column (plain subsampling): an H x W cloud becomes
    ceil(H / stride) x ceil(W / stride), gathered into a contiguous array of only those points
    (nothing else of the message is copied). stride 1 returns a view of the message buffer.

    Raises UnorganizedCloudError for height 1 (realsense-ros publishes organized clouds only with
    pointcloud.ordered_pc:=true), CloudFieldError and CloudLayoutError for malformed messages.
    """
    if int(msg.height) * int(msg.width) == 0:
        raise CloudLayoutError(
            f'the cloud is empty (height {int(msg.height)}, width {int(msg.width)})')
    if int(msg.height) == 1:
        raise UnorganizedCloudError(
            f'the cloud is unorganized (height 1, width {int(msg.width)}); an organized H x W '
            'cloud is needed: start realsense-ros with pointcloud.ordered_pc:=true')
    if int(stride) < 1:
        raise AdapterError(f'stride must be a positive integer, got {stride}')
    # stride > 1: the kept 1 / stride^2 of the points are gathered once (contiguous).
    xyz, rgb, valid = _read(msg, with_rgb, int(stride))
    return OrganizedCloud(xyz=xyz, valid=valid_mask(xyz) if valid is None else valid, rgb=rgb,
                          frame_id=str(msg.header.frame_id),
                          stamp_ns=stamp_to_ns(msg.header.stamp))


def pointcloud2_to_points(msg) -> tuple[np.ndarray, np.ndarray]:
    """Return any PointCloud2's points as (N, 3) float32 [m] and their (N,) validity."""
    if int(msg.height) * int(msg.width) == 0:
        empty = np.zeros((0, 3), dtype=np.float32)
        return empty, np.zeros(0, dtype=bool)
    xyz, _, _ = _read(msg, with_rgb=False)
    points = xyz.reshape(-1, 3)
    return points, valid_mask(points)


def _pack(xyz: np.ndarray, rgb: np.ndarray | None, valid: np.ndarray | None) -> tuple:
    count = xyz.shape[0] * xyz.shape[1]
    if rgb is None:
        data = np.empty((count, 3), dtype='<f4')
        data[:] = xyz.reshape(count, 3)
        if valid is not None:
            data[~valid.reshape(count)] = 0.0
        fields = [('x', 0, PointFieldType.FLOAT32, 1), ('y', 4, PointFieldType.FLOAT32, 1),
                  ('z', 8, PointFieldType.FLOAT32, 1)]
        return data, fields, 12
    words = np.zeros((count, REALSENSE_POINT_STEP // 4), dtype='<u4')
    points = words[:, :3].view('<f4')
    points[:] = xyz.reshape(count, 3)
    if valid is not None:
        points[~valid.reshape(count)] = 0.0
    colour = np.asarray(rgb, dtype=np.uint8).reshape(count, 3).astype(np.uint32)
    words[:, 4] = (colour[:, 0] << 16) | (colour[:, 1] << 8) | colour[:, 2]
    fields = [('x', 0, PointFieldType.FLOAT32, 1), ('y', 4, PointFieldType.FLOAT32, 1),
              ('z', 8, PointFieldType.FLOAT32, 1), ('rgb', 16, PointFieldType.FLOAT32, 1)]
    return words, fields, REALSENSE_POINT_STEP


def organized_to_pointcloud2(xyz: np.ndarray, rgb: np.ndarray | None = None, *,
                             frame_id: str, stamp_ns: int, valid: np.ndarray | None = None,
                             factory=RCLPY):
    """
    Build an organized PointCloud2 in realsense-ros's layout.

    xyz: (H, W, 3) [m]; rgb: (H, W, 3) uint8 or None; valid: (H, W) bool, invalid points are
    written as (0, 0, 0) like realsense-ros. With rgb the layout is realsense-ros's (x, y, z
    float32 at 0, 4, 8, rgb at 16, point_step 20), without it x, y, z in 12 bytes.
    factory: msg_adapters.factories.RCLPY (default) or a RosbagsFactory.
    """
    xyz = np.asarray(xyz)
    if xyz.ndim != 3 or xyz.shape[2] != 3 or xyz.shape[0] < 1 or xyz.shape[1] < 1:
        raise CloudLayoutError(f'xyz must be H x W x 3, got shape {xyz.shape}')
    height, width = xyz.shape[:2]
    if rgb is not None and np.shape(rgb) != (height, width, 3):
        raise CloudLayoutError(f'rgb must be {height} x {width} x 3, got {np.shape(rgb)}')
    if valid is not None and np.shape(valid) != (height, width):
        raise CloudLayoutError(f'valid must be {height} x {width}, got {np.shape(valid)}')
    data, fields, point_step = _pack(xyz, rgb, valid)
    dense = bool(valid_mask(np.asarray(xyz, np.float32)).all()) if valid is None else bool(
        np.all(valid))
    return factory.pointcloud2(
        header=factory.header(frame_id, stamp_ns), height=height, width=width, fields=fields,
        is_bigendian=False, point_step=point_step, row_step=point_step * width, data=data,
        is_dense=dense)


def points_to_pointcloud2(points: np.ndarray, *, frame_id: str, stamp_ns: int,
                          factory=RCLPY):
    """Build an unorganized (height 1) x, y, z float32 PointCloud2 from (N, 3) points [m]."""
    points = np.asarray(points, dtype=np.float32)
    if points.ndim != 2 or points.shape[1] != 3:
        raise CloudLayoutError(f'points must be N x 3, got shape {points.shape}')
    count = points.shape[0]
    data, fields, point_step = _pack(points.reshape(1, count, 3), None, None)
    return factory.pointcloud2(
        header=factory.header(frame_id, stamp_ns), height=1, width=count, fields=fields,
        is_bigendian=False, point_step=point_step, row_step=point_step * count, data=data,
        is_dense=bool(valid_mask(points).all()))
