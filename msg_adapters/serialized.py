# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Publishing a serialized message kept in a bytearray, without copying it in Python first.

rclpy's Publisher.publish takes serialized messages as bytes only, so a stand-in for a camera
that restamps a 18 MB cloud would copy it twice per frame (into a bytearray to patch the stamp,
back into bytes). Its binding's publish_raw takes a bytearray as well: with
msg_adapters.cdr.set_header_stamp the stamp is patched in place and the only copy left is the
binding's own (into the rmw serialized message). Where that binding is not reachable the
bytearray is published as bytes (one more copy).
"""

from __future__ import annotations

__all__ = ['publish_serialized']


def publish_serialized(publisher, buffer: bytes | bytearray) -> None:
    """Publish a serialized message (bytes or bytearray) on an rclpy publisher of its type."""
    if isinstance(buffer, bytes):
        publisher.publish(buffer)
        return
    binding = getattr(publisher, '_Publisher__publisher', None)
    if binding is None or not hasattr(binding, 'publish_raw'):
        publisher.publish(bytes(buffer))
        return
    with publisher.handle:
        binding.publish_raw(buffer)
