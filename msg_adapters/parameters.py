# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
ROS parameters <-> plain values: declared with descriptions, units and ranges, validated on set.

A node lists its parameters as ParameterSpec rows, declares them with declare_parameters and
gets a dict of values; a set request that breaks a range, a choice or the node's own check (for
example building its frozen config dataclass) is refused with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)

__all__ = ['ParameterSpec', 'declare_parameters']


@dataclass(frozen=True)
class ParameterSpec:
    """
    One ROS parameter.

    name: dotted parameter name; default: its value (its type fixes the parameter's type);
    description: what it does; unit: e.g. 'm', 'rad', 's' or '' for none; low, high: inclusive
    range for numbers; choices: allowed strings; read_only: cannot change after start.
    """

    name: str
    default: object
    description: str
    unit: str = ''
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    read_only: bool = False

    def check(self, value) -> str | None:
        """Return why value is not allowed, or None when it is."""
        if self.choices and value not in self.choices:
            return f'{self.name} must be one of {", ".join(map(str, self.choices))}, got {value!r}'
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if self.low is not None and value < self.low:
                return f'{self.name} must be >= {self.low} {self.unit}, got {value}'.replace(
                    '  ', ' ')
            if self.high is not None and value > self.high:
                return f'{self.name} must be <= {self.high} {self.unit}, got {value}'.replace(
                    '  ', ' ')
        return None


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


def declare_parameters(node, specs: list[ParameterSpec],
                       on_change: Callable[[dict], str | None] | None = None) -> dict:
    """
    Declare specs on node and return {name: value}.

    on_change(values) is called with the would-be values of every set request that passes the
    ranges; it returns None to accept or a reason to refuse (the node keeps its old values).
    Accepted values are written into the returned dict, so it always holds the current values.
    A value out of range at start-up (from a parameter file) raises ValueError.
    """
    by_name = {spec.name: spec for spec in specs}
    values = {}
    for spec in specs:
        parameter = node.declare_parameter(spec.name, spec.default, _descriptor(spec))
        value = parameter.value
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
            reason = spec.check(parameter.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            proposed[parameter.name] = parameter.value
        reason = on_change(proposed) if on_change is not None else None
        if reason:
            return SetParametersResult(successful=False, reason=reason)
        values.update(proposed)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
    return values
