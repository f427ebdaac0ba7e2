# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The kernels' compile command that an install runs once."""

import json
import sys

from placing_tools import compile_kernels


def test_the_command_compiles_both_packages_kernels_and_says_how_long(capsys):
    assert compile_kernels.main([]) == 0
    out = capsys.readouterr().out
    assert out.startswith('compile_kernels: perception ') and ' s, planner ' in out


def test_one_part_prints_its_time_as_json(capsys):
    assert compile_kernels.main(['--only', 'planner', '--json', '--ros-args']) == 0
    times = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert list(times) == ['planner'] and times['planner'] >= 0


def test_a_kernel_that_does_not_compile_is_named_with_exit_code_1(capsys, monkeypatch):
    import placing_planner.kernels

    def broken() -> None:
        raise TypeError('cannot determine the type of variable q')

    monkeypatch.setattr(placing_planner.kernels, 'load_kernels', broken)
    assert compile_kernels.main(['--only', 'planner']) == 1
    assert 'TypeError: cannot determine the type of variable q' in capsys.readouterr().err


def test_the_second_process_failing_is_named_with_exit_code_1(capsys, monkeypatch):
    failing = [sys.executable, '-c',
               "import sys; print('compile_kernels: TypeError: no type for q', file=sys.stderr);"
               ' sys.exit(1)']
    monkeypatch.setattr(compile_kernels, '_child_command', lambda part: failing)
    assert compile_kernels.main([]) == 1
    assert 'compile_kernels: planner: TypeError: no type for q' in capsys.readouterr().err
