# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The causes that placing_eval.perception.misses gives the pieces the strict recall misses."""

from __future__ import annotations

from placing_eval.perception.evaluate import apply_overrides
from placing_eval.perception.misses import main, miss_cause, Overlap, scene_misses
from placing_eval.perception.random_split import _random_scene_items
from placing_perception.pipeline import PerceptionConfig
import pytest


def test_cause_names_the_largest_rejected_candidate():
    overlaps = [Overlap(0.55, 0.4, 300, 'bent'), Overlap(0.8, 0.45, 900, 'tilt'),
                Overlap(0.3, 0.3, 100, '')]
    assert miss_cause(overlaps) == 'rejected: tilt'
    # rejected candidates covering less than half of the piece do not name it
    assert miss_cause([Overlap(0.4, 0.4, 300, 'bent'), Overlap(0.3, 0.3, 200, ''),
                       Overlap(0.25, 0.25, 200, '')]) == 'below IoU'
    assert miss_cause([Overlap(0.4, 0.4, 300, 'bent'), Overlap(0.3, 0.3, 200, '')]) == \
        'no region'
    assert miss_cause([]) == 'no region'
    # a piece whose points went to a region at another height: a merge across a step
    assert miss_cause([Overlap(0.1, 0.1, 50, '')], elsewhere=0.7) == 'joined to another height'
    assert miss_cause([Overlap(0.6, 0.4, 300, '')], elsewhere=0.7) == 'below IoU'


def test_misses_agree_with_the_strict_recall():
    config = PerceptionConfig()
    [(_, figures)] = _random_scene_items((config, 'dev', 3, 848, 480, (1.0,), 2, 0, None))
    scene = scene_misses((config, 'dev', 3, 848, 480, 1.0, 2, 0))
    assert len(scene['misses']) == figures['expected'] - figures['found']
    assert scene['expected'] == figures['expected']


def test_every_region_refused_for_tilt_shows_as_the_cause():
    config = apply_overrides(PerceptionConfig(),
                             ['regions.max_tilt=0', 'regions.max_tilt_noisy=0'])
    scene = scene_misses((config, 'dev', 3, 848, 480, 1.0, 2, 0))
    causes = [row['cause'] for row in scene['misses']]
    assert causes and scene['expected'] == len(causes)
    assert 'rejected: tilt' in causes
    assert set(causes) <= {'rejected: tilt', 'no region'}
    assert all(o[3] == 'tilt' for row in scene['misses'] for o in row['overlaps'])


def test_command_prints_the_causes(capsys):
    assert main(['--count', '1', '--jobs', '1', '--set', 'regions.max_tilt=0',
                 '--set', 'regions.max_tilt_noisy=0']) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-2].startswith('dev 848x480 at 1x noise: ')
    assert '"rejected: tilt"' in lines[-1]


def test_a_top_merged_into_the_floor_shows_as_joined():
    # dev_31 holds a carton 5.8 cm high beside the floor; the band merge, told to ignore the
    # heights, takes its top into the floor's region
    merged = apply_overrides(PerceptionConfig(),
                             ['regions.band_sigmas=100', 'regions.band_off_share=1'])
    scene = scene_misses((merged, 'dev', 31, 848, 480, 1.0, 2, 0))
    causes = {row['piece']: row['cause'] for row in scene['misses']}
    assert causes.get('obj1/top#0') == 'joined to another height'
    default = scene_misses((PerceptionConfig(), 'dev', 31, 848, 480, 1.0, 2, 0))
    assert 'obj1/top#0' not in {row['piece'] for row in default['misses']}


@pytest.mark.parametrize('argv, named', [
    (['--resolution', '848by480'], 'WIDTHxHEIGHT'),
    (['--scale', '-1'], 'noise_scale'),
    (['--set', 'regions.no_such_field=1'], 'no_such_field'),
    (['--frames', '0'], '--frames'),
])
def test_bad_arguments_are_named(argv, named, capsys):
    with pytest.raises(SystemExit) as stop:
        main(argv + ['--count', '1', '--jobs', '1'])
    assert stop.value.code == 2
    assert named in capsys.readouterr().err
