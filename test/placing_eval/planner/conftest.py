# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Fixtures of the planner evaluation tests: the default planner, built once."""

from placing_common.cell import Cell
from placing_planner.planner import PlacementPlanner, PlannerConfig
import pytest


def pytest_configure(config):
    # pinocchio imports coal through its deprecated hppfcl alias.
    config.addinivalue_line('filterwarnings', 'ignore::DeprecationWarning:hppfcl')


@pytest.fixture(scope='session')
def planner():
    return PlacementPlanner(PlannerConfig(), Cell())
