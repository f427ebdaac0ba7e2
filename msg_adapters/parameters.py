# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
ROS parameters <-> plain values: declared with descriptions, units and ranges, validated on set.

A node's parameters are one placing_common.parameters.ParameterSchema (or a list of
ParameterSpec rows); declare_parameters declares them and returns a dict of values; a set
request that breaks a type, a range, a choice or the node's own check (for example building its
frozen config dataclass) is refused with the reason.
"""

from __future__ import annotations

from typing import Callable, Iterable

from placing_common.parameters import ParameterSpec
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

__all__ = ['ParameterSpec', 'declare_parameters']


def _descriptor(spec: ParameterSpec):
    text = spec.description + (f' [{spec.unit}]' if spec.unit else '')
    if spec.choices:
        text += f' (one of: {", ".join(map(str, spec.choices))})'
    descriptor = ParameterDescriptor(description=text, read_only=spec.read_only)
    if isinstance(spec.default, bool) or spec.low is None or spec.high is None:
        return descriptor
    if isinstance(spec.default, int):
        descriptor.integer_range = [IntegerRange(from_value=int(spec.low),
                                                 to_value=int(spec.high), step=1)]
    elif isinstance(spec.default, float):
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    return descriptor


def _plain(spec: ParameterSpec, value):
    if isinstance(spec.default, tuple):
        return tuple(value or ())
    return value


def _declare(node, spec: ParameterSpec):
    """Declare one parameter; return its value (a string array as a tuple)."""
    if isinstance(spec.default, tuple) and not spec.default:
        # An empty list has no type of its own: declare the type, and read an unset one as ().
        node.declare_parameter(spec.name, Parameter.Type.STRING_ARRAY, _descriptor(spec))
        try:
            return _plain(spec, node.get_parameter(spec.name).value)
        except ParameterUninitializedException:
            return ()
    default = list(spec.default) if isinstance(spec.default, tuple) else spec.default
    return _plain(spec, node.declare_parameter(spec.name, default, _descriptor(spec)).value)


def declare_parameters(node, specs: Iterable[ParameterSpec],
                       on_change: Callable[[dict], str | None] | None = None) -> dict:
    """
    Declare specs on node and return {name: value}.

    on_change(values) is called with the would-be values of every set request that passes the
    ranges; it returns None to accept or a reason to refuse (the node keeps its old values).
    Accepted values are written into the returned dict, so it always holds the current values.
    A value out of range at start-up (from a parameter file) raises ValueError.
    """
    specs = list(specs)
    by_name = {spec.name: spec for spec in specs}
    values = {}
    for spec in specs:
        value = _declare(node, spec)
        reason = spec.check(value)
        if reason:
            raise ValueError(reason)
        values[spec.name] = value
    if on_change is not None:
        reason = on_change(dict(values))
        if reason:
            raise ValueError(reason)

    def callback(parameters):
        proposed = dict(values)
        for parameter in parameters:
            spec = by_name.get(parameter.name)
            if spec is None:
                continue
            value = _plain(spec, parameter.value)
            reason = spec.check(value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            proposed[parameter.name] = value
        reason = on_change(proposed) if on_change is not None else None
        if reason:
            return SetParametersResult(successful=False, reason=reason)
        values.update(proposed)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
    return values
