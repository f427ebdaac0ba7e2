# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The kernels' compile command that an install runs once."""

from placing_tools import compile_kernels


def test_the_command_compiles_both_packages_kernels_and_says_how_long(capsys):
    assert compile_kernels.main([]) == 0
    out = capsys.readouterr().out
    assert out.startswith('compile_kernels: perception ') and ' s, planner ' in out


def test_a_kernel_that_does_not_compile_is_named_with_exit_code_1(capsys, monkeypatch):
    import placing_planner.kernels

    def broken() -> None:
        raise TypeError('cannot determine the type of variable q')

    monkeypatch.setattr(placing_planner.kernels, 'load_kernels', broken)
    assert compile_kernels.main([]) == 1
    assert 'TypeError: cannot determine the type of variable q' in capsys.readouterr().err
