# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""One minute of `make soak`: no crash, no deadlock, no stall, no growing latency."""

import pathlib

import pytest

pytestmark = pytest.mark.ros
BAG = pathlib.Path(__file__).resolve().parents[3] / 'bags' / 'semi_filled'


def test_one_minute_soak(tmp_path):
    pytest.importorskip('rclpy')
    from placing_eval.tools.soak import run_soak
    figures = run_soak(BAG, 60.0, 5.0, 30.0, tmp_path)
    assert figures['frames_sent'] >= 0.9 * 30 * 60
    assert figures['scene_rate_hz'] >= 5.0, 'perception stalled'
    assert figures['calls'] >= 8, 'place calls stopped being answered'
    assert set(figures['calls_by_status']) <= {'SUCCESS', 'NO_PLACEMENT', 'TIMEOUT'}
    first = figures['latency_ms_median_first_third']
    last = figures['latency_ms_median_last_third']
    assert last <= 2.0 * first, f'latency grew from {first} to {last} ms'
    for name, rss in figures['rss'].items():
        assert rss['growth_percent'] < 10.0, f'{name} grew {rss["growth_percent"]} % in a minute'
