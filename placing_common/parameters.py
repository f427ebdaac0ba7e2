# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
One parameter schema per node, in the spirit of ROS 2's generate_parameter_library.

A node's parameters are one table of ParameterSpec rows (name, default and so type, unit,
range or choices, description, read-only). From that table alone come:

- the ROS declarations with descriptors and ranges (msg_adapters.parameters.declare_parameters),
- the validation of every value, at start and on each set request (ParameterSpec.check),
- the node's parameter file in config/ (ParameterSchema.to_params_yaml; a test compares),
- the README's parameter table (ParameterSchema.to_markdown; a test compares).

Pure Python: no rclpy, so the cores and the tools can read a schema without ROS.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

__all__ = ['ParameterSpec', 'ParameterSchema', 'SchemaError']

_TYPES = {bool: 'bool', int: 'int', float: 'double', str: 'string',
          tuple: 'string_array'}


class SchemaError(ValueError):
    """A parameter value (or a schema row) that breaks the schema; the message says which."""


@dataclass(frozen=True)
class ParameterSpec:
    """
    One ROS parameter.

    name: dotted parameter name; default: its value (its Python type, bool, int, float, str or
    a tuple of str, is the parameter's type); description: what it does; unit: e.g. 'm', 'rad',
    's', '' for none; low, high: inclusive range of a number; choices: the allowed values;
    read_only: fixed after start.
    """

    name: str
    default: object
    description: str
    unit: str = ''
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    read_only: bool = False

    def __post_init__(self) -> None:
        """Refuse a row whose default breaks its own range or choices."""
        if type(self.default) not in _TYPES:
            raise SchemaError(f'{self.name}: default {self.default!r} is not bool, int, float, '
                              'str or a tuple of str')
        reason = self.check(self.default)
        if reason:
            raise SchemaError(f'the default of {reason}')

    @property
    def type_name(self) -> str:
        """ROS type name: bool, int, double or string."""
        return _TYPES[type(self.default)]

    def check(self, value) -> str | None:
        """Return why value is not allowed, or None when it is."""
        kind = type(self.default)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is tuple and isinstance(value, list):
            value = tuple(value)
        if kind is tuple and not (isinstance(value, tuple)
                                  and all(isinstance(v, str) for v in value)):
            return f'{self.name} must be a list of strings, got {value!r}'
        if type(value) is not kind:
            return (f'{self.name} must be a {self.type_name}, got {value!r} '
                    f'({type(value).__name__})')
        if self.choices and value not in self.choices:
            return f'{self.name} must be one of {", ".join(map(str, self.choices))}, got {value!r}'
        if kind in (int, float):
            if kind is float and not math.isfinite(value):
                return f'{self.name} must be finite, got {value}'
            unit = f' {self.unit}' if self.unit else ''
            if self.low is not None and value < self.low:
                return f'{self.name} must be >= {self.low}{unit}, got {value}'
            if self.high is not None and value > self.high:
                return f'{self.name} must be <= {self.high}{unit}, got {value}'
        return None

    def range_text(self) -> str:
        """Return the range or choices as text ('1 .. 8', 'reliable, best_effort', '')."""
        if self.choices:
            return ', '.join(map(str, self.choices))
        if self.low is not None or self.high is not None:
            low = '' if self.low is None else _number(self.low)
            high = '' if self.high is None else _number(self.high)
            return f'{low} .. {high}'
        return ''


@dataclass(frozen=True)
class ParameterSchema:
    """The parameters of one node: node name and its ParameterSpec rows, in order."""

    node: str
    specs: tuple

    def __post_init__(self) -> None:
        """Refuse duplicate names."""
        object.__setattr__(self, 'specs', tuple(self.specs))
        names = [spec.name for spec in self.specs]
        if len(set(names)) != len(names):
            raise SchemaError(f'{self.node}: parameters named twice: '
                              f'{sorted({n for n in names if names.count(n) > 1})}')

    def __iter__(self):
        """Iterate over the rows."""
        return iter(self.specs)

    def spec(self, name: str) -> ParameterSpec:
        """Return the row of name; SchemaError naming the known ones if there is none."""
        for spec in self.specs:
            if spec.name == name:
                return spec
        raise SchemaError(f'{self.node} has no parameter {name!r}; it has '
                          f'{", ".join(s.name for s in self.specs)}')

    def defaults(self) -> dict:
        """Return {name: default}."""
        return {spec.name: spec.default for spec in self.specs}

    def validate(self, values: dict) -> dict:
        """Return defaults updated by values; SchemaError on an unknown name or a bad value."""
        out = self.defaults()
        for name, value in values.items():
            reason = self.spec(name).check(value)
            if reason:
                raise SchemaError(reason)
            default = self.spec(name).default
            out[name] = (float(value) if isinstance(default, float)
                         else tuple(value) if isinstance(default, tuple) else value)
        return out

    def to_params_yaml(self, header: str = '') -> str:
        """Return the node's parameter file: every default, nested by the dotted names."""
        lines = [f'# {line}'.rstrip() for line in header.splitlines()]
        lines += [f'{self.node}:', '  ros__parameters:']
        opened: list[str] = []
        for spec in self.specs:
            *groups, leaf = spec.name.split('.')
            common = 0
            while common < min(len(groups), len(opened)) and groups[common] == opened[common]:
                common += 1
            opened = opened[:common]
            for group in groups[common:]:
                lines.append('    ' + '  ' * len(opened) + f'{group}:')
                opened.append(group)
            indent = '    ' + '  ' * len(groups)
            unit = f' [{spec.unit}]' if spec.unit else ''
            limits = f' ({spec.range_text()})' if spec.range_text() else ''
            lines.append(f'{indent}# {spec.description}{unit}{limits}'
                         + (' (read-only)' if spec.read_only else ''))
            lines.append(f'{indent}{leaf}: {_yaml_value(spec.default)}')
        return '\n'.join(lines) + '\n'

    def to_markdown(self) -> str:
        """Return the README's table of the parameters."""
        rows = ['| parameter | type | default | unit | range | what |',
                '| --- | --- | --- | --- | --- | --- |']
        for spec in self.specs:
            what = spec.description + (' (read-only)' if spec.read_only else '')
            rows.append(f'| `{spec.name}` | {spec.type_name} | `{spec.default!r}` | '
                        f'{spec.unit} | {spec.range_text()} | {what} |')
        return '\n'.join(rows) + '\n'


def _number(value: float) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def _yaml_value(value) -> str:
    if isinstance(value, tuple):
        return '[' + ', '.join(_yaml_value(v) for v in value) + ']'
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return "''" if not value else ("'" + value.replace("'", "''") + "'")
    return repr(value)
