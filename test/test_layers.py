# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The layer contracts of setup.cfg: evaluation above the runtime, cores without ROS."""

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ('msg_adapters', 'placing_common', 'placing_perception', 'placing_planner',
            'placing_tools', 'placing_eval')


def lint_imports(root: pathlib.Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=f'{root}{os.pathsep}{os.environ.get("PYTHONPATH", "")}')
    return subprocess.run([str(pathlib.Path(sys.executable).with_name('lint-imports')),
                           '--config', str(root / 'setup.cfg'), '--no-cache'], cwd=root,
                          capture_output=True, text=True, timeout=300, env=env)


@pytest.mark.linter
def test_import_contracts_are_kept():
    result = lint_imports(REPO)
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'Contracts: 2 kept, 0 broken.' in result.stdout, result.stdout


@pytest.mark.linter
def test_a_runtime_import_of_the_evaluation_breaks_the_contract(tmp_path):
    for name in PACKAGES:
        shutil.copytree(REPO / name, tmp_path / name,
                        ignore=shutil.ignore_patterns('__pycache__'))
    shutil.copy(REPO / 'setup.cfg', tmp_path / 'setup.cfg')
    with open(tmp_path / 'placing_planner' / 'catalog.py', 'a', encoding='utf-8') as stream:
        stream.write('\nimport placing_eval.planner.baselines  # noqa\n')
    result = lint_imports(tmp_path)
    assert result.returncode != 0
    assert 'placing_planner.catalog -> placing_eval.planner.baselines' in result.stdout
