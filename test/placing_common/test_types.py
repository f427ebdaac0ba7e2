# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Plain shared types: poses, the cell file, scene validation."""

import numpy as np
from placing_common.cell import cell_from_mapping, Container, DEFAULT_CELL_FILE, load_cell, Table
from placing_common.errors import CellError
from placing_common.geometry import Pose
from placing_common.resources import config_file
from placing_common.scene import Region, Scene
import pytest
from scipy.spatial.transform import Rotation

CELL_TABLE_FILE = config_file('cell_table.yaml')


def test_pose_matrix_round_trip():
    rng = np.random.default_rng(2)
    for _ in range(20):
        matrix = np.eye(4)
        matrix[:3, :3] = Rotation.random(random_state=rng.integers(1 << 30)).as_matrix()
        matrix[:3, 3] = rng.normal(size=3)
        np.testing.assert_allclose(Pose.from_matrix(matrix).matrix(), matrix, atol=1e-12)


def test_pose_normalises_and_refuses_bad_quaternions():
    assert np.isclose(np.linalg.norm(Pose(orientation=[0, 0, 0, 2]).orientation), 1.0)
    with pytest.raises(ValueError, match='non-zero quaternion'):
        Pose(orientation=[0, 0, 0, 0])
    with pytest.raises(ValueError, match='finite'):
        Pose(position=[0, np.nan, 0])


def test_cell_file_matches_the_defaults():
    cell = load_cell(DEFAULT_CELL_FILE)
    assert cell.world_frame == 'world' and cell.camera_frame == 'camera_depth_optical_frame'
    rotation = Rotation.from_quat(cell.camera_pose.orientation).as_matrix()
    np.testing.assert_allclose(rotation[:, 2], [0, 0, -1], atol=1e-12)  # looking down


def test_container_boxes_enclose_the_inside_and_not_more():
    container = Container(inner_size=(0.6, 0.8), wall_height=0.45)
    centers, sizes = container.boxes()
    lower, upper = centers - sizes / 2, centers + sizes / 2
    inside = np.array([[0.0, 0.0, 0.2], [0.29, 0.39, 0.01], [-0.29, -0.39, 0.44]])
    for point in inside:
        assert not np.any(np.all((point >= lower) & (point <= upper), axis=1))
    np.testing.assert_allclose(upper[0, 2], 0.0)  # floor top at z = 0
    np.testing.assert_allclose(upper[1:, 2], 0.45)
    assert container.contains_xy([[0.29, 0.39], [0.31, 0.0]]).tolist() == [True, False]


def test_scene_refuses_inconsistent_arrays():
    with pytest.raises(ValueError, match='2 obstacle centres but 1 sizes'):
        Scene(obstacle_centers=np.zeros((2, 3)), obstacle_sizes=np.zeros((1, 3)))
    region = Region(0, 0.1, [0, 0, 0.1], [1, 0, 0], [0, 1, 0], 0.01, 0.0, 0.0,
                    np.zeros((3, 2)), [5])
    with pytest.raises(ValueError, match='beyond'):
        Scene(regions=(region,), support_points=np.zeros((2, 3)))


def test_cell_file_refuses_unknown_keys_and_names_the_valid_ones(tmp_path):
    path = tmp_path / 'cell.yaml'
    path.write_text('camera:\n  postion: [0.0, 0.0, 1.0]\n')
    with pytest.raises(CellError, match=r"unknown key \['postion'\] in 'camera'; valid: "
                                        r"\['frame_id', 'orientation', 'position'\]"):
        load_cell(path)
    with pytest.raises(CellError, match='not both'):
        cell_from_mapping({'container': {}, 'table': {}})
    with pytest.raises(CellError, match='table size must be two positive lengths'):
        cell_from_mapping({'table': {'size': [1.0, -0.5]}})
    with pytest.raises(CellError, match='cannot read'):
        load_cell(tmp_path / 'missing.yaml')


def test_a_table_cell_has_a_top_plate_and_no_walls():
    cell = load_cell(CELL_TABLE_FILE)
    table = cell.container
    assert isinstance(table, Table)
    centers, sizes = table.boxes()
    assert centers.shape == (1, 3)
    np.testing.assert_allclose(centers[0, 2] + sizes[0, 2] / 2, 0.0)  # top at z = 0
    np.testing.assert_allclose(sizes[0, :2], table.inner_size)
    assert table.contains_xy([[0.0, 0.0], [table.inner_size[0], 0.0]]).tolist() == [True, False]
