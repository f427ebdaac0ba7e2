# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The end-to-end place-motion durations: the comparison and a run in another checkout."""

import json
import pathlib

from placing_eval.planner.motion_durations import compare, main
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def test_compare_uses_only_the_pairs_both_solved():
    first = {'pairs': {'a/x': [4.0, 6.0], 'b/y': [9.0], 'c/z': []}}
    second = {'pairs': {'a/x': [2.0, 2.0], 'b/y': [], 'c/z': [1.0]}}
    result = compare(first, second)
    assert result['pairs'] == ['a/x']
    assert result['median_a'] == pytest.approx(5.0)
    assert result['median_b'] == pytest.approx(2.0)
    assert result['ratio'] == pytest.approx(2.5)


def test_compare_without_common_pairs_has_no_ratio():
    result = compare({'pairs': {'a/x': [1.0]}}, {'pairs': {'a/x': []}})
    assert result['pairs'] == [] and result['ratio'] is None


def test_a_run_in_a_checkout_writes_its_durations(tmp_path):
    out = tmp_path / 'durations.json'
    # this checkout as the other tree: the child process runs with it alone on the path; the
    # budget leaves room for a loaded machine (the suite's other worker may be running the
    # colcon test's two compile processes: 0.5 s gave TIMEOUT there once)
    code = main(['--tree', str(ROOT), '--pairs', 'toolbox/small_box', '--seeds', '1',
                 '--budget', '2.0', '--json', str(out)])
    assert code == 0
    result = json.loads(out.read_text())
    durations = result['pairs']['toolbox/small_box']
    assert result['calls'] == len(durations) == 1
    assert 0.5 < durations[0] < 10.0
    assert result['median'] == pytest.approx(durations[0])
