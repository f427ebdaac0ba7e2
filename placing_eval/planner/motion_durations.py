# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Place-motion durations end to end: the trajectory plan() returns on every chapter-4 pair.

    python -m placing_eval.planner.motion_durations [--pairs P] [--seeds 5] [--budget 1.0]
        [--cell-file F --planner-file F] [--tree PATH] [--json OUT] [--compare A B]

Each pair's perceived scene is planned with seeds 0..seeds-1; every successful call's
trajectory duration [s] is printed, then one JSON object (per pair the durations, the median
over all calls). --tree runs the same measurement in another checkout of this repository,
such as a git worktree of an older revision: this file is run there with that checkout alone on
the path, and finds its modules in either layout (placing_eval.planner since the runtime and
evaluation split, placing_planner before it). --compare A B reads two such JSON files and
prints the median duration of each over the calls of the pairs both solved, and their ratio
(A's / B's). bench-planner's motion figures time other retimings along today's paths; this
compares what the planners of two revisions return for the same requests.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import pathlib
import statistics
import subprocess
import sys
import warnings

__all__ = ['measure', 'compare', 'main']

_ROOT = pathlib.Path(__file__).resolve().parents[2]
# (experiments module, its select / load_truth / min_height / experiment_scene) per layout
_EXPERIMENTS = ('placing_eval.planner.experiments', 'placing_planner.experiments')


def _experiments():
    """Return the experiments module of the checkout on the path (either layout)."""
    for name in _EXPERIMENTS:
        try:
            return importlib.import_module(name)
        except ModuleNotFoundError:
            continue
    raise SystemExit(f'no experiments module ({" or ".join(_EXPERIMENTS)}) on the path')


def measure(pairs: str = '', seeds: int = 5, budget: float = 1.0, cell_file=None,
            planner_file=None, log=print) -> dict:
    """Return {'pairs': {name: [duration s, ...]}, 'median': s or None, 'calls': n}."""
    import numpy as np
    ex = _experiments()
    cell_module = importlib.import_module('placing_common.cell')
    place = importlib.import_module('placing_common.place')
    planner_module = importlib.import_module('placing_planner.planner')
    grasp = importlib.import_module('placing_planner.object_model').top_grasp
    cell = cell_module.load_cell(cell_file) if cell_file else cell_module.load_cell()
    config = (planner_module.load_planner_config(planner_file) if planner_file
              else planner_module.load_planner_config())
    planner = planner_module.PlacementPlanner(config, cell)
    scenes, durations = {}, {}
    for entry in ex.select(pairs):
        truth = ex.load_truth(entry.scene)
        key = (entry.scene, ex.min_height(entry, truth))
        if key not in scenes:
            scenes[key] = ex.experiment_scene(entry, None, cell, truth)
        model = planner.catalog[entry.object_name]
        request = place.PlaceRequest(object_name=entry.object_name, grasp=grasp(model),
                                     time_budget=budget, max_candidates=5)
        found, statuses = [], []
        for seed in range(seeds):
            result = planner.plan(scenes[key], request, np.random.default_rng(seed))
            statuses.append(result.status.name)
            if result.status.name == 'SUCCESS':
                found.append(float(result.trajectory.time_from_start[-1]))
        durations[entry.name] = found
        log(f'{entry.name:26s} {" ".join(f"{d:5.2f}" for d in found) or "-":32s} '
            f'{",".join(sorted(set(statuses)))}')
    calls = [d for values in durations.values() for d in values]
    return {'pairs': durations, 'calls': len(calls),
            'median': statistics.median(calls) if calls else None}


def compare(first: dict, second: dict) -> dict:
    """Return the medians [s] of two measure() results over the pairs both solved, and A / B."""
    both = [name for name, values in first['pairs'].items()
            if values and second['pairs'].get(name)]
    a = [d for name in both for d in first['pairs'][name]]
    b = [d for name in both for d in second['pairs'][name]]
    if not both:
        return {'pairs': [], 'median_a': None, 'median_b': None, 'ratio': None}
    median_a, median_b = statistics.median(a), statistics.median(b)
    return {'pairs': both, 'calls_a': len(a), 'calls_b': len(b), 'median_a': median_a,
            'median_b': median_b, 'ratio': median_a / median_b}


def _in_tree(tree: pathlib.Path, argv: list) -> int:
    """Run this file in another checkout, with it alone on the path; return its exit code."""
    env = dict(os.environ, PLACING_MOTION_TREE=str(tree.resolve()))
    return subprocess.call([sys.executable, str(pathlib.Path(__file__).resolve()), *argv],
                           cwd=tree, env=env)


def _use_tree(tree: str) -> None:
    """Put tree first on sys.path and drop this checkout (run as a child of --tree)."""
    own = (_ROOT, _ROOT / 'placing_eval' / 'planner')
    sys.path[:] = [tree] + [p for p in sys.path if p and pathlib.Path(p).resolve() not in own]


def main(argv=None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--pairs', default='', help="comma-separated '<scene>/<object>'")
    parser.add_argument('--seeds', type=int, default=5, help='calls per pair')
    parser.add_argument('--budget', type=float, default=1.0, help='time budget per call [s]')
    parser.add_argument('--cell-file', default=None, help="cell file (default: the checkout's)")
    parser.add_argument('--planner-file', default=None,
                        help="planner file (default: the checkout's)")
    parser.add_argument('--tree', type=pathlib.Path, default=None,
                        help='measure in this other checkout of the repository')
    parser.add_argument('--json', type=pathlib.Path, default=None, help='also write it here')
    parser.add_argument('--compare', nargs=2, type=pathlib.Path, metavar=('A', 'B'),
                        help='compare two JSON files written by --json')
    args = parser.parse_args(argv)
    if args.compare:
        first, second = (json.loads(path.read_text()) for path in args.compare)
        print(json.dumps(compare(first, second)))
        return 0
    if args.tree is not None:
        forwarded = ['--pairs', args.pairs, '--seeds', str(args.seeds), '--budget',
                     str(args.budget)]
        for flag, value in (('--cell-file', args.cell_file),
                            ('--planner-file', args.planner_file), ('--json', args.json)):
            if value is not None:
                forwarded += [flag, str(pathlib.Path(value).resolve())]
        return _in_tree(args.tree, forwarded)
    warnings.filterwarnings('ignore', category=DeprecationWarning)
    result = measure(args.pairs, args.seeds, args.budget, args.cell_file, args.planner_file)
    text = json.dumps(result)
    if args.json is not None:
        args.json.write_text(text + '\n')
    print(text)
    return 0


if __name__ == '__main__':
    if os.environ.get('PLACING_MOTION_TREE'):
        _use_tree(os.environ['PLACING_MOTION_TREE'])
    sys.exit(main())
