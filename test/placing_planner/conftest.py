# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Shared fixtures of the planner tests, built once.

cell, robot, shapes, planner: the Panda cell (config/cell_panda.yaml, config/planner_panda.yaml,
equal to the code's defaults); default_cell, ur10, ur10_shapes, default_planner: the default
cell, a UR10 with a vacuum tool (config/cell.yaml, config/planner.yaml).
"""

import pathlib

import numpy as np
from placing_common.cell import load_cell
from placing_planner.collision import ArmShapes, CollisionWorld
from placing_planner.planner import load_planner_config, PlacementPlanner
from placing_planner.robot import RobotModel
import pytest

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config'


def pytest_configure(config):
    # pinocchio imports coal through its deprecated hppfcl alias.
    config.addinivalue_line('filterwarnings', 'ignore::DeprecationWarning:hppfcl')


@pytest.fixture(scope='session')
def cell():
    return load_cell(CONFIG / 'cell_panda.yaml')


@pytest.fixture(scope='session')
def panda_config():
    return load_planner_config(CONFIG / 'planner_panda.yaml')


@pytest.fixture(scope='session')
def robot(cell, panda_config):
    return RobotModel(panda_config.robot, cell.robot_base)


@pytest.fixture(scope='session')
def shapes(robot):
    return ArmShapes(robot)


@pytest.fixture(scope='session')
def planner(cell, panda_config):
    return PlacementPlanner(panda_config, cell)


@pytest.fixture(scope='session')
def default_cell():
    return load_cell(CONFIG / 'cell.yaml')


@pytest.fixture(scope='session')
def default_config():
    return load_planner_config(CONFIG / 'planner.yaml')


@pytest.fixture(scope='session')
def ur10(default_cell, default_config):
    return RobotModel(default_config.robot, default_cell.robot_base)


@pytest.fixture(scope='session')
def ur10_shapes(ur10):
    return ArmShapes(ur10)


@pytest.fixture(scope='session')
def default_planner(default_cell, default_config):
    return PlacementPlanner(default_config, default_cell)


@pytest.fixture
def make_world(robot, shapes):
    """Return a factory: a collision world with the given (N, 3) obstacle cuboids."""
    def build(centres=(), sizes=(), container=None):
        return CollisionWorld(robot, shapes, np.asarray(centres, float).reshape(-1, 3),
                              np.asarray(sizes, float).reshape(-1, 3), container)
    return build
