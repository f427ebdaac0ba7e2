# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The planner on the randomized scenes, each answer checked against their ground truth.

    python -m placing_eval.planner.random_scenes [--split dev] [--count 20] \
        [--objects small_box box_26x20] [--seeds 2] [--budget 1.0] [--resolution 848x480] \
        [--frames 2] [--jobs 2] [--set STAGE.FIELD=VALUE] [--planner-set SECTION.FIELD=VALUE]

The chapter-4 evaluation (placing_eval.planner.physics) plans on the seven thesis bags, whose
depth is about three times cleaner than a D435's. Here every scene of a randomized split
(placing_eval.sim.random_scenes, with the calibrated D435 noise) is rendered and perceived at
run time; the cell is the package's default robot cell with the scene's container (or table)
and camera, the robot base 0.3 m behind the container's -x inner face as in config/cell.yaml.
Each object is planned for with each seed, and the best placement is dropped in MuJoCo on the
truth (placing_eval.planner.physics.DropTester): penetration at the planned pose, stability,
the largest edge overhang and the drop, how far the planned bottom face lies above the truth's
surface under it (released there, the object falls that far).

Beside each answer: whether the truth's floor alone has room for the object (a 5 mm raster of
the floor inside the container's inner walls minus every object's footprint, 24 yaws): a lower
bound of the truth's room, since tops of goods also carry objects. A NO_PLACEMENT or TIMEOUT
where the floor has room is counted as `missed_room` (a reach limit can also cause it).
Last line: one JSON object with the counts.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import json
import math
import sys
import time

import numpy as np
from placing_common.cell import DEFAULT_CELL_FILE, load_cell
from placing_common.geometry import Pose
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.perception.evaluate import apply_overrides
from placing_eval.perception.random_split import render_setup, run_frames
from placing_eval.planner.physics import DropTester, PhysicsConfig, truth_shapes
from placing_perception.pipeline import PerceptionConfig
from placing_planner.catalog import load_catalog
from placing_planner.object_model import top_grasp
from placing_planner.planner import DEFAULT_PLANNER_FILE, load_planner_config, PlacementPlanner
from scipy.signal import fftconvolve
from scipy.spatial import ConvexHull

__all__ = ['floor_room', 'scene_cell', 'drop_height', 'evaluate_scene', 'summary', 'main']

ROBOT_BEHIND = 0.30  # [m] the robot base behind the container's -x inner face (cell.yaml's)
_RASTER = 0.005  # [m]
_YAWS = 24


def scene_cell(scene, base=None):
    """Return the default robot cell with the randomized scene's container and camera."""
    base = base if base is not None else load_cell(DEFAULT_CELL_FILE)
    behind = scene.container.inner_size[0] / 2 + ROBOT_BEHIND
    robot = Pose([-behind, 0.0, float(base.robot_base.position[2])],
                 base.robot_base.orientation)
    return replace(base, container=scene.container, camera_pose=scene.camera_pose,
                   robot_base=robot)


def _footprint_raster(scene) -> np.ndarray:
    """Return the (X, Y) bool raster of the inner floor that objects' footprints cover."""
    half = np.asarray(scene.container.inner_size, float) / 2
    xs = np.arange(-half[0], half[0], _RASTER) + _RASTER / 2
    ys = np.arange(-half[1], half[1], _RASTER) + _RASTER / 2
    grid_x, grid_y = np.meshgrid(xs, ys, indexing='ij')
    nodes = np.column_stack([grid_x.ravel(), grid_y.ravel()])
    covered = np.zeros(len(nodes), bool)
    for item in scene.model.objects:
        if item.kind == 'container':
            continue
        vertices = item.all_world_vertices()[:, :2]
        hull = ConvexHull(vertices)
        inside = np.all(nodes @ hull.equations[:, :2].T + hull.equations[:, 2] <= 1e-9, axis=1)
        covered |= inside
    return covered.reshape(grid_x.shape)


def floor_room(scene, size) -> int:
    """
    Return how many poses (5 mm raster x 24 yaws) of a box footprint size (2,) [m] fit.

    On the floor inside the container's inner walls, off every object's footprint (the convex
    hull of its vertices seen from above).
    """
    covered = _footprint_raster(scene)
    reach = int(math.ceil(math.hypot(size[0], size[1]) / 2 / _RASTER)) + 1
    offsets = np.arange(-reach, reach + 1) * _RASTER
    grid_u, grid_v = np.meshgrid(offsets, offsets, indexing='ij')
    # beyond the walls counts as covered; a pose fits where its footprint covers nothing
    padded = np.pad(covered, reach, constant_values=True).astype(np.float64)
    room = 0
    for yaw in np.arange(_YAWS) * math.pi / _YAWS:
        c, s = math.cos(yaw), math.sin(yaw)
        kernel = ((np.abs(c * grid_u + s * grid_v) <= size[0] / 2)
                  & (np.abs(-s * grid_u + c * grid_v) <= size[1] / 2))
        overlap = fftconvolve(padded, kernel.astype(np.float64), mode='valid')
        room += int(np.count_nonzero(overlap < 0.5))
    return room


def drop_height(tester: DropTester, pose: np.ndarray, size) -> float:
    """
    Return how far the bottom face of the box (size (3,) [m]) at pose (4, 4) lies above the truth.

    The truth's highest surface under the face (DropTester.surface_tops on a 5 mm grid) that is
    at most 5 mm above the face (higher parts are the penetration test's); nan when there is
    none under it.
    """
    half = np.asarray(size, float) / 2
    corners = np.array([[x * half[0], y * half[1], -half[2]] for x in (-1, 1) for y in (-1, 1)])
    world = corners @ pose[:3, :3].T + pose[:3, 3]
    bottom = float(world[:, 2].mean())
    u = np.arange(-half[0], half[0] + 1e-9, _RASTER)
    v = np.arange(-half[1], half[1] + 1e-9, _RASTER)
    local = np.array([(a, b) for a in u for b in v])
    nodes = local @ pose[:2, :2].T + pose[:2, 3]
    tops = tester.surface_tops(nodes, bottom + 0.03)
    under = tops[np.isfinite(tops) & (tops <= bottom + 0.005)]
    return float(bottom - under.max()) if len(under) else math.nan


def evaluate_scene(task) -> list:
    """Plan every object of task on one randomized scene; return a record per run."""
    split, index, width, height, frames, objects, seeds, budget, config, planner_config = task
    scene, renderer, truth = render_setup(split, index, width, height, frames, 0)
    result, _, _ = run_frames(config, scene, renderer, 1.0, frames, 0)
    planner = PlacementPlanner(planner_config, scene_cell(scene))
    shapes = truth_shapes(truth.objects, PhysicsConfig())
    rows = []
    for name in objects:
        model = planner.catalog[name]
        tester = DropTester(shapes, model.size, model.mass)
        room = floor_room(scene, model.size[:2])
        for seed in range(seeds):
            request = PlaceRequest(object_name=name, grasp=top_grasp(model), time_budget=budget,
                                   max_candidates=1)
            began = time.perf_counter()
            answer = planner.plan(result.scene, request, np.random.default_rng(seed))
            row = {'scene': scene.name, 'kind': scene.kind, 'object': name, 'seed': seed,
                   'status': answer.status.name, 'ms': round((time.perf_counter() - began) * 1e3),
                   'floor_room': room, 'regions': len(result.scene.regions)}
            if answer.status is PlaceStatus.SUCCESS and answer.candidates:
                pose = answer.candidates[0].pose.matrix()
                drop = tester.drop(pose)
                measure = tester.support_of(pose, model.size)
                row.update({
                    'bottom_z': round(float(pose[2, 3] - model.size[2] / 2), 4),
                    'drop_mm': round(drop_height(tester, pose, model.size) * 1e3, 1),
                    'penetration_mm': round(drop.penetration * 1e3, 1),
                    'penetrating': drop.penetrating, 'stable': drop.stable,
                    'moved_mm': round(drop.displacement * 1e3, 1),
                    'tilt_deg': round(math.degrees(drop.tilt), 2),
                    'max_overhang_mm': round(measure.max_overhang * 1e3, 1)})
            else:
                row['reason'] = answer.reason[:160]
            rows.append(row)
    return rows


def summary(rows: list) -> dict:
    """Return the counts of a run (see the module docstring)."""
    placed = [r for r in rows if r['status'] == 'SUCCESS']
    drops = [r['drop_mm'] for r in placed if not math.isnan(r['drop_mm'])]
    roomy = [r for r in rows if r['floor_room'] > 0]
    return {
        'runs': len(rows), 'placed': len(placed),
        'statuses': {s: sum(r['status'] == s for r in rows)
                     for s in sorted({r['status'] for r in rows})},
        'runs_with_floor_room': len(roomy),
        'placed_with_floor_room': sum(r['status'] == 'SUCCESS' for r in roomy),
        'missed_room': sum(r['status'] in ('NO_PLACEMENT', 'TIMEOUT') for r in roomy),
        'stable': sum(r['stable'] for r in placed),
        'penetrating': sum(r['penetrating'] for r in placed),
        'drop_mm_median': float(np.median(drops)) if drops else None,
        'unstable_tilted': sum(not r['stable'] and r['tilt_deg'] >= 1.0 for r in placed),
        'drop_mm_max': float(np.max(drops)) if drops else None,
        'max_overhang_mm': max((r['max_overhang_mm'] for r in placed), default=None)}


def main(argv=None) -> int:
    """Run the evaluation; print a line per run and the summary (see the module docstring)."""
    parser = argparse.ArgumentParser(prog='python -m placing_eval.planner.random_scenes',
                                     description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--split', choices=('dev', 'test'), default='dev')
    parser.add_argument('--count', type=int, default=20, help='scenes (default 20)')
    parser.add_argument('--first', type=int, default=0, help='first scene index (default 0)')
    parser.add_argument('--objects', nargs='+', default=['small_box', 'box_26x20'])
    parser.add_argument('--seeds', type=int, default=2)
    parser.add_argument('--budget', type=float, default=1.0, help='per request [s]')
    parser.add_argument('--resolution', default='848x480')
    parser.add_argument('--frames', type=int, default=2, help='frames perceived per scene')
    parser.add_argument('--jobs', type=int, default=2, help='worker processes')
    parser.add_argument('--set', action='append', default=[], metavar='STAGE.FIELD=VALUE',
                        help='override a PerceptionConfig field')
    parser.add_argument('--planner-set', action='append', default=[],
                        metavar='SECTION.FIELD=VALUE',
                        help='override a field of config/planner.yaml, e.g. support.smoothing=0')
    args = parser.parse_args(argv)
    try:
        width, height = (int(v) for v in args.resolution.lower().split('x'))
        config = apply_overrides(PerceptionConfig(), args.set)
        planner = apply_overrides(load_planner_config(DEFAULT_PLANNER_FILE), args.planner_set)
    except ValueError as err:
        parser.error(str(err))
    for name, value, low in (('--count', args.count, 1), ('--seeds', args.seeds, 1),
                             ('--frames', args.frames, 1), ('--jobs', args.jobs, 1),
                             ('--first', args.first, 0)):
        if value < low:
            parser.error(f'{name} must be at least {low}, got {value}')
    if not args.budget > 0:
        parser.error(f'--budget must be positive, got {args.budget}')
    catalog = load_catalog()
    unknown = [name for name in args.objects if name not in catalog]
    if unknown:
        parser.error(f'unknown objects {unknown}; known: {", ".join(sorted(catalog))}')
    tasks = [(args.split, index, width, height, args.frames, tuple(args.objects), args.seeds,
              args.budget, config, planner)
             for index in range(args.first, args.first + args.count)]
    rows = []
    if args.jobs > 1:
        import multiprocessing

        with multiprocessing.get_context('spawn').Pool(args.jobs) as pool:
            for part in pool.imap(evaluate_scene, tasks):
                rows += _printed(part)
    else:
        for task in tasks:
            rows += _printed(evaluate_scene(task))
    print(json.dumps(summary(rows)))
    return 0


def _printed(rows: list) -> list:
    for row in rows:
        print(json.dumps(row), flush=True)
    return rows


if __name__ == '__main__':
    sys.exit(main())
