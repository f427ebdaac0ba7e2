# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Staged placement checks: the cheap tests refuse only what the exact checks refuse."""

import math

import numpy as np
from placing_common.scene import Scene
from placing_eval.planner import synthetic
from placing_eval.planner.synthetic import four_box_scene, two_box_scene
from placing_planner.object_model import top_grasp
from placing_planner.objective import make_objective
from placing_planner.placement import _placer, PlacementEvaluator, PlacementProblem
import pytest


def test_batched_geometry_matches_the_single_pose(planner):
    rng = np.random.default_rng(0)
    for name in ('can_package', 'small_box', 'water_bottles'):
        model = planner.catalog[name]
        problem = PlacementProblem(model, top_grasp(model))
        x, y, yaw = rng.uniform(-0.3, 0.3, 6), rng.uniform(-0.3, 0.3, 6), rng.uniform(-3, 3, 6)
        faces, tools = problem.batch_geometry(x, y, 0.12, yaw)
        for i in range(6):
            pose = problem.object_pose(x[i], y[i], 0.12, yaw[i])
            np.testing.assert_allclose(faces[i], problem.footprint(pose), atol=1e-12)
            np.testing.assert_allclose(tools[i], problem.tool_pose(pose)[:3, 3], atol=1e-12)


def _evaluator(planner, scene, name: str) -> PlacementEvaluator:
    """Return the planner's PlacementEvaluator of object name in scene."""
    data = planner.scene_data(scene)
    model = planner.catalog[name]
    problem = PlacementProblem(model, top_grasp(model), planner.config.placement)
    objective = make_objective(planner.config.objective, data.world.obstacle_centers,
                               data.world.obstacle_sizes, planner.cell.container)
    return PlacementEvaluator(planner.robot, data.world, data.support, problem, objective,
                              scene.regions, planner.config.ik)


def _screen_reference(evaluator, region_index, x, y, yaw):
    """Return the codes of the cheap tests in numpy, stage by stage (see screen)."""
    codes = np.zeros(len(x), dtype=np.int64)
    height = evaluator.regions[region_index].height
    faces, tools = evaluator.problem.batch_geometry(x, y, height, yaw)
    base = tools @ evaluator.world.base_T_world[:3, :3].T + evaluator.world.base_T_world[:3, 3]
    offset = base - evaluator.robot.reach_centre
    codes[np.einsum('ni,ni->n', offset, offset) > evaluator.robot.reach_radius ** 2] = 1
    place = _placer(yaw, faces)
    mask = evaluator._mask(region_index)
    limit = height + evaluator._screen_cut
    for points, code in ((evaluator._tests0, 2), (evaluator._inner0, 3)):
        alive = np.flatnonzero(codes == 0)
        where = place(points, alive)
        bad = (~mask.may_pass(where) if code == 2
               else evaluator._heightmap.highest(where) > limit)
        codes[alive[bad]] = code
    return codes


@pytest.mark.parametrize('scene_maker, name', [(two_box_scene, 'box_26x20'),
                                               (four_box_scene, 'can_package'),
                                               (four_box_scene, 'small_box')])
def test_the_compiled_cheap_tests_match_their_numpy_form(planner, scene_maker, name):
    scene = scene_maker()
    evaluator = _evaluator(planner, scene, name)
    rng = np.random.default_rng(8)
    seen = np.zeros(4, dtype=np.int64)
    for region_index in range(len(scene.regions)):
        x, y = rng.uniform(-1.2, 1.2, 3000), rng.uniform(-1.2, 1.2, 3000)
        yaw = rng.uniform(-math.pi, math.pi, 3000)
        ours = evaluator.screen(region_index, x, y, yaw, refine=False)
        np.testing.assert_array_equal(ours, _screen_reference(evaluator, region_index, x, y,
                                                              yaw))
        seen += np.bincount(ours, minlength=4)
    assert np.all(seen > 0), seen                 # every code comes up


def _crest(x: np.ndarray) -> np.ndarray:
    """Return the height [m] of a soft bag's crest at x [m]: flat 10 cm wide, then falling."""
    return 0.13 - 9 * np.maximum(np.abs(x) - 0.05, 0) ** 2


def _rippled_crest(x: np.ndarray) -> np.ndarray:
    """Return the crest with 3 mm ripples 6.5 cm long (the release rises on them) [m]."""
    return _crest(x) + 0.003 * np.sin(97.0 * x)


@pytest.mark.parametrize('scene_maker, name', [(two_box_scene, 'box_26x20'),
                                               (four_box_scene, 'can_package'),
                                               (four_box_scene, 'small_box'),
                                               (lambda: _surface_scene(_crest), 'small_box'),
                                               (lambda: _surface_scene(_crest), 'box_26x16'),
                                               (lambda: _surface_scene(_rippled_crest),
                                                'box_26x20')])
def test_the_cheap_tests_never_refuse_a_feasible_placement(planner, scene_maker, name):
    scene = scene_maker()
    evaluator = _evaluator(planner, scene, name)
    rng = np.random.default_rng(3)
    refused = feasible = 0
    for region_index, region in enumerate(scene.regions):
        ids = np.asarray(region.point_indices)
        if not len(ids):
            continue
        picks = scene.support_points[rng.choice(ids, 120)].astype(float)
        x = picks[:, 0] + rng.uniform(-0.02, 0.02, len(picks))
        y = picks[:, 1] + rng.uniform(-0.02, 0.02, len(picks))
        yaw = rng.uniform(-math.pi, math.pi, len(picks))
        codes = evaluator.screen(region_index, x, y, yaw)
        for i in range(len(picks)):
            exact = evaluator.evaluate(region_index, x[i], y[i], yaw[i], rng, screen=False,
                                       complete=True)
            feasible += exact.feasible
            if codes[i]:
                refused += 1
                what = evaluator.SCREEN_REASONS[codes[i] - 1]
                assert not exact.feasible, (what, x[i], y[i], yaw[i])
                if what == 'no support':
                    assert not exact.stable, exact.reason
                elif what == 'obstacle':
                    assert not exact.object_free or not exact.reachable, exact.reason
                else:
                    assert not exact.reachable, exact.reason
    assert refused > 0


def _surface_scene(height_of) -> Scene:
    """Return a scene whose only region is the surface z = height_of(x), 0.26 x 0.4 m."""
    xs, ys = np.meshgrid(np.arange(-0.13, 0.13, 0.006), np.arange(-0.3, 0.1, 0.006))
    points = np.column_stack([xs.ravel(), ys.ravel(), height_of(xs.ravel())]).astype(np.float32)
    region = synthetic._region(0, points, np.arange(len(points), dtype=np.uint32), 0.006)
    return Scene(frame_id='world', obstacle_centers=np.zeros((0, 3)),
                 obstacle_sizes=np.zeros((0, 3)), regions=(region,), support_points=points)


def test_a_box_on_the_crest_of_a_curved_surface_is_not_supported(planner):
    # A soft bag's crest: flat 10 cm wide, then falling away, 2.5 cm lower under the edges of
    # the 20.5 cm side of the box released on it: no support there, although the slope has
    # points within r of the region's mean height, a little below the crest.
    model = planner.catalog['box_26x20']
    problem = PlacementProblem(model, top_grasp(model), planner.config.placement)
    results = {}
    for name, height_of in (('crest', _crest),
                            ('flat', lambda x: np.full_like(x, 0.11))):
        scene = _surface_scene(height_of)
        data = planner.scene_data(scene)
        objective = make_objective(planner.config.objective, data.world.obstacle_centers,
                                   data.world.obstacle_sizes, planner.cell.container)
        evaluator = PlacementEvaluator(planner.robot, data.world, data.support, problem,
                                       objective, scene.regions, planner.config.ik)
        # Turned a quarter: the 20.5 cm side across the crest.
        results[name] = evaluator.evaluate(0, 0.0, -0.1, math.pi / 2,
                                           np.random.default_rng(0), screen=False)
        # The face is tested where it is released, above the highest point under it.
        face = problem.footprint(results[name].world_T_object)
        assert face[:, 2].min() >= float(height_of(np.zeros(1))[0]) - 1e-6
    assert results['flat'].stable, results['flat'].reason
    assert not results['crest'].stable
    assert 'support points within' in results['crest'].reason, results['crest'].reason


def _tops_reference(evaluator, region_index, x, y, yaw, margin=0.03):
    """Return tops_nearby's values by a loop over the placements and the cuboids."""
    world, height = evaluator.world, evaluator.regions[region_index].height
    out = []
    for xi, yi, yawi in zip(x, y, yaw):
        c, s = math.cos(yawi), math.sin(yawi)
        face = evaluator.problem.face_local0 @ np.array([[c, s], [-s, c]])
        low, high = face.min(axis=0) + [xi, yi] - margin, face.max(axis=0) + [xi, yi] + margin
        best = height
        for centre, size in zip(world.obstacle_centers, world.obstacle_sizes):
            top = centre[2] + size[2] / 2
            if (top > height and np.all(centre[:2] - size[:2] / 2 < high)
                    and np.all(centre[:2] + size[:2] / 2 > low)):
                best = max(best, top)
        out.append(best)
    return np.array(out)


def test_tops_nearby_is_the_highest_cuboid_beside_each_footprint(planner):
    scene = two_box_scene()
    evaluator = _evaluator(planner, scene, 'box_26x20')
    rng = np.random.default_rng(3)
    for region_index in range(len(scene.regions)):
        x, y, yaw = rng.uniform(-0.3, 0.3, 40), rng.uniform(-0.4, 0.4, 40), rng.uniform(-3, 3, 40)
        np.testing.assert_allclose(evaluator.tops_nearby(region_index, x, y, yaw, 0.03),
                                   _tops_reference(evaluator, region_index, x, y, yaw))
    low = min(range(len(scene.regions)), key=lambda k: abs(scene.regions[k].height - 0.1))
    # on the 0.10 m box, turned so that its long side runs along y: in the middle nothing
    # above the box is within the margin, 5 cm towards the 0.20 m box that box is; not turned,
    # the object reaches that box and the wall
    turned = math.pi / 2
    middle, beside, straight = evaluator.tops_nearby(low, [0.15, 0.10, 0.15], [-0.2] * 3,
                                                     [turned, turned, 0.0], 0.03)
    assert middle == pytest.approx(0.1) and beside == pytest.approx(0.2)
    assert straight == pytest.approx(0.45)
    assert evaluator.tops_nearby(low, [], [], []).shape == (0,)
