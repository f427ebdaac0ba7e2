# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The nodes' parameter files, the README tables and the config dataclasses follow the schemas."""

import pathlib

from placing_perception.parameters import perception_config, SCHEMA as PERCEPTION
from placing_perception.pipeline import PerceptionConfig
from placing_tools.params import generated_files, main, readme_with_tables
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.mark.parametrize('name', sorted(generated_files()))
def test_parameter_files_are_generated_from_the_schemas(name):
    assert (REPO / name).read_text(encoding='utf-8') == generated_files()[name], (
        f'{name} differs from its schema: python -m placing_tools.params --write')


def test_readme_tables_are_generated_from_the_schemas():
    readme = (REPO / 'README.md').read_text(encoding='utf-8')
    assert readme == readme_with_tables(readme), (
        'the README parameter tables differ from the schemas: '
        'python -m placing_tools.params --write')


def test_the_check_command_notices_a_stale_file(tmp_path, capsys):
    for name, text in generated_files().items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    assert main(['--root', str(tmp_path)]) == 0
    (tmp_path / 'config' / 'perception.yaml').write_text('stale')
    assert main(['--root', str(tmp_path)]) == 1
    assert 'perception.yaml differs' in capsys.readouterr().err
    assert main(['--root', str(tmp_path), '--write']) == 0
    assert main(['--root', str(tmp_path)]) == 0


def test_schema_defaults_are_the_pipeline_defaults():
    assert perception_config(PERCEPTION.defaults()) == PerceptionConfig()
