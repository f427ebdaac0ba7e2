# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The launch file declares every argument it uses or documents, each with a description.

launch and launch_ros are not on PyPI, so the file is read as source: every
LaunchConfiguration names a declared argument, every argument has a description, both nodes get
a parameter file, and each file it defaults to is installed.
"""

import ast
import pathlib
import re

REPO = pathlib.Path(__file__).resolve().parents[1]
LAUNCH = REPO / 'launch' / 'placing.launch.py'


def _arguments() -> dict:
    tree = ast.parse(LAUNCH.read_text(encoding='utf-8'))
    for node in tree.body:
        if isinstance(node, ast.Assign) and node.targets[0].id == 'ARGUMENTS':
            return ast.literal_eval(node.value)
    raise AssertionError('no ARGUMENTS table in the launch file')


def _used() -> set:
    return set(re.findall(r"LaunchConfiguration\('(\w+)'\)", LAUNCH.read_text(encoding='utf-8')))


def test_every_used_argument_is_declared_with_a_description():
    arguments = _arguments()
    assert _used() <= set(arguments), _used() - set(arguments)
    assert set(arguments) <= _used(), f'declared but unused: {set(arguments) - _used()}'
    for name, (_, description) in arguments.items():
        assert len(description) > 10, name


def test_documented_arguments_exist():
    arguments = _arguments()
    text = LAUNCH.read_text(encoding='utf-8') + (REPO / 'README.md').read_text(encoding='utf-8')
    mentioned = set(re.findall(r'placing\.launch\.py((?: \w+:=\S+)+)', text))
    names = {part.split(':=')[0] for group in mentioned for part in group.split()}
    assert names and names <= set(arguments), names - set(arguments)


def test_default_files_are_installed():
    for name, (default, _) in _arguments().items():
        if default.endswith('.yaml'):
            assert (REPO / 'config' / default).is_file(), (name, default)
    assert "'perception_params'" in LAUNCH.read_text() and "'planner_params'" in LAUNCH.read_text()
