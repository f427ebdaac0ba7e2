# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Objectives: lowest first, clearance from taller obstacles, packing against the walls."""

import numpy as np
from placing_common.cell import Container
from placing_planner.errors import ConfigError
from placing_planner.objective import make_objective, ObjectiveConfig
import pytest


def square(cx, cy, half=0.05, z=0.0):
    return np.array([[cx - half, cy - half, z], [cx + half, cy - half, z],
                     [cx + half, cy + half, z], [cx - half, cy + half, z]])


def test_lowest_first_prefers_lower_faces():
    objective = make_objective(ObjectiveConfig(), np.zeros((0, 3)), np.zeros((0, 3)),
                               Container())
    assert objective.value(square(0, 0, z=0.1), 0.1) > objective.value(square(0, 0), 0.2)
    assert objective.upper_bound(0.05) == -0.05


def test_clearance_grows_away_from_taller_obstacles():
    config = ObjectiveConfig(kind='clearance', clearance_weight=1.0, max_clearance=0.2)
    # A 0.3 m high box at x in [0.1, 0.2]; a low one (below the face) must not count.
    centres = np.array([[0.15, 0.0, 0.15], [-0.2, 0.0, 0.005]])
    sizes = np.array([[0.1, 0.1, 0.3], [0.1, 0.1, 0.01]])
    objective = make_objective(config, centres, sizes, Container())
    near = objective.clearance(square(0.0, 0.0), 0.0)
    far = objective.clearance(square(-0.1, 0.0), 0.0)
    np.testing.assert_allclose([near, far], [0.05, 0.15], atol=1e-12)
    # A corner of the obstacle next to the footprint's edge (not a vertex) is measured too.
    diagonal = objective.clearance(square(0.15, 0.11, half=0.05), 0.0)
    np.testing.assert_allclose(diagonal, 0.01, atol=1e-12)
    assert objective.value(square(-0.1, 0), 0.0) > objective.value(square(0.0, 0), 0.0)
    assert objective.clearance(square(-0.1, 0.0), 0.5) == 0.2          # above everything


def test_packing_prefers_corners_then_walls():
    objective = make_objective(ObjectiveConfig(kind='packing'), np.zeros((0, 3)),
                               np.zeros((0, 3)), Container())
    corner = objective.value(square(0.25, 0.35), 0.0)
    wall = objective.value(square(0.25, 0.0), 0.0)
    centre = objective.value(square(0.0, 0.0), 0.0)
    assert corner > wall > centre
    assert corner == pytest.approx(objective.upper_bound(0.0))


def test_unknown_objective_is_refused():
    with pytest.raises(ConfigError):
        ObjectiveConfig(kind='prettiest')
