# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Shared fixtures of the planner tests: the default cell, robot and planner, built once."""

import numpy as np
from placing_common.cell import Cell
from placing_planner.collision import ArmShapes, CollisionWorld
from placing_planner.planner import PlacementPlanner, PlannerConfig
from placing_planner.robot import RobotModel
import pytest


def pytest_configure(config):
    # pinocchio imports coal through its deprecated hppfcl alias.
    config.addinivalue_line('filterwarnings', 'ignore::DeprecationWarning:hppfcl')


@pytest.fixture(scope='session')
def cell():
    return Cell()


@pytest.fixture(scope='session')
def robot(cell):
    return RobotModel(base=cell.robot_base)


@pytest.fixture(scope='session')
def shapes(robot):
    return ArmShapes(robot)


@pytest.fixture(scope='session')
def planner(cell):
    return PlacementPlanner(PlannerConfig(), cell)


@pytest.fixture
def make_world(robot, shapes):
    """Return a factory: a collision world with the given (N, 3) obstacle cuboids."""
    def build(centres=(), sizes=(), container=None):
        return CollisionWorld(robot, shapes, np.asarray(centres, float).reshape(-1, 3),
                              np.asarray(sizes, float).reshape(-1, 3), container)
    return build
