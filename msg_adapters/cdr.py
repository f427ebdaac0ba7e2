# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Serialized (CDR) messages read and restamped without deserializing their big arrays.

A message whose first field is a std_msgs/Header starts, after the 4-byte CDR encapsulation
header, with its stamp: int32 sec, uint32 nanosec. A bag player can so restamp a 30 MB cloud
without deserializing it, and a live stand-in can keep its messages serialized and patch the 8
stamp bytes in place (set_header_stamp). pointcloud2_from_cdr reads a PointCloud2's small
fields and returns its data as a view of the bytes: rclpy's own deserialization of a 1280 x 720
cloud converts the whole data array (about 190 ms for 18 MB here), rosbags' copies it (about
10 ms).
"""

from __future__ import annotations

from dataclasses import dataclass
import struct

from msg_adapters.errors import MessageContentError
from msg_adapters.factories import ns_to_stamp
import numpy as np

__all__ = ['header_stamp_ns', 'with_header_stamp', 'set_header_stamp', 'pointcloud2_from_cdr',
           'CdrPointCloud2']

_LITTLE, _BIG = b'\x00\x01', b'\x00\x00'


def _layout(raw) -> str:
    if len(raw) < 12:
        raise MessageContentError(f'a serialized message with a header has at least 12 bytes, '
                                  f'got {len(raw)}')
    kind = bytes(raw[:2])
    if kind == _LITTLE:
        return '<iI'
    if kind == _BIG:
        return '>iI'
    raise MessageContentError(f'not plain CDR: encapsulation {kind.hex()} (0001 or 0000 expected)')


def header_stamp_ns(raw) -> int:
    """Return the header stamp [ns] of a serialized message whose first field is a Header."""
    sec, nanosec = struct.unpack_from(_layout(raw), raw, 4)
    return sec * 1_000_000_000 + nanosec


def with_header_stamp(raw, stamp_ns: int) -> bytes:
    """Return a copy of a serialized message with its header stamp set to stamp_ns [ns]."""
    layout = _layout(raw)
    out = bytearray(raw)
    struct.pack_into(layout, out, 4, *ns_to_stamp(stamp_ns))
    return bytes(out)


def set_header_stamp(buffer: bytearray, stamp_ns: int) -> None:
    """Set the header stamp of a serialized message held in a bytearray to stamp_ns [ns]."""
    struct.pack_into(_layout(buffer), buffer, 4, *ns_to_stamp(stamp_ns))


@dataclass(frozen=True)
class CdrHeader:
    """std_msgs/Header as read from CDR: frame_id and stamp (sec, nanosec)."""

    frame_id: str
    stamp: CdrTime


@dataclass(frozen=True)
class CdrTime:
    """builtin_interfaces/Time as read from CDR."""

    sec: int
    nanosec: int


@dataclass(frozen=True)
class CdrPointField:
    """sensor_msgs/PointField as read from CDR."""

    name: str
    offset: int
    datatype: int
    count: int


@dataclass(frozen=True, eq=False)
class CdrPointCloud2:
    """
    A sensor_msgs/PointCloud2 read from its CDR bytes, with `data` a view of them (no copy).

    Same field names as the rclpy and rosbags messages, so the msg_adapters.pointcloud readers
    take it as they are. data: (N,) uint8 read-only view of the serialized message.
    """

    header: CdrHeader
    height: int
    width: int
    fields: tuple
    is_bigendian: bool
    point_step: int
    row_step: int
    data: np.ndarray
    is_dense: bool


class _Cursor:
    """Reads CDR primitives with their alignment (relative to the end of the encapsulation)."""

    def __init__(self, raw, order: str) -> None:
        self.raw, self.order, self.pos = raw, order, 4

    def _take(self, code: str, size: int):
        self.pos += -(self.pos - 4) % size
        if self.pos + size > len(self.raw):
            raise MessageContentError(f'the serialized PointCloud2 ends at byte {len(self.raw)} '
                                      f'before its field at byte {self.pos}')
        value = struct.unpack_from(self.order + code, self.raw, self.pos)[0]
        self.pos += size
        return value

    def uint32(self) -> int:
        return self._take('I', 4)

    def int32(self) -> int:
        return self._take('i', 4)

    def uint8(self) -> int:
        return self._take('B', 1)

    def string(self) -> str:
        length = self.uint32()
        end = self.pos + length
        if length == 0 or end > len(self.raw):
            raise MessageContentError(f'a string of {length} bytes at byte {self.pos} does not '
                                      'fit in the serialized PointCloud2')
        text = bytes(self.raw[self.pos:end - 1]).decode('utf-8', errors='replace')
        self.pos = end
        return text


def pointcloud2_from_cdr(raw) -> CdrPointCloud2:
    """
    Read a serialized sensor_msgs/PointCloud2 (plain CDR, either byte order) without copying data.

    raw: the bytes a raw subscription delivers (or a bag holds). Raises MessageContentError
    when they do not hold a PointCloud2.
    """
    order = _layout(raw)[0]
    cursor = _Cursor(raw, order)
    stamp = CdrTime(cursor.int32(), cursor.uint32())
    header = CdrHeader(cursor.string(), stamp)
    height, width = cursor.uint32(), cursor.uint32()
    count = cursor.uint32()
    if count > 1000:
        raise MessageContentError(f'a PointCloud2 with {count} fields is not plausible')
    fields = []
    for _ in range(count):
        name = cursor.string()
        offset, datatype, repeat = cursor.uint32(), cursor.uint8(), cursor.uint32()
        fields.append(CdrPointField(name, offset, datatype, repeat))
    is_bigendian = bool(cursor.uint8())
    point_step, row_step = cursor.uint32(), cursor.uint32()
    size = cursor.uint32()
    start = cursor.pos
    if start + size > len(raw):
        raise MessageContentError(f'the PointCloud2 data of {size} bytes at byte {start} '
                                  f'runs past the end of the message ({len(raw)} bytes)')
    data = np.frombuffer(raw, dtype=np.uint8, count=size, offset=start)
    cursor.pos = start + size
    is_dense = bool(cursor.uint8()) if cursor.pos < len(raw) else False
    return CdrPointCloud2(header, height, width, tuple(fields), is_bigendian, point_step,
                          row_step, data, is_dense)
