# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The Open3D baseline finds the same horizontal tops and covers every point."""

from __future__ import annotations

import numpy as np
from placing_common.cell import Cell
from placing_eval.sim.synthetic import add_depth_noise, CameraModel, cluttered_scene, render
from placing_perception.obstacles import points_inside_boxes
from placing_perception.pipeline import PerceptionStatus
import pytest


def test_baseline_on_a_cluttered_frame():
    pytest.importorskip('open3d')
    from placing_eval.perception.baseline_open3d import BaselineOpen3D, BASELINE_STAGES
    camera = CameraModel(width=640, height=360)
    cell = Cell()
    frame = add_depth_noise(render(camera, cell.camera_pose, cluttered_scene()), camera,
                            np.random.default_rng(2))
    result = BaselineOpen3D(cell=cell, rng=np.random.default_rng(0)).process(frame)
    assert result.status == PerceptionStatus.OK
    assert set(BASELINE_STAGES) <= set(result.timings_ms)
    heights = [region.height for region in result.scene.regions]
    for expected in (0.12, 0.2, 0.32):
        assert any(abs(h - expected) < 0.01 for h in heights), heights
    scene = result.scene
    assert points_inside_boxes(scene.support_points, scene.obstacle_centers,
                               scene.obstacle_sizes).all()
