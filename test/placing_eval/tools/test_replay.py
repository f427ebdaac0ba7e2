# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""A looped replay reads as one continuous stream to perception_node."""

import pathlib

from placing_eval.tools.replay import run_replay
import pytest

pytestmark = pytest.mark.ros

BAG = pathlib.Path(__file__).resolve().parents[3] / 'bags' / 'semi_filled'


@pytest.fixture(scope='module')
def replay(tmp_path_factory):
    return run_replay(BAG, 8.0, tmp_path_factory.mktemp('replay'))


def test_looped_replay_never_goes_backwards(replay):
    assert replay['scenes'] >= 30, replay  # several rounds of the 10-frame bag
    assert replay['backwards_errors'] == 0, replay
    assert replay['exit_codes'] == {'perception_node': 0, 'bag_player': 0}, replay


def test_region_count_is_steady_after_the_warm_up(replay):
    assert replay['region_count_jump_max'] <= 1, replay
