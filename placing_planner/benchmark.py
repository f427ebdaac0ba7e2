# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Benchmark the planner on a hand-built scene against the issue's targets.

    python -m placing_planner.benchmark --runs 9

Scene: placing_planner.synthetic.two_box_scene (container floor, a 0.20 m and a 0.10 m box) by
default, or four_box, platforms, clutter (random box heights from --seed); object: the catalog's
box_26x20 in a top grasp. Runs the full planner (tree search + motion)
and the uniform random baseline with the same budget, and an exhaustive grid once for the
reference optimum; prints medians.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np

from placing_common.cell import load_cell
from placing_common.place import PlaceRequest, PlaceStatus
from placing_planner.baselines import GridConfig
from placing_planner.object_model import top_grasp
from placing_planner.placement import PlacementProblem
from placing_planner.planner import load_planner_config, PlacementPlanner
from placing_planner.synthetic import (clutter_scene, four_box_scene, platform_scene,
                                       two_box_scene)

__all__ = ['main', 'run']

SCENES = {'two_box': two_box_scene, 'platforms': platform_scene, 'four_box': four_box_scene,
          'clutter': clutter_scene}
TARGETS = {'first feasible': 0.050, 'best': 0.500, 'motion': 0.200, 'total': 1.0}


def _median(values) -> float:
    values = [v for v in values if v >= 0]
    return statistics.median(values) if values else float('nan')


def run(runs: int = 9, budget: float = 1.0, scene_name: str = 'two_box',
        object_name: str = 'box_26x20', grid_step: float = 0.02, grid_yaws: int = 8,
        seed: int = 0) -> dict:
    """Run the benchmark; return {'mcts': [...], 'random': [...], 'grid': outcome}."""
    cell = load_cell()
    planner = PlacementPlanner(load_planner_config(), cell)
    if scene_name == 'clutter':
        scene = clutter_scene(np.random.default_rng(seed))
    else:
        scene = SCENES[scene_name]()
    model = planner.catalog[object_name]
    request = PlaceRequest(object_name=object_name, grasp=top_grasp(model),
                           time_budget=budget, max_candidates=5)
    out = {'mcts': [], 'random': []}
    for method in out:
        method_planner = planner.with_config(method=method)
        for index in range(runs):
            result = method_planner.plan(scene, request, np.random.default_rng(seed + index))
            out[method].append(result)
    grid_planner = planner.with_config(grid=GridConfig(step=grid_step, yaw_steps=grid_yaws))
    problem = PlacementProblem(model, request.grasp, planner.config.placement)
    began = time.perf_counter()
    out['grid'], _ = grid_planner.search(scene, problem, np.random.default_rng(seed),
                                         time.perf_counter() + 3600.0, method='grid')
    out['grid_time'] = time.perf_counter() - began
    return out


def main(argv=None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=9)
    parser.add_argument('--budget', type=float, default=1.0, help='time budget per call [s]')
    parser.add_argument('--scene', choices=sorted(SCENES), default='two_box')
    parser.add_argument('--object', default='box_26x20')
    parser.add_argument('--grid-step', type=float, default=0.02, help='[m]')
    parser.add_argument('--grid-yaws', type=int, default=8)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)
    warnings.filterwarnings('ignore', category=DeprecationWarning)
    out = run(args.runs, args.budget, args.scene, args.object, args.grid_step, args.grid_yaws,
              args.seed)
    grid = out['grid']
    optimum = grid.best.evaluation.objective if grid.best else float('nan')
    print(f'grid optimum {optimum:.4f} ({grid.summary()}, {out["grid_time"]:.1f} s)')
    for method in ('mcts', 'random'):
        results = out[method]
        stats = [r.statistics for r in results]
        ok = [r for r in results if r.status is PlaceStatus.SUCCESS]
        best = [r.candidates[0].objective for r in ok]
        near = sum(abs(b - optimum) <= 0.005 for b in best)
        print(f'{method}: {len(ok)}/{len(results)} SUCCESS, {near} within 5 mm of the grid '
              'optimum')
        rows = {'first feasible': [s.time_to_first_feasible for s in stats],
                'best': [s.time_to_best for s in stats],
                'search': [s.search_time for s in stats],
                'motion': [s.motion_time for s in stats],
                'total': [s.total_time for s in stats],
                'rollouts': [s.rollouts for s in stats],
                'collision checks': [s.collision_checks for s in stats]}
        for name, values in rows.items():
            target = TARGETS.get(name)
            extra = f' (target <= {target * 1000:.0f} ms)' if target else ''
            median = _median(values)
            worst = max(values) if values else float('nan')
            if name in ('rollouts', 'collision checks'):
                print(f'  {name:17s} median {median:8.0f}   max {worst:8.0f}')
            else:
                print(f'  {name:17s} median {median * 1000:8.1f} ms max {worst * 1000:8.1f} ms'
                      f'{extra}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
