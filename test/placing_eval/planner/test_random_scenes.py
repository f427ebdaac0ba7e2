# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The planner on a randomized scene, checked against its truth."""

from __future__ import annotations

from dataclasses import replace
import math

from placing_eval.planner import random_scenes
from placing_eval.sim.random_scenes import random_scene
from placing_perception.pipeline import PerceptionConfig
from placing_planner.planner import DEFAULT_PLANNER_FILE, load_planner_config
import pytest

ROLLOUTS = 500


def test_floor_room_counts_free_poses():
    scene = random_scene('dev', 2)
    kept = tuple(o for o in scene.model.objects if o.kind == 'container')
    owners = {o.name for o in kept}
    empty = replace(scene, model=replace(scene.model, objects=kept, surfaces=tuple(
        s for s in scene.model.surfaces if s.owner in owners)))
    inner = scene.container.inner_size
    free = random_scenes.floor_room(empty, (0.1, 0.1))
    assert free > random_scenes.floor_room(scene, (0.1, 0.1))
    assert random_scenes.floor_room(empty, (math.hypot(*inner) + 0.01, 0.05)) == 0
    assert random_scenes.floor_room(empty, (0.1, 0.1)) > 0


def test_scene_cell_puts_the_robot_behind_the_container():
    scene = random_scene('dev', 3)
    cell = random_scenes.scene_cell(scene)
    assert cell.container == scene.container
    assert cell.robot_base.position[0] == pytest.approx(
        -(scene.container.inner_size[0] / 2 + random_scenes.ROBOT_BEHIND))


def test_smoothed_support_lowers_the_release_on_the_noisy_floor():
    # rollout mode: the same placements whatever the machine's load
    planner = replace(load_planner_config(DEFAULT_PLANNER_FILE), rollout_budget=ROLLOUTS)
    raw = replace(planner, support=replace(planner.support, smoothing=0.0))
    rows = {}
    for name, chosen in (('smoothed', planner), ('measured', raw)):
        task = ('dev', 2, 848, 480, 2, ('small_box',), 1, 0.5, PerceptionConfig(), chosen)
        rows[name] = random_scenes.evaluate_scene(task)[0]
    smoothed, measured = rows['smoothed'], rows['measured']
    assert smoothed['status'] == 'SUCCESS' and smoothed['floor_room'] > 0
    assert not smoothed['penetrating'] and smoothed['stable']
    assert not math.isnan(smoothed['drop_mm'])
    # the highest measured points under the box lie 2-3 noise RMS above the floor
    assert smoothed['drop_mm'] < measured['drop_mm'] - 1.0
    summary = random_scenes.summary([smoothed, measured])
    assert summary['runs'] == 2 and summary['placed'] == 2 and summary['penetrating'] == 0


def test_bad_arguments_are_usage_errors(capsys):
    for argv in (['--objects', 'teapot'], ['--count', '0'], ['--resolution', 'wide'],
                 ['--set', 'regions.nothing=1'], ['--budget', '0'],
                 ['--planner-set', 'support.smoothing=-1'], ['--planner-set', 'nothing']):
        with pytest.raises(SystemExit) as stop:
            random_scenes.main(argv)
        assert stop.value.code == 2
    assert 'teapot' in capsys.readouterr().err
