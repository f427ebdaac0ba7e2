# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The parameter schema: rows check types, ranges and choices; files and tables follow it."""

from placing_common.parameters import ParameterSchema, ParameterSpec, SchemaError
import pytest
import yaml

SCHEMA = ParameterSchema('demo_node', [
    ParameterSpec('topic', '/points', 'input', read_only=True),
    ParameterSpec('a.depth', 1.5, 'working depth', 'm', 0.1, 10.0),
    ParameterSpec('a.b.count', 3, 'how many', '', 1, 8),
    ParameterSpec('a.mode', 'fast', 'mode', choices=('fast', 'slow')),
    ParameterSpec('c.enabled', True, 'on or off'),
])


def test_check_types_ranges_and_choices():
    depth = SCHEMA.spec('a.depth')
    assert depth.check(2) is None and depth.check(2.5) is None
    assert 'must be <= 10.0 m' in depth.check(11.0)
    assert 'finite' in depth.check(float('nan'))
    assert 'must be a double' in depth.check('2')
    count = SCHEMA.spec('a.b.count')
    assert 'must be a int' in count.check(2.0) and 'must be >= 1' in count.check(0)
    assert 'must be a bool' in SCHEMA.spec('c.enabled').check(1)
    assert 'one of fast, slow' in SCHEMA.spec('a.mode').check('medium')


def test_bad_rows_and_names_are_refused():
    with pytest.raises(SchemaError, match='default of x'):
        ParameterSpec('x', 20, 'out of its own range', '', 0, 10)
    with pytest.raises(SchemaError, match='twice'):
        ParameterSchema('n', [ParameterSpec('x', 1, 'one'), ParameterSpec('x', 2, 'two')])
    with pytest.raises(SchemaError, match="no parameter 'nope'; it has topic, a.depth"):
        SCHEMA.validate({'nope': 1})
    assert SCHEMA.validate({'a.depth': 2})['a.depth'] == 2.0


def test_params_yaml_nests_the_dotted_names_and_holds_the_defaults():
    tree = yaml.safe_load(SCHEMA.to_params_yaml('a header'))['demo_node']['ros__parameters']
    assert tree == {'topic': '/points', 'a': {'depth': 1.5, 'b': {'count': 3}, 'mode': 'fast'},
                    'c': {'enabled': True}}
    assert '# working depth [m] (0.1 .. 10.0)' in SCHEMA.to_params_yaml()


def test_markdown_has_a_row_per_parameter():
    rows = SCHEMA.to_markdown().splitlines()
    assert len(rows) == 2 + len(SCHEMA.specs)
    assert rows[3] == '| `a.depth` | double | `1.5` | m | 0.1 .. 10.0 | working depth |'
