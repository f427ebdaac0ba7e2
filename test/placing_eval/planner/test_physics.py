# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""MuJoCo drop tests of placements on ground-truth geometry."""

import math

import numpy as np
from placing_common.cell import load_cell
from placing_common.geometry import Pose
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner import experiments as ex
from placing_eval.planner.physics import DropTester, PhysicsConfig, truth_shapes
from placing_eval.sim.meshes import box_mesh
from placing_eval.sim.model import Part, SceneObject
from placing_planner.object_model import top_grasp
from placing_planner.planner import load_planner_config, PlacementPlanner
import pytest

pytest.importorskip('mujoco')

SIZE = np.array([0.20, 0.10, 0.06])
MASS = 0.5
TOP = 0.20  # top of the static table [m]


@pytest.fixture(scope='module')
def table():
    """Return a drop tester over a 0.4 x 0.3 m box with its top at TOP, centred at the origin."""
    size = (0.4, 0.3, TOP)
    vertices, triangles = box_mesh(size)
    part = Part('box', 'cardboard', vertices, triangles,
                {'type': 'box', 'center': [0.0, 0.0, TOP / 2], 'size': list(size)})
    shapes = truth_shapes([SceneObject('table', 'carton_box', Pose(), (part,), 'container')])
    return DropTester(shapes, SIZE, MASS)


def pose_at(x: float, y: float, bottom: float, yaw: float = 0.0) -> np.ndarray:
    out = Pose.from_xyz_yaw([x, y, bottom + SIZE[2] / 2], yaw).matrix()
    return out


def test_box_resting_on_a_flat_surface_stays(table):
    result = table.drop(pose_at(0.02, -0.03, TOP, 0.4))
    assert result.ok, result.reason
    assert result.penetration < 1e-4 and result.displacement < 0.004
    assert result.tilt < math.radians(0.5)
    assert result.supports == ('table/box',)


def test_box_half_over_an_edge_tips(table):
    # The centre of mass 3 cm beyond the table's edge at x = 0.2.
    result = table.drop(pose_at(0.23, 0.0, TOP))
    assert not result.penetrating
    assert not result.stable and result.tilt > math.radians(30), result
    # Just inside the edge it stays.
    assert table.drop(pose_at(0.17, 0.0, TOP)).ok


def test_overhang_of_every_edge_is_measured_against_the_truth(table):
    # Inside the table: no edge overhangs, the centre of mass is well inside the support.
    inside = table.support_of(pose_at(0.0, 0.0, TOP + 0.002), SIZE)
    assert len(inside.edge_overhangs) == 4 and inside.max_overhang < 0.004
    assert inside.com_support > 0.04
    # 3 cm past the +x edge at x = 0.2: one edge hangs 3 cm past it, the far one none.
    over = table.support_of(pose_at(0.13, 0.0, TOP + 0.002), SIZE)
    overhangs = sorted(over.edge_overhangs)
    assert abs(overhangs[-1] - 0.03) < 0.004
    assert overhangs[0] < 0.004
    assert over.com_support > 0


def test_box_sunk_into_the_surface_is_penetrating(table):
    result = table.drop(pose_at(0.0, 0.0, TOP - 0.005))
    assert result.penetrating and result.touching == 'table/box'
    assert abs(result.penetration - 0.005) < 5e-4
    assert 'penetrates' in result.reason
    # Within the tolerance it does not count.
    assert not table.drop(pose_at(0.0, 0.0, TOP - 0.0005)).penetrating
    with pytest.raises(ValueError):
        table.drop(np.full((4, 4), np.nan))


def test_height_field_bag_becomes_convex_prisms():
    truth = ex.load_truth('pet_food')
    config = PhysicsConfig()
    shapes = [s for s in truth_shapes(truth.objects, config) if s.name.startswith('bag/')]
    assert len(shapes) > 100 and all(s.kind == 'mesh' for s in shapes)
    bag = truth.object_named('bag')
    top = bag.world_vertices(bag.parts[0])
    pieces = np.vstack([s.vertices @ s.rotation.T + s.position for s in shapes])
    # Every tile vertex is a vertex of the truth's mesh; together they cover it.
    assert np.allclose(np.ptp(pieces, axis=0), np.ptp(top, axis=0))
    overshoot = float(shapes[0].note.split('at most ')[1].split(' mm')[0])
    assert overshoot < 0.2
    # A box set down on the plateau's highest point under it rests there.
    surface = truth.surface('bag/top')
    size = np.array([0.26, 0.16, 0.10])
    tester = DropTester(truth_shapes(truth.objects, config), size, 0.8, config)
    inside = top[(np.abs(top[:, 0]) < 0.08) & (np.abs(top[:, 1]) < 0.13)]
    pose = Pose.from_xyz_yaw([0.0, 0.0, inside[:, 2].max() + size[2] / 2 + 1e-4],
                             math.pi / 2).matrix()
    result = tester.drop(pose)
    assert result.ok, result.reason
    assert abs(result.final[2, 3] - size[2] / 2 - surface.height) < surface.tolerance + 0.002


def test_toolbox_placement_passes_the_physics_check():
    entry = ex.experiment('toolbox/small_box')
    truth = ex.load_truth(entry.scene)
    cell = load_cell()
    scene = ex.experiment_scene(entry, None, cell, truth)
    assert scene.regions and min(r.height for r in scene.regions) > ex.min_height(entry, truth)
    # Rollout mode: the search ignores the clock, so a loaded machine gets the same placements;
    # the budget only bounds the motion planning.
    planner = PlacementPlanner(load_planner_config(), cell).with_config(rollout_budget=500)
    model = planner.catalog[entry.object_name]
    request = PlaceRequest(object_name=entry.object_name, grasp=top_grasp(model),
                           time_budget=10.0, max_candidates=3)
    result = planner.plan(scene, request, np.random.default_rng(0))
    assert result.status is PlaceStatus.SUCCESS, result.reason
    assert len(result.candidates) == 3
    tester = DropTester(truth_shapes(truth.objects), model.size, model.mass)
    for candidate in result.candidates:
        drop = tester.drop(candidate.pose.matrix())
        assert drop.ok, drop.reason
        assert drop.supports == ('toolbox/shell',)


@pytest.fixture(scope='module')
def toolbox_top():
    """Return the small box's drop tester on the toolbox scene and the toolbox's top [m]."""
    truth = ex.load_truth('toolbox')
    model = PlacementPlanner(load_planner_config(), load_cell()).catalog['small_box']
    shell = [s for s in truth_shapes(truth.objects) if s.name == 'toolbox/shell']
    assert len(shell) == 1 and shell[0].kind == 'mesh'
    top = float((shell[0].vertices @ shell[0].rotation.T + shell[0].position)[:, 2].max())
    return DropTester(truth_shapes(truth.objects), model.size, model.mass), model.size, top


@pytest.mark.parametrize('x, y, yaw_deg', [(-0.003, -0.11, 49), (0.0, 0.041, 29),
                                           (-0.004, -0.062, 22), (0.012, 0.079, 116),
                                           (0.008, -0.017, -159), (0.0019, -0.0583, 107.5)])
def test_box_with_a_corner_past_the_frustums_edge_stays_put(toolbox_top, x, y, yaw_deg):
    # The toolbox top spans x in [-0.055, 0.095]: one corner of the 19 x 8 cm box hangs past
    # its edge, the centre of mass is well inside. With MuJoCo's native CCD these boxes rocked
    # on two contacts at one end and crept 6-9 mm away in 2 s.
    tester, size, top = toolbox_top
    pose = Pose.from_xyz_yaw([x, y, top + 0.004 + size[2] / 2], math.radians(yaw_deg)).matrix()
    result = tester.drop(pose)
    assert result.ok, result.reason
    assert np.linalg.norm(result.final[:2, 3] - pose[:2, 3]) < 0.001
    assert abs(result.final[2, 3] - size[2] / 2 - top) < 0.001


def test_box_past_the_frustums_edge_tips_and_one_sunk_into_it_penetrates(toolbox_top):
    tester, size, top = toolbox_top
    # Short side across the edge at x = -0.055, the centre of mass 1 cm beyond it.
    beyond = Pose.from_xyz_yaw([-0.065, 0.0, top + 0.002 + size[2] / 2], math.pi / 2).matrix()
    result = tester.drop(beyond)
    assert not result.penetrating and not result.stable, result
    sunk = Pose.from_xyz_yaw([0.02, 0.0, top - 0.003 + size[2] / 2], 0.3).matrix()
    result = tester.drop(sunk)
    assert result.penetrating and result.touching == 'toolbox/shell'
    assert abs(result.penetration - 0.003) < 5e-4


def test_a_box_on_the_cans_film_rests_on_it_where_the_rims_hold_it():
    # Thesis 4.1.2: the film lies 1 mm above the can rims; a box let go just above the film
    # stays there, resting on the film, and the film's sides carry nothing.
    truth = ex.load_truth('cans')
    shapes = truth_shapes(truth.objects)
    films = [s for s in shapes if s.name.endswith('/film')]
    assert len(films) == 1
    cans = next(obj for obj in truth.objects if obj.name == 'cans')
    film_top = cans.pose.matrix()[2, 3] + max(
        float(np.asarray(p.vertices)[:, 2].max()) for p in cans.parts if p.name == 'film')
    rims = max(float(np.asarray(p.vertices)[:, 2].max()) for p in cans.parts if p.solid)
    assert film_top - cans.pose.matrix()[2, 3] == pytest.approx(rims + 0.001)
    assert films[0].vertices[:, 2].max() + cans.pose.matrix()[2, 3] == pytest.approx(film_top)
    size, centre = np.array([0.26, 0.205, 0.15]), cans.pose.matrix()[:3, 3]
    tester = DropTester(shapes, size, 1.0)
    pose = Pose.from_xyz_yaw([centre[0], centre[1], film_top + 0.0005 + size[2] / 2],
                             0.0).matrix()
    result = tester.drop(pose)
    assert result.ok, result.reason
    assert result.displacement < 0.004
    assert 'cans/film' in result.supports
    # Without the film (film_gap 0) the same box falls onto the rims, 1 mm lower.
    bare = DropTester(truth_shapes(truth.objects, PhysicsConfig(film_gap=0.0)), size, 1.0)
    assert 'cans/film' not in bare.drop(pose).supports
    # Beyond the rims the film carries nothing: a box centred 3 cm past the pack's edge tips.
    hull_x = float(films[0].vertices[:, 0].max()) + centre[0]
    over = Pose.from_xyz_yaw([hull_x + 0.03, centre[1], film_top + 0.0005 + size[2] / 2],
                             0.0).matrix()
    assert not tester.drop(over).stable
