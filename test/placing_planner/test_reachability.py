# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Reachability of the container floor: the default cell reaches at least 95 % of it."""

import json
import time

import numpy as np
from placing_common.geometry import Pose
from placing_planner.catalog import load_catalog
from placing_planner.collision import ArmShapes
from placing_planner.reachability import (choose_base, object_margin, reach_map, ReachConfig,
                                          tool_height)
from placing_planner.robot import RobotModel
import pytest

COARSE = 0.05   # [m] a coarse grid keeps the test quick; make figures maps at 2 cm


@pytest.fixture(scope='module')
def catalog():
    return load_catalog()


def test_height_and_margin_come_from_the_catalog(catalog):
    # The water bottles (17 cm) are the tallest; the small box (8 cm wide) the narrowest.
    assert tool_height(catalog) == pytest.approx(0.17)
    assert tool_height(catalog, 0.002) == pytest.approx(0.172)
    assert object_margin(catalog) == pytest.approx(0.04)


def test_the_default_cell_reaches_95_percent_of_the_floor(ur10, ur10_shapes, default_cell,
                                                          default_config, catalog):
    began = time.perf_counter()
    height = tool_height(catalog, default_config.placement.release_clearance)
    config = ReachConfig(grid_step=COARSE, wall_margin=object_margin(catalog))
    found = reach_map(ur10, ur10_shapes, default_cell.container, height,
                      np.random.default_rng(0), config)
    assert time.perf_counter() - began < 20.0
    # 12 x 16 cells of 5 cm; the outer ring (2.5 cm from a wall) is not counted.
    assert found.reachable.shape == (16, 12) and found.counted.sum() == 10 * 14
    assert not np.any(found.counted[[0, -1], :]) and not np.any(found.counted[:, [0, -1]])
    assert found.share >= 0.95, found.share
    # Next to the walls the 9 cm wide flange itself does not fit: the whole-floor share is
    # lower, and no cell of the outer ring is reachable.
    assert not np.any(found.reachable[~found.counted])
    assert found.share_all < found.share
    assert set(found.reasons[found.reachable]) == {''}
    assert found.farthest_x() == pytest.approx(found.xs[-2])


def test_the_panda_cell_reaches_less(robot, shapes, cell, panda_config, catalog):
    height = tool_height(catalog, panda_config.placement.release_clearance)
    config = ReachConfig(grid_step=COARSE, wall_margin=object_margin(catalog))
    found = reach_map(robot, shapes, cell.container, height, np.random.default_rng(0), config)
    assert 0.3 < found.share < 0.95, found.share
    unreached = found.counted & ~found.reachable
    assert all(reason for reason in found.reasons[unreached])


def test_a_base_inside_the_container_wall_reaches_nothing(default_config, default_cell, catalog):
    config = ReachConfig(grid_step=0.1, yaws=1, seeds=0)
    candidates = [Pose([-0.31, 0.0, 0.3]), Pose([-0.8, 0.0, 0.5])]
    chosen = choose_base(default_config.robot, default_cell.container, candidates, (0.172,),
                         np.random.default_rng(0), config)
    shares = [figures[0][0] for _, figures in chosen.tried]
    assert shares[0] == 0.0 and shares[1] > 0.5
    np.testing.assert_allclose(chosen.base.position, [-0.8, 0.0, 0.5])
    robot = RobotModel(default_config.robot, Pose([-0.31, 0.0, 0.3]))
    inside = reach_map(robot, ArmShapes(robot), default_cell.container, 0.172,
                       np.random.default_rng(0), config)
    assert inside.share == 0.0 and set(inside.reasons.ravel()) == {'the base hits the container'}


def test_reach_figure_writes_a_map_per_cell(tmp_path, capsys):
    from placing_eval.planner import reach_figure
    assert reach_figure.main(['--out', str(tmp_path), '--grid', '0.1']) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [line['cell'] for line in lines] == ['ur10', 'panda']
    for line in lines:
        path = tmp_path / f'reach_{line["cell"]}.png'
        assert path.is_file() and path.stat().st_size > 10000
        assert 0.0 <= line['direct_share'] <= line['share'] <= 1.0
    assert lines[0]['share'] > lines[1]['share']
