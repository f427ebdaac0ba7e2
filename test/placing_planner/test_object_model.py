# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Object models: faces of the convex hull, the centre-of-mass margin, grasps, the catalog."""

import math

import numpy as np
from placing_planner.catalog import catalog_from_mapping, load_catalog
from placing_planner.errors import CatalogError, InputError
from placing_planner.object_model import box_object, mesh_object, mesh_object_from_file, top_grasp
import pytest


def test_a_box_has_six_faces_and_an_offset_com_removes_some():
    box = box_object([0.2, 0.1, 0.05])
    assert len(box.faces) == 6
    for face in box.faces:
        assert len(face.vertices) == 4
        # Counter-clockwise seen from outside: the polygon's normal is the outward normal.
        a, b, c = face.vertices[:3]
        assert np.cross(b - a, c - b) @ face.normal > 0
    # 9.5 cm towards +x: only the +x end face (0.1 x 0.05) still holds the com 1 cm inside.
    offset = box_object([0.2, 0.1, 0.05], com=[0.095, 0.0, 0.0])
    assert len(offset.faces) < 6
    assert all(f.com_distance >= 0.01 for f in offset.faces)
    assert not any(abs(f.normal[2]) > 0.9 for f in offset.faces)


def test_mesh_faces_come_from_the_convex_hull():
    # A wedge (triangular prism) plus interior points that must not matter.
    rng = np.random.default_rng(0)
    corners = np.array([[0, 0, 0], [0.2, 0, 0], [0, 0, 0.1], [0, 0.1, 0], [0.2, 0.1, 0],
                        [0, 0.1, 0.1]], float)
    interior = corners.mean(axis=0) + rng.uniform(-0.01, 0.01, (20, 3))
    wedge = mesh_object(np.vstack([corners, interior]))
    np.testing.assert_allclose(wedge.size, [0.2, 0.1, 0.1])
    # The com of a wedge lies at a third of its base length from the tall end.
    np.testing.assert_allclose(wedge.com[0], 0.2 / 3 - 0.1, atol=1e-9)
    normals = np.array([f.normal for f in wedge.faces])
    assert len(wedge.faces) == 5
    down = wedge.resting_face(np.eye(3))
    assert math.isclose(down[1], 0.0, abs_tol=1e-9) and len(down[0].vertices) == 4
    assert np.any(np.all(np.isclose(normals, [0, -1, 0]), axis=1))


def test_mesh_from_file(tmp_path):
    open3d = pytest.importorskip('open3d')
    mesh = open3d.geometry.TriangleMesh.create_box(0.3, 0.2, 0.1)
    path = tmp_path / 'box.stl'
    mesh.compute_triangle_normals()
    assert open3d.io.write_triangle_mesh(str(path), mesh)
    model = mesh_object_from_file(path, mass=2.0)
    np.testing.assert_allclose(model.size, [0.3, 0.2, 0.1], atol=1e-6)
    np.testing.assert_allclose(model.com, 0.0, atol=1e-6)
    assert len(model.faces) == 6 and model.name == 'box'


def test_top_grasp_holds_the_box_upright_below_the_tool():
    box = box_object([0.26, 0.205, 0.12])
    grasp = top_grasp(box, depth=0.02).matrix()
    np.testing.assert_allclose(grasp[:3, 3], [0, 0, 0.04])
    # Tool z points down; the object's z must point up: object z = -tool z.
    np.testing.assert_allclose(grasp[:3, 2], [0, 0, -1], atol=1e-12)
    with pytest.raises(InputError):
        top_grasp(box, depth=0.2)


@pytest.mark.parametrize('size', [[0, 0.1, 0.1], [-0.1, 0.1, 0.1], [np.nan, 0.1, 0.1],
                                  [np.inf, 0.1, 0.1], [2.5, 0.1, 0.1], [0.1, 0.1]])
def test_bad_sizes_are_refused(size):
    with pytest.raises(InputError):
        box_object(size)


def test_catalog_holds_the_thesis_objects():
    catalog = load_catalog()
    bases = {'small_box': (0.19, 0.08), 'box_26x20': (0.26, 0.205), 'box_26x16': (0.26, 0.16),
             'water_bottles': (0.24, 0.18), 'can_package': (0.40, 0.27)}
    assert set(bases) <= set(catalog)
    for name, base in bases.items():
        model = catalog[name]
        np.testing.assert_allclose(sorted(model.size[:2], reverse=True), base)
        assert 0 < model.size[2] < 0.3 and model.mass > 0 and len(model.faces) == 6
    with pytest.raises(CatalogError):
        catalog_from_mapping({'objects': {'x': {'size': [0.1, 0.1, 0.1], 'colour': 'red'}}})
    with pytest.raises(CatalogError):
        catalog_from_mapping({'objects': {'x': {'size': [0.1, 0.1]}}})
