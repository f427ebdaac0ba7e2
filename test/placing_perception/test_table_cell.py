# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""A table-top cell: the pipeline crops to the table, finds its top and what stands on it."""

import numpy as np
from placing_common.cell import load_cell
from placing_common.geometry import Pose
from placing_common.resources import config_file
from placing_eval.sim.synthetic import add_depth_noise, Box, CameraModel, render, SyntheticScene
from placing_perception.pipeline import PerceptionPipeline, PerceptionStatus


def test_table_top_and_a_box_on_it():
    cell = load_cell(config_file('cell_table.yaml'))
    sx, sy = cell.container.inner_size
    # The room's floor 0.75 m below the table top, the top plate, a 12 cm box on it.
    scene = SyntheticScene(boxes=(Box(Pose([0.0, 0.0, -0.02]), (sx, sy, 0.04)),
                                  Box(Pose([0.20, -0.10, 0.06]), (0.20, 0.16, 0.12))),
                           floor_height=-0.75)
    camera = CameraModel(848, 480)
    rng = np.random.default_rng(3)
    clean = render(camera, cell.camera_pose, scene)
    pipeline = PerceptionPipeline(cell=cell)
    for _ in range(3):
        result = pipeline.process(add_depth_noise(clean, camera, rng))
    assert result.status is PerceptionStatus.OK, result.reason
    regions = sorted(result.scene.regions, key=lambda r: r.area, reverse=True)
    assert abs(regions[0].height) < 0.01 and regions[0].area > 0.4 * sx * sy
    assert any(abs(r.height - 0.12) < 0.01 and 0.02 < r.area < 0.04 for r in regions)
    # nothing of the room's floor beyond the table edges
    assert all(r.height > -0.05 for r in regions)
    # the table's top plate is among the known obstacles
    centers, sizes = cell.container.boxes()
    known = np.hstack([result.scene.obstacle_centers, result.scene.obstacle_sizes])
    assert any(np.allclose(row, np.hstack([centers[0], sizes[0]])) for row in known)
