# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Helpers for placing_eval.sim's tests: a plain floor in front of the camera."""

from __future__ import annotations

import numpy as np
from placing_common.geometry import Pose
from placing_eval.sim.model import Part, SceneModel, SceneObject
from placing_eval.sim.objects import carton_box
import pytest


@pytest.fixture
def floor_scene():
    """
    Return a function: distance [m] -> a scene with one wide plate that far below the origin.

    With down_pose, the camera at the world origin looks down at it (optical z = -world z).
    """
    def make(distance: float, material: str = 'cardboard', extra=()) -> SceneModel:
        plate = carton_box((8.0, 8.0, 0.05)).parts[0]
        part = Part('plate', material, plate.vertices, plate.triangles, plate.primitive)
        objects = [SceneObject('floor', 'carton_box', Pose([0.0, 0.0, -distance - 0.05]),
                               (part,))]
        objects += list(extra)
        return SceneModel('floor', 'a plain floor', objects, ())
    return make


@pytest.fixture
def down_pose() -> Pose:
    """Return camera_depth_optical_frame at the world origin looking straight down."""
    return Pose([0.0, 0.0, 0.0], [0.7071067811865476, 0.7071067811865476, 0.0, 0.0])


@pytest.fixture
def rng() -> np.random.Generator:
    """Return a fixed generator."""
    return np.random.default_rng(12345)
