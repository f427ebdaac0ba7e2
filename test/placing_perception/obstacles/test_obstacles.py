# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Obstacle boxes: conservative (every point and every Alg. 5 cuboid covered) and few."""

from __future__ import annotations

import numpy as np
from placing_common.cell import Cell, Container
from placing_eval.sim.synthetic import add_depth_noise, CameraModel, cluttered_scene, render
from placing_perception.errors import ConfigError
from placing_perception.obstacles import (estimate_obstacles, ObstacleConfig, points_inside_boxes,
                                          quad_cuboids, region_caps)
from placing_perception.obstacles.reference import estimate_obstacles_numpy
from placing_perception.transform import to_world
import pytest


@pytest.fixture(scope='module')
def world_cloud():
    cell = Cell()
    camera = CameraModel(width=320, height=180)
    rng = np.random.default_rng(3)
    xyz = add_depth_noise(render(camera, cell.camera_pose, cluttered_scene()), camera, rng)
    xyz[rng.random(xyz.shape[:2]) < 0.05] = 0
    planes = np.ascontiguousarray(xyz.transpose(2, 0, 1))
    return cell, to_world(planes, planes[2] > 0, cell.camera_pose, cell.container)


def box_corners(centers: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
    return (centers[:, None, :] + sizes[:, None, :] / 2 * signs[None]).reshape(-1, 3)


ALG5 = {'own_points': False, 'fill_unobserved_only': False}  # every quad cuboid, grown


@pytest.mark.parametrize('config', [ObstacleConfig(**ALG5), ObstacleConfig(quad_block=1, **ALG5),
                                    ObstacleConfig(cell_size=0.02, height_step=0.03,
                                                   quad_block=3, **ALG5)])
def test_conservative_and_far_fewer_boxes(world_cloud, config):
    cell, cloud = world_cloud
    result = estimate_obstacles(cloud.planes, cloud.mask, cell.container, config)
    points = np.stack([cloud.planes[i][cloud.mask] for i in range(3)], axis=1)
    assert points_inside_boxes(points, result.centers, result.sizes, tolerance=0.0).all()
    quad_centers, quad_sizes = quad_cuboids(cloud.planes, cloud.mask, config)
    assert len(quad_centers) > 10000
    assert result.block_count <= len(quad_centers) / config.quad_block ** 2 + 400
    corners = box_corners(quad_centers, quad_sizes)
    assert points_inside_boxes(corners, result.centers, result.sizes, tolerance=0.0).all()
    assert result.merged_count < len(quad_centers) / 50
    merged_top = (result.centers[:, 2] + result.sizes[:, 2] / 2)[:result.merged_count]
    assert merged_top.max() <= points[:, 2].max() + config.height_step + 1e-4
    bottoms = (result.centers[:, 2] - result.sizes[:, 2] / 2)[:result.merged_count]
    assert np.allclose(bottoms, config.floor_height)
    assert len(result.centers) == result.merged_count + 5


def test_own_points_keep_every_point_and_free_the_level_floor(world_cloud):
    cell, cloud = world_cloud
    points = np.stack([cloud.planes[i][cloud.mask] for i in range(3)], axis=1)
    new = estimate_obstacles(cloud.planes, cloud.mask, cell.container, ObstacleConfig())
    old = estimate_obstacles(cloud.planes, cloud.mask, cell.container, ObstacleConfig(**ALG5))
    assert points_inside_boxes(points, new.centers, new.sizes, tolerance=0.0).all()
    # floor points: the cells over them are blocked less often 2 cm above the floor
    floor = points[points[:, 2] < 0.005].copy()
    floor[:, 2] = 0.021
    blocked_new = points_inside_boxes(floor, new.centers, new.sizes, 0.0).mean()
    blocked_old = points_inside_boxes(floor, old.centers, old.sizes, 0.0).mean()
    assert blocked_new < blocked_old


def test_region_caps_stop_noise_lifting_a_region():
    from placing_common.scene import Region
    rng = np.random.default_rng(3)
    shape = (60, 80)
    x, y = np.meshgrid(np.arange(shape[1]) * 0.006, np.arange(shape[0]) * 0.006)
    z = rng.normal(0.0, 0.008, shape).astype(np.float32)
    planes = np.stack([x, y, z]).astype(np.float32)
    mask = np.ones(shape, bool)
    region = Region(id=0, height=0.0, centroid=[0.24, 0.18, 0.0], major_axis=[1.0, 0.0, 0.0],
                    minor_axis=[0.0, 1.0, 0.0], area=0.17, tilt=0.0, curvature=0.0,
                    outline=np.array([[0, 0], [0.48, 0], [0.48, 0.36], [0, 0.36]]),
                    point_indices=np.arange(mask.size, dtype=np.uint32))
    cap = region_caps(planes, mask, (region,))
    assert np.all(cap < 0.012) and np.all(np.isfinite(cap))
    plain = estimate_obstacles(planes, mask, None, ObstacleConfig())
    capped = estimate_obstacles(planes, mask, None, ObstacleConfig(), cap)
    capped_top = capped.centers[:, 2] + capped.sizes[:, 2] / 2
    plain_top = plain.centers[:, 2] + plain.sizes[:, 2] / 2
    assert capped_top.max() <= 0.02 + 1e-9 < plain_top.max()


def _small_noisy_top(seed: int, side: int = 10, spacing: float = 0.01, rms: float = 0.008):
    """Return a side x side level top at 0.1 m under spatially correlated noise, as one region."""
    from placing_common.scene import Region
    from scipy.ndimage import gaussian_filter
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(side) * spacing, np.arange(side) * spacing)
    field = gaussian_filter(rng.normal(size=(side, side)), 1.0, mode='wrap')
    z = 0.1 + rms * field / field.std()
    planes = np.stack([x, y, z]).astype(np.float32)
    edge = (side - 1) * spacing
    region = Region(id=0, height=0.1, centroid=[edge / 2, edge / 2, 0.1],
                    major_axis=[1.0, 0.0, 0.0], minor_axis=[0.0, 1.0, 0.0], area=edge * edge,
                    tilt=0.0, curvature=0.0,
                    outline=np.array([[0, 0], [edge, 0], [edge, edge], [0, edge]]),
                    point_indices=np.arange(side * side, dtype=np.uint32))
    return planes, np.ones((side, side), bool), region


def test_caps_of_a_small_region_reach_over_its_planes_error():
    from placing_perception.obstacles.caps import region_caps_and_noise_numpy
    planes, mask, region = _small_noisy_top(0)
    config = ObstacleConfig(cap_sigmas=3.0)
    cap = region_caps(planes, mask, (region,), config=config)
    assert np.array_equal(cap, region_caps_and_noise_numpy(planes, mask, (region,),
                                                           config=config)[0])
    x, y, z = (planes[k].ravel().astype(np.float64) for k in range(3))
    design = np.stack([np.ones_like(x), x - x.mean(), y - y.mean()], axis=1)
    coefs = np.linalg.lstsq(design, z, rcond=None)[0]
    residual = z - design @ coefs
    spread = 1.4826 * np.median(np.abs(residual))
    leverage = np.einsum('ni,ij,nj->n', design, np.linalg.inv(design.T @ design), design)
    floor = design @ coefs + config.region_margin + 3.0 * spread * np.sqrt(leverage)
    assert np.all(cap.ravel() >= floor.astype(np.float32) - 1e-6)
    # under correlated noise the fitted plane passes under the true top at the rim; the
    # standard error keeps the caps over it in far more draws

    def share_below_the_top(sigmas: float) -> float:
        misses = 0
        for seed in range(60):
            planes, mask, region = _small_noisy_top(seed)
            caps = region_caps(planes, mask, (region,), config=ObstacleConfig(cap_sigmas=sigmas))
            misses += bool(caps.min() < 0.1)
        return misses / 60

    below = {sigmas: share_below_the_top(sigmas) for sigmas in (0.0, 3.0)}
    assert below[0.0] > 0.3 and below[3.0] < 0.5 * below[0.0]


def test_inflation_grows_each_quad_base():
    planes = np.zeros((3, 2, 2), np.float32)
    planes[0] = [[0.0, 0.0], [0.1, 0.1]]
    planes[1] = [[0.0, 0.2], [0.0, 0.2]]
    planes[2] = 0.3
    centers, sizes = quad_cuboids(planes, np.ones((2, 2), bool))
    assert np.allclose(sizes, [[0.11, 0.22, 0.3]]) and np.allclose(centers, [[0.05, 0.1, 0.15]])


def test_degenerate_inputs(world_cloud):
    cell, cloud = world_cloud
    empty = estimate_obstacles(cloud.planes, np.zeros_like(cloud.mask), cell.container)
    assert empty.merged_count == 0 and len(empty.centers) == 5
    row = estimate_obstacles(cloud.planes[:, :1], cloud.mask[:1], None)
    points = np.stack([cloud.planes[i][:1][cloud.mask[:1]] for i in range(3)], axis=1)
    points = points[points[:, 2] > 0]
    assert points_inside_boxes(points, row.centers, row.sizes, tolerance=0.0).all()
    with pytest.raises(ConfigError):
        ObstacleConfig(inflation=0.9)


@pytest.mark.parametrize('compiled', [True, False])
def test_shadow_run_from_a_wall_bridges_at_the_walls_height(compiled):
    # along each row: a container wall seen beyond its inner face (x > 0.3, 0.17 m up), a run
    # without depth, then a stacked box top at 0.26 m; the hidden top between them at 0.2 m
    # lies under the segment from the wall point to the box's edge, not from the floor
    x = np.array([0.36, 0.34, 0.32, 0.30, 0.28, 0.26, 0.24, 0.22, 0.20, 0.18], np.float32)
    z = np.array([0.17, 0.17, 0.17, 0.0, 0.0, 0.0, 0.0, 0.26, 0.26, 0.26], np.float32)
    rows = 12
    planes = np.zeros((3, rows, len(x)), np.float32)
    planes[0] = -x  # the wall on the left of the row, the run's far end
    planes[1] = (np.arange(rows, dtype=np.float32) * 0.01)[:, None]
    planes[2] = z
    planes[2, :2] = 0.003  # two rows of floor before the box span the grid
    mask = np.ones(planes.shape[1:], bool)
    mask[2:, 3:7] = False
    container = Container(inner_size=(0.62, 0.5))
    config = ObstacleConfig(shadow_margin=0.0, inflation=1.0)
    estimate = estimate_obstacles if compiled else estimate_obstacles_numpy
    result = estimate(planes, mask, container, config)
    hidden = np.array([[-0.255, 0.045, 0.2], [-0.275, 0.035, 0.19], [-0.265, 0.085, 0.19]])
    assert points_inside_boxes(hidden, result.centers, result.sizes, 0.0).all()


def test_cells_beside_a_far_floors_points_are_observed():
    # a level floor region seen from 1 m, its points 1.2 cm apart (more than a 1 cm cell),
    # holes in it, and a 0.15 m box: with observed_share the cells between floor points keep
    # the floor's height instead of the box blocks and the shadow margin of their neighbours
    from placing_perception.normals import NoiseEstimate
    rng = np.random.default_rng(5)
    u, v = np.meshgrid(np.arange(40) * 0.012 - 0.24, np.arange(30) * 0.012 - 0.18)
    z = np.where((np.abs(u) < 0.05) & (np.abs(v) < 0.05), 0.15, 0.0)
    planes = np.stack([u, v, z + rng.normal(0.0, 0.001, u.shape)]).astype(np.float32)
    mask = rng.random(u.shape) < 0.9
    cap = np.where(z < 0.01, np.float32(0.006), np.float32(np.inf)).astype(np.float32)
    plane = np.where(np.isfinite(cap), np.float32(0.0), np.float32(-np.inf)).astype(np.float32)
    depth = np.full(u.shape, 1.0, np.float32) - z.astype(np.float32)
    noise = NoiseEstimate(0.001, 1000, 0.012)
    points = np.stack([planes[i][mask] for i in range(3)], axis=1)
    floor = points[points[:, 2] < 0.01].copy()
    floor[:, 2] = 0.021
    blocked = {}
    for share in (0.0, 0.5):
        config = ObstacleConfig(observed_share=share)
        for estimate in (estimate_obstacles, estimate_obstacles_numpy):
            result = estimate(planes, mask, None, config, cap, depth, noise, 1.0, plane)
            assert points_inside_boxes(points[points[:, 2] > 0.1], result.centers,
                                       result.sizes, 0.0).all()
            blocked[share, estimate] = points_inside_boxes(
                floor, result.centers, result.sizes, 0.0).mean()
    assert blocked[0.5, estimate_obstacles] == blocked[0.5, estimate_obstacles_numpy]
    assert blocked[0.5, estimate_obstacles] < blocked[0.0, estimate_obstacles]


def _wall_scene(box: bool):
    """Return planes, mask, depth: a floor or a box against a wall's inner face, and the face."""
    # along each row (x), seen from 1 m above the origin: the floor, or a box top 0.1 m up from
    # x = 0.25 to the wall's inner face (x = 0.305), its last point 2.5 mm before the face, in
    # the 1 cm cell that its other points' squares and edges do not reach; then points on the face
    # measured 3 mm inside it, 0.15-0.3 m up; rows in y
    columns = np.concatenate([np.arange(0.13, 0.2885, 0.006), [0.3025]])
    heights = np.where(box & (columns >= 0.25), 0.1, 0.0)
    x = np.concatenate([columns, np.full(6, 0.302)])
    z = np.concatenate([heights, np.linspace(0.15, 0.3, 6)])
    rows = np.arange(-0.06, 0.06, 0.006)
    planes = np.zeros((3, len(rows), len(x)), np.float32)
    planes[0] = x
    planes[1] = rows[:, None]
    planes[2] = z
    depth = (1.0 - planes[2]).astype(np.float32)
    return planes, np.ones(planes.shape[1:], bool), depth


@pytest.mark.parametrize('face_sigmas', [0.0, 3.0])
def test_points_on_a_walls_face_do_not_block_the_floor_before_it(face_sigmas):
    # the face points' rays meet the face 3-4 mm (about 1.5-2 noise RMS) beyond them: taken as
    # the face's, they no longer raise the floor cell before the face to the wall's height,
    # only a slab as deep as they lie inside it; a box top against the wall, whose last point
    # is as near the face, stays covered, and so does every point
    from placing_perception.normals import NoiseEstimate
    noise = NoiseEstimate(0.008, 1000, 0.006)
    container = Container(inner_size=(0.61, 0.5))
    config = ObstacleConfig(face_sigmas=face_sigmas)
    top = np.stack(np.meshgrid(np.linspace(0.25, 0.3049, 30), np.linspace(-0.057, 0.05, 20),
                               [0.099]), axis=-1).reshape(-1, 3)
    floor = np.stack(np.meshgrid(np.linspace(0.3002, 0.3015, 5), np.linspace(-0.05, 0.05, 9),
                                 [0.021]), axis=-1).reshape(-1, 3)
    for box in (False, True):
        planes, mask, depth = _wall_scene(box)
        centers, sizes = _covering_boxes(planes, mask, depth, container, config, noise)
        if box:
            assert points_inside_boxes(top, centers, sizes, 0.0).all()
        else:
            blocked = points_inside_boxes(floor, centers, sizes, 0.0).mean()
            assert blocked == (1.0 if face_sigmas == 0.0 else 0.0)


def _covering_boxes(planes, mask, depth, container, config, noise, cap=None, plane=None):
    """
    Return the wall scene's boxes after checking both estimators agree and cover every point.

    cap, plane: the estimators' per-pixel height caps and support planes (None: none); a
    point is covered up to its cap.
    """
    results = [estimate(planes, mask, container, config, cap, depth, noise, 1.0, plane,
                        np.array([0.0, 0.0, 1.0]))
               for estimate in (estimate_obstacles, estimate_obstacles_numpy)]
    assert np.array_equal(results[1].centers, results[0].centers)
    assert np.array_equal(results[1].sizes, results[0].sizes)
    centers, sizes = results[0].centers, results[0].sizes
    points = np.stack([planes[i][mask] for i in range(3)], axis=1)
    if cap is not None:
        points[:, 2] = np.minimum(points[:, 2], cap[mask])
    assert points_inside_boxes(points, centers, sizes, 0.0).all()
    return centers, sizes


def test_wall_face_slabs_follow_their_stretch_of_the_face():
    # face points 1 mm inside the +x face where y < 0, 3 mm where y >= 0, none beyond
    # |y| = 0.06: each 2 cm stretch's slab is as deep as its own points, and the floor 1.5 mm
    # before the face is blocked only along the stretches of the 3 mm points
    from placing_perception.normals import NoiseEstimate
    noise = NoiseEstimate(0.008, 1000, 0.006)
    container = Container(inner_size=(0.61, 0.5))
    config = ObstacleConfig(face_sigmas=3.0, face_stretch=0.02)
    planes, mask, depth = _wall_scene(False)
    face = planes[0] > 0.3
    planes[0] = np.where(face & (planes[1] < 0), np.float32(0.304), planes[0])
    centers, sizes = _covering_boxes(planes, mask, depth, container, config, noise)

    def blocked(y0: float, y1: float) -> np.ndarray:
        ys = np.linspace(y0, y1, 9)
        probe = np.column_stack([np.full(9, 0.3035), ys, np.full(9, 0.021)])
        return points_inside_boxes(probe, centers, sizes, 0.0)

    assert blocked(0.012, 0.048).all()
    assert not blocked(-0.048, -0.012).any()
    assert not blocked(0.1, 0.24).any() and not blocked(-0.24, -0.1).any()


@pytest.mark.parametrize('face_sigmas', [0.0, 3.0])
def test_points_lowered_onto_the_floor_take_no_slack(face_sigmas):
    # a far noisy frame: a point outside every region is raised by two noise RMS, 3-4 cm here;
    # the face points, lowered to the floor for lying on the wall, stand at the floor without
    # it, so the floor region before the face stays free (with face_sigmas 0 they raise it)
    from placing_perception.normals import NoiseEstimate
    noise = NoiseEstimate(0.03, 1000, 0.006)
    container = Container(inner_size=(0.61, 0.5))
    config = ObstacleConfig(face_sigmas=face_sigmas)
    planes, mask, depth = _wall_scene(False)
    on_floor = planes[2] == 0
    cap = np.where(on_floor, np.float32(0.005), np.float32(np.inf)).astype(np.float32)
    plane = np.where(on_floor, np.float32(0.0), np.float32(np.nan)).astype(np.float32)
    centers, sizes = _covering_boxes(planes, mask, depth, container, config, noise, cap, plane)
    floor = np.stack(np.meshgrid(np.linspace(0.291, 0.2995, 6), np.linspace(-0.05, 0.05, 9),
                                 [0.021]), axis=-1).reshape(-1, 3)
    blocked = points_inside_boxes(floor, centers, sizes, 0.0)
    assert blocked.all() if face_sigmas == 0.0 else not blocked.any()


def _point_beside_floor(x: float):
    """
    Return planes, mask, depth: points 0.05 m up about x, no depth, the floor.

    Three columns of points about x, two columns without depth (no step edge: an edge is
    carried across one such pixel only), a floor column.
    """
    planes = np.zeros((3, 3, 6), np.float32)
    planes[0] = np.array([x - 0.001, x, x + 0.001, 0.35, 0.352, 0.355], np.float32)
    planes[1] = np.array([-0.001, 0.0, 0.001], np.float32)[:, None]
    planes[2, :, :3] = 0.05
    mask = np.ones((3, 6), bool)
    mask[:, 3:5] = False
    return planes, mask, np.full((3, 6), 0.95, np.float32)


@pytest.mark.parametrize('estimate', [estimate_obstacles, estimate_obstacles_numpy])
def test_the_noise_along_a_ray_widens_a_free_points_square(estimate):
    # the depth noise moves a point along its ray: seen from 1 m above the origin, the points
    # at x = 0.34 m may lie their slack times the ray's horizontal share (about a third)
    # farther out, in the floor's cell beyond x = 0.35 that their squares of one grid spacing
    # just miss; under the camera the squares stay one grid spacing (the top carried on past
    # its last column before no depth, by one 1 mm column step, falls short as well)
    from placing_perception.normals import NoiseEstimate
    noise = NoiseEstimate(0.004, 1000, 0.005)
    reach = 0.005 * 0.95
    slack = 2.0 / np.sqrt(2.0) * 0.004 * 0.95 ** 2
    share = 0.34 / np.hypot(0.34, 0.95)
    x = 0.35 - 0.001 - reach - 0.8 * slack * share
    camera = {True: np.array([0.0, 0.0, 1.0]), False: np.array([0.35, 0.0, 1.0])}
    beyond = np.array([[0.355, 0.0, 0.04]])
    covered = {}
    for ray_slack in (False, True):
        config = ObstacleConfig(ray_slack=ray_slack, shadow_margin=0.0, own_slack=0.0,
                                shadow_run=0)
        for aside in (True, False):
            planes, mask, depth = _point_beside_floor(x)
            result = estimate(planes, mask, None, config, None, depth, noise, 1.0, None,
                              camera[aside])
            covered[ray_slack, aside] = bool(points_inside_boxes(beyond, result.centers,
                                                                 result.sizes, 0.0)[0])
    assert covered == {(False, True): False, (True, True): True, (False, False): False,
                       (True, False): False}


def _map_of_columns(estimate, columns, heights, without_depth=()):
    """
    Return the obstacle map of ten rows 6 mm apart at the x of columns [m], seen from 0.9 m.

    heights: per column [m]; without_depth: the columns that have no depth. A point's square
    is one grid spacing there (5.4 mm); no shadow margin, no bridged runs.
    """
    from placing_perception.normals import NoiseEstimate
    x, y = np.meshgrid(np.asarray(columns, float), -0.03 + 0.006 * np.arange(10))
    z = np.broadcast_to(np.asarray(heights, float), x.shape)
    planes = np.stack([x, y, z]).astype(np.float32)
    mask = np.ones(x.shape, bool)
    mask[:, list(without_depth)] = False
    planes[:, ~mask] = 0.0
    config = ObstacleConfig(shadow_margin=0.0, shadow_run=0)
    return estimate(planes, mask, None, config, None, np.full(x.shape, 0.9, np.float32),
                    NoiseEstimate(0.004, 1000, 0.006), 1.0, None)


def _covered(result, points) -> np.ndarray:
    return points_inside_boxes(np.asarray(points, float), result.centers, result.sizes, 0.0)


@pytest.mark.parametrize('estimate', [estimate_obstacles, estimate_obstacles_numpy])
def test_a_points_square_raises_a_cell_that_holds_no_point(estimate):
    # a box top 0.1 m up at the edge of the image, seen from 0.9 m: its last column at x = 0.297,
    # its squares of one grid spacing (5.4 mm) reach the cell beyond x = 0.30 that holds no
    # point and that no block touches; the top goes on there (the pixels the grid skips)
    result = _map_of_columns(estimate, 0.255 + 0.006 * np.arange(8), 0.1)
    assert _covered(result, [[0.301, y, 0.1] for y in (-0.02, 0.0, 0.02)]).all()
    assert not _covered(result, [[0.312, 0.0, 0.1]]).any()  # beyond the squares' reach: free


@pytest.mark.parametrize('estimate', [estimate_obstacles, estimate_obstacles_numpy])
def test_a_step_down_across_a_pixel_without_depth_carries_the_top(estimate):
    # a box top 0.1 m up ends in a column without depth before the floor (its side seen edge-on):
    # the box's edge lies anywhere up to the floor's first point, so the top is carried one
    # grid spacing towards it, into the floor's cell beyond x = 0.24 that the top's own squares
    # (5.4 mm from x = 0.2336) do not reach
    columns = 0.2336 + 0.006 * np.arange(-6, 4)
    result = _map_of_columns(estimate, columns, np.where(columns < 0.236, 0.1, 0.0), [7])
    assert _covered(result, [[0.241, y, 0.05] for y in (-0.02, 0.0, 0.02)]).all()
    assert not _covered(result, [[0.256, 0.0, 0.03]]).any()  # the floor's cell beyond: free


@pytest.mark.parametrize('estimate', [estimate_obstacles, estimate_obstacles_numpy])
def test_a_top_seen_at_a_glancing_angle_goes_on_past_its_last_pixel_before_no_depth(estimate):
    # a box top 0.1 m up seen at a glancing angle: its columns lie 2 cm apart in x while a grid
    # spacing at its depth is 5.4 mm; beyond its last column (x = 0.2436) two columns without
    # depth: the top may go on up to where the next column would be, a column step farther,
    # past the reach of the last column's squares (the cell beyond x = 0.25)
    result = _map_of_columns(estimate, 0.1636 + 0.02 * np.arange(7), 0.1, [5, 6])
    assert _covered(result, [[0.255, y, 0.09] for y in (-0.02, 0.0, 0.02)]).all()
    # beyond a column step and a square: free
    assert not _covered(result, [[0.275, 0.0, 0.09]]).any()


def test_a_flag_given_as_text_is_refused():
    # bool('False') is True: the text must not switch the slack on
    assert ObstacleConfig(ray_slack=False).ray_slack is False
    with pytest.raises(ConfigError, match="ray_slack must be true or false, got 'False'"):
        ObstacleConfig(ray_slack='False')
