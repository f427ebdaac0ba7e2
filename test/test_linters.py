# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The ament linters, as ROS packages run them: flake8, pep257 and copyright."""

import pathlib
import re

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
PYTHON_DIRS = ('msg_adapters', 'placing_common', 'placing_perception', 'placing_planner',
               'placing_eval', 'placing_tools', 'launch', 'scripts', 'test')


def python_paths() -> list[str]:
    paths = [str(REPO / 'setup.py')]
    paths += [str(REPO / d) for d in PYTHON_DIRS if (REPO / d).is_dir()]
    return paths


def python_files() -> list[pathlib.Path]:
    files = [REPO / 'setup.py']
    for directory in PYTHON_DIRS:
        files += sorted((REPO / directory).rglob('*.py')) if (REPO / directory).is_dir() else []
    return files


@pytest.mark.linter
def test_flake8():
    ament_flake8 = pytest.importorskip('ament_flake8.main')
    rc, errors = ament_flake8.main_with_errors(argv=python_paths())
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)


@pytest.mark.linter
def test_pep257():
    ament_pep257 = pytest.importorskip('ament_pep257.main')
    rc = ament_pep257.main(argv=python_paths())
    assert rc == 0, 'Found code style errors / warnings'


COPYRIGHT = re.compile(r'^# Copyright \d{4}(-\d{4})? .+$', re.MULTILINE)
LICENSE = re.compile(r'^# Licensed under the Apache License, Version 2\.0\.$', re.MULTILINE)


@pytest.mark.linter
def test_copyright():
    """
    Each source file names its copyright holder and the Apache-2.0 licence in its header.

    ament_copyright is not published on PyPI; where it is importable (a ROS installation) it
    runs too.
    """
    missing = []
    for path in python_files():
        head = '\n'.join(path.read_text(encoding='utf-8').splitlines()[:5])
        if not (COPYRIGHT.search(head) and LICENSE.search(head)):
            missing.append(str(path.relative_to(REPO)))
    assert not missing, 'No copyright and licence header in:\n' + '\n'.join(missing)
    try:
        from ament_copyright.main import main as ament_copyright
    except ImportError:
        return
    assert ament_copyright(argv=python_paths()) == 0
