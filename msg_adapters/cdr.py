# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The header stamp of a serialized (CDR) message, read and rewritten in place.

A message whose first field is a std_msgs/Header starts, after the 4-byte CDR encapsulation
header, with its stamp: int32 sec, uint32 nanosec. A bag player can so restamp a 30 MB cloud
without deserializing it.
"""

from __future__ import annotations

import struct

from msg_adapters.errors import MessageContentError
from msg_adapters.factories import ns_to_stamp

__all__ = ['header_stamp_ns', 'with_header_stamp']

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
