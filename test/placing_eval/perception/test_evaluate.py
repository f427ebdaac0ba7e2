# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Tests of the evaluation against ground truth, its IoU scorer and the real-data loaders."""

from __future__ import annotations

import pathlib

import numpy as np
from placing_common.scene import Scene
from placing_eval.perception.evaluate import apply_overrides, evaluate_bag
from placing_eval.perception.realdata import (level_pose, load_pcl_table, load_tum_desk,
                                              read_organized_pcd, REALDATA_DIR)
from placing_eval.perception.realdata_scores import evaluate_realdata
from placing_eval.perception.scoring import score_scene
from placing_eval.perception.truth_pieces import (EvaluationConfig, Grid, mask_iou, polygon_iou,
                                                  polygon_mask, region_footprint,
                                                  truth_obstacle_points)
from placing_perception.errors import ConfigError, PerceptionError
from placing_perception.pipeline import PerceptionConfig
import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
BAG = REPO / 'bags' / 'semi_filled'


def square(x0, y0, side):
    return np.array([[x0, y0], [x0 + side, y0], [x0 + side, y0 + side], [x0, y0 + side]])


def test_iou_exact_partial_disjoint():
    a = square(0.0, 0.0, 0.1)
    assert polygon_iou(a, a) == pytest.approx(1.0)
    # half overlap along x: intersection 0.5, union 1.5
    assert polygon_iou(a, square(0.05, 0.0, 0.1)) == pytest.approx(1 / 3, abs=0.01)
    # a quarter of a inside b
    assert polygon_iou(a, square(0.05, 0.05, 0.1)) == pytest.approx(1 / 7, abs=0.01)
    assert polygon_iou(a, square(0.2, 0.2, 0.1)) == 0.0
    # orientation does not matter
    assert polygon_iou(a, a[::-1]) == pytest.approx(1.0)


def test_iou_with_a_hole_and_a_triangle():
    outer = square(0.0, 0.0, 0.2)
    hole = square(0.05, 0.05, 0.1)  # a quarter of the area
    assert polygon_iou(outer, outer, holes_a=[hole]) == pytest.approx(0.75, abs=0.01)
    triangle = np.array([[0.0, 0.0], [0.2, 0.0], [0.0, 0.2]])
    assert polygon_iou(outer, triangle) == pytest.approx(0.5, abs=0.01)


def test_polygon_mask_area_and_empty_cases():
    grid = Grid.around((-0.1, -0.1), (0.3, 0.3), 0.002)
    mask = polygon_mask(grid, square(0.0, 0.0, 0.1))
    assert mask.sum() * grid.cell_area == pytest.approx(0.01, rel=0.02)
    assert not polygon_mask(grid, square(0.0, 0.0, 0.1)[:2]).any()
    assert mask_iou(np.zeros((3, 3), bool), np.zeros((3, 3), bool)) == 0.0


def test_region_footprint_fills_a_lattice():
    grid = Grid.around((-0.05, -0.05), (0.15, 0.15), 0.002)
    u, v = np.meshgrid(np.arange(0.0, 0.1001, 0.01), np.arange(0.0, 0.1001, 0.01))
    points = np.column_stack([u.ravel(), v.ravel(), np.zeros(u.size)])
    foot = region_footprint(grid, points)
    truth = polygon_mask(grid, square(-0.005, -0.005, 0.11))  # each point owns a 1 cm cell
    assert mask_iou(foot, truth) > 0.9
    # a region of two blobs has a footprint with a gap between them
    far = points.copy()
    far[:, 0] += np.where(far[:, 0] > 0.05, 0.03, 0.0)
    gap = region_footprint(grid, far)
    column = int(round((0.075 - grid.x0) / grid.cell))
    assert not gap[column].any()


def test_apply_overrides():
    config = apply_overrides(PerceptionConfig(), ['hope.dz_max=0.008',
                                                  'temporal.enabled=false'])
    assert config.hope.dz_max == 0.008
    assert config.temporal.enabled is False
    assert config.regions == PerceptionConfig().regions
    with pytest.raises(ConfigError):
        apply_overrides(PerceptionConfig(), ['hope.no_such_field=1'])
    with pytest.raises(ConfigError):
        apply_overrides(PerceptionConfig(), ['hope.dz_max'])
    with pytest.raises(ConfigError):
        apply_overrides(PerceptionConfig(), ['hope.dz_max=-1'])
    with pytest.raises(ConfigError):
        EvaluationConfig(iou_threshold=0.0)
    # a flag written the Python way is that flag, not the truthy text 'False'
    assert apply_overrides(PerceptionConfig(), ['obstacles.ray_slack=False']).obstacles.ray_slack \
        is False
    with pytest.raises(ConfigError, match='ray_slack must be true or false'):
        apply_overrides(PerceptionConfig(), ['obstacles.ray_slack=off'])


@pytest.fixture(scope='module')
def semi_filled():
    return evaluate_bag(BAG, frames=4)


def test_evaluation_of_a_committed_bag(semi_filled):
    score, result = semi_filled
    assert score.frames == 4
    expected = {p.name for p in score.expected}
    assert 'container/floor#0' in expected
    # soft (bag), film (cans) and small solid pieces (lids) are never expected
    assert all(p.surface.kind == 'solid' for p in score.expected)
    assert not any('lid' in name for name in expected)
    matched = len(score.matched) / len(score.expected)
    verdicts = [r.verdict for r in score.regions]
    precision = sum(v != 'false' for v in verdicts) / len(verdicts)
    assert 0.0 <= matched <= 1.0 and 0.0 <= precision <= 1.0
    # the floor is found at its height (the temporal filter's truncation costs ~1 mm)
    region_id, error, iou = score.piece_matches['container/floor#0']
    floor = next(r for r in result.scene.regions if r.id == region_id)
    assert abs(floor.height) < 0.005 and error < 0.005 and iou >= 0.5
    assert 0 <= score.uncovered_points <= score.truth_points
    assert score.truth_points > 10000


def test_scoring_an_empty_scene_finds_nothing(semi_filled):
    from placing_eval.sim.ground_truth import load

    truth = load(BAG)
    score = score_scene(truth, Scene())
    assert not score.matched and not score.regions
    assert score.uncovered_points == score.truth_points > 0
    points = truth_obstacle_points(truth)
    half = np.array(truth.container.inner_size) / 2 + 0.011
    assert np.all(np.abs(points.opaque[:, :2]) <= half)
    assert len(points.opaque) == len(points.opaque_pixel) == score.truth_points


def test_tum_loader_sizes():
    frame = load_tum_desk()
    assert frame.xyz.shape == (480, 640, 3) and frame.valid.shape == (480, 640)
    # README: about 32 % of the pixels have no depth, range 0.71-3.09 m
    assert 0.64 <= frame.valid_fraction <= 0.72
    depth = frame.xyz[..., 2][frame.valid]
    assert depth.min() == pytest.approx(0.71, abs=0.01)
    assert depth.max() == pytest.approx(3.09, abs=0.01)
    assert np.all(frame.xyz[~frame.valid] == 0)
    assert frame.world_T_optical.position[2] == pytest.approx(1.3959)


def test_pcl_loader_keeps_the_organized_layout():
    frame = load_pcl_table()
    assert frame.xyz.shape == (480, 640, 3)
    assert frame.valid_fraction == pytest.approx(0.68, abs=0.01)
    depth = frame.xyz[..., 2][frame.valid]
    assert 0.68 <= depth.min() and depth.max() <= 2.6
    # organized: x / z is linear in the column index (a pinhole camera)
    rows, cols = np.nonzero(frame.valid)
    ratio = frame.xyz[rows, cols, 0] / frame.xyz[rows, cols, 2]
    fit = np.polyfit(cols, ratio, 1)
    assert np.abs(np.polyval(fit, cols) - ratio).max() < 1e-3
    with pytest.raises(PerceptionError):
        read_organized_pcd(REALDATA_DIR / 'no_such.pcd')


def test_level_pose_puts_the_table_at_zero():
    frame = load_pcl_table()
    pose, normal, share = level_pose(frame.xyz, frame.valid, np.random.default_rng(0))
    assert share > 0.4 and pose.position[2] > 0.2
    world = frame.xyz[frame.valid].astype(float) @ pose.matrix()[:3, :3].T + pose.position
    on_plane = np.abs(world[:, 2]) < 0.01
    assert on_plane.mean() == pytest.approx(share, abs=0.05)
    assert np.linalg.norm(normal) == pytest.approx(1.0)


def test_realdata_evaluation_finds_the_table_and_the_desk():
    data = evaluate_realdata()
    table = data['pcl_table_scene_mug_stereo']['regions']
    assert table and abs(table[0]['height']) < 0.005 and table[0]['area'] > 0.1
    tum = data['tum_fr1_desk']
    assert tum['desk_height_m'] is not None and 0.5 < tum['desk_height_m'] < 1.0


def test_strict_figures_of_a_randomized_scene():
    from placing_eval.perception.evaluate import JSON_KEYS
    from placing_eval.perception.random_split import evaluate_random
    from placing_eval.perception.scoring import pool_figures

    results = evaluate_random(PerceptionConfig(), 'dev', 1, 424, 240, (1.0, 2.0), frames=1)
    assert set(results) == {1.0, 2.0}
    for pooled, items in results.values():
        assert pooled['scenes'] == 1 and len(items) == 1
        item = items[0]
        assert 0 <= item['found'] <= item['expected'] and 0 <= item['strict'] <= item['regions']
        assert all(f >= 1 for f in item['fragments'])
        assert 0 <= item['blocked_cells'] <= item['free_cells'] and item['free_cells'] > 0
        assert item['blocked_beside_objects'] + item['blocked_beside_walls'] \
            <= item['blocked_cells']
        assert 0 <= item['uncovered'] <= item['truth_points']
    assert pool_figures([])['recall'] is None
    assert len(JSON_KEYS) == 12 and 'test2x_recall' in JSON_KEYS


def test_beside_sorts_floor_points_by_what_is_near():
    from types import SimpleNamespace

    from placing_eval.perception.scoring import _beside
    square = np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]])
    hulls = [(None, square, 0.0, 0.1)]
    container = SimpleNamespace(inner_size=(0.6, 0.8, 0.5))
    xy = np.array([[0.07, 0.0],    # 2 cm from the object
                   [0.09, 0.0],    # 4 cm from it, in the open
                   [0.28, 0.0],    # 2 cm from the wall at x = 0.3
                   [0.0, 0.36],    # 4 cm from the wall at y = 0.4
                   [0.0, 0.38]])   # 2 cm from it
    near_object, near_wall = _beside(xy, hulls, container)
    assert near_object.tolist() == [True, False, False, False, False]
    assert near_wall.tolist() == [False, False, True, False, True]


def test_piece_coverage_takes_the_largest_of_two_surfaces_of_one_height():
    from types import SimpleNamespace

    from placing_eval.perception.realdata_scores import piece_coverage, plane_coverage
    grid = np.mgrid[0:40, 0:30].reshape(2, -1).T * 0.01
    near = np.column_stack([grid, np.full(len(grid), 0.75)])
    # a second desk 10 cm beyond, 3 mm higher, half as deep: one RANSAC plane holds both
    far = near[: len(near) // 2] + [0.0, 0.40, 0.003]
    points = np.vstack([near, far]).astype(np.float32)
    region = SimpleNamespace(point_indices=np.arange(len(near)))
    result = SimpleNamespace(scene=SimpleNamespace(support_points=points, regions=[region]))
    share, count = plane_coverage(result, 0.5, 1.0)
    assert count == len(points) and share == pytest.approx(len(near) / len(points))
    share, count = piece_coverage(result, 0.5, 1.0)
    assert count == len(near) and share == pytest.approx(1.0)


def _box_on_a_floor(top: float):
    """Ray-casting scenes of a 0.1 m square box (height top) on a floor, and a camera above."""
    from types import SimpleNamespace

    import open3d
    from placing_common.geometry import Pose

    scene = open3d.t.geometry.RaycastingScene()
    floor = open3d.t.geometry.TriangleMesh.create_box(1.0, 1.0, 0.01)
    floor = floor.translate((-0.5, -0.5, -0.01))
    box = open3d.t.geometry.TriangleMesh.create_box(0.1, 0.1, top).translate((-0.05, -0.05, 0.0))
    scene.add_triangles(floor)
    scene.add_triangles(box)
    # optical z straight down, optical x along world +x (the right imager sits at +x)
    camera = Pose([0.2, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0])
    return SimpleNamespace(camera_pose=camera), SimpleNamespace(opaque=scene)


def test_unobservable_marks_the_stereo_shadow_beside_a_box():
    from placing_eval.perception.truth_pieces import STEREO_BASELINE, unobservable

    top, probe_height = 0.3, 0.02
    truth, scenes = _box_on_a_floor(top)
    x = np.arange(-0.3, -0.05, 0.001)
    probes = np.column_stack([x, np.zeros_like(x), np.full_like(x, probe_height)])
    hidden = unobservable(truth, probes, scenes)
    # the camera at x = 0.2 sees past the box's -x edge onto the floor beyond it, which the right
    # imager (0.05 m farther to +x) sees from farther away: behind the edge a band of floor is
    # seen by the left imager only
    assert hidden.any() and not hidden[x < -0.2].any()
    band = x[hidden]
    assert band.max() <= -0.05 + 1e-9
    left, right = 0.2, 0.2 + STEREO_BASELINE
    # the left ray over the box's top edge (x = -0.05, z = top) meets the probes' height at
    # x_left; the right one at x_right: the probes between them are hidden from one imager
    x_left = left + (-0.05 - left) * (1.0 - probe_height) / (1.0 - top)
    x_right = right + (-0.05 - right) * (1.0 - probe_height) / (1.0 - top)
    assert band.min() == pytest.approx(x_right, abs=0.004)
    assert np.count_nonzero(hidden) > 0.5 * (x_left - x_right) / 0.001
    no_box, open_scenes = _box_on_a_floor(0.0001)
    assert not unobservable(no_box, probes, open_scenes).any()
    assert unobservable(truth, np.zeros((0, 3)), scenes).shape == (0,)
