# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Benchmark the planner on the thesis's chapter-4 scenes as perceived from their bags.

    python -m placing_eval.planner.bench_chapter4 [--seeds 5] [--budget 1.0] [--proposed]

Per experiment (placing_eval.planner.experiments) on the PERCEIVED scene of its bag:

- the configured planner (MCTS) through plan(), budget --budget, --seeds seeds: time to the
  first feasible placement, time to the best, arm motion time, the whole call;
- an exhaustive grid (--grid-step, --grid-yaws) with the same checks, once: the reference
  optimum; gap = best bottom z of each call - the grid's [mm] (negative: the tree search found
  a lower placement than the grid resolves);
- the search alone (the planner's search share of the budget) for MCTS and for uniform random
  sampling of regions, points and yaws with the same checks: the time each needs to come within
  5 mm of the reference (the grid optimum, or the best any run found when that is better);
  runs that never get there count as the budget (censored, marked '>'). speedup_vs_random is
  the median over pairs of random's median time / MCTS's median time.

Timing figures are medians over the runs that found a placement; the last line printed is one
JSON object with the headline figures and the per-pair ones.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
import warnings

import numpy as np
from placing_common.cell import load_cell
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner import experiments as ex
from placing_eval.planner.baselines import grid_searcher, GridConfig, random_searcher
from placing_planner.object_model import top_grasp
from placing_planner.placement import PlacementProblem
from placing_planner.planner import load_planner_config, PlacementPlanner

__all__ = ['main', 'run_pair', 'TARGETS', 'WITHIN']

# Targets [s] and the speed-up over uniform sampling [1].
TARGETS = {'first_feasible': 0.050, 'best': 0.500, 'motion': 0.200, 'call': 1.0,
           'speedup_vs_random': 3.0}
# "Near the optimum": within this much of the reference objective [m of height].
WITHIN = 0.005


def _median(values) -> float:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return float(statistics.median(values)) if values else float('nan')


def _ms(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else round(value * 1000, 1)


def _time_to(outcome, reference: float) -> float | None:
    """Seconds until a search's feasible placement came within WITHIN of reference."""
    for found in outcome.feasible:
        if found.evaluation.objective >= reference - WITHIN:
            return found.time
    return None


def run_pair(planner: PlacementPlanner, scene, entry, seeds: int, budget: float,
             grid: GridConfig) -> dict:
    """Benchmark one experiment on its perceived scene; return its figures (seconds, m)."""
    model = planner.catalog[entry.object_name]
    request = PlaceRequest(object_name=entry.object_name, grasp=top_grasp(model),
                           time_budget=budget, max_candidates=5)
    problem = PlacementProblem(model, request.grasp, planner.config.placement)
    began = time.perf_counter()
    tolerance = planner.config.mcts.improvement_tolerance
    grid_outcome, _ = planner.search(scene, problem, np.random.default_rng(0), math.inf,
                                     searcher=grid_searcher(grid, tolerance))
    grid_time = time.perf_counter() - began
    grid_best = grid_outcome.best.evaluation.objective if grid_outcome.best else None
    search_budget = budget - min(planner.config.motion_fraction * budget,
                                 planner.config.max_motion_time)
    calls, traces = [], {'mcts': [], 'random': []}
    searchers = {'mcts': None,
                 'random': random_searcher(planner.config.mcts.max_rollouts, tolerance)}
    for seed in range(seeds):
        result = planner.plan(scene, request, np.random.default_rng(seed))
        calls.append(result)
        for method in traces:
            outcome, _ = planner.search(scene, problem, np.random.default_rng(1000 + seed),
                                        time.perf_counter() + search_budget,
                                        wanted=request.max_candidates,
                                        searcher=searchers[method])
            traces[method].append(outcome)
    bests = [o.best.evaluation.objective for runs in traces.values() for o in runs if o.best]
    bests += [r.candidates[0].objective for r in calls if r.candidates]
    reference = grid_best
    if bests and (reference is None or max(bests) > reference + WITHIN):
        reference = max(bests)
    found = [r for r in calls if r.status is PlaceStatus.SUCCESS]
    stats = [r.statistics for r in found]
    out = {
        'section': entry.section, 'expected': entry.expected, 'runs': len(calls),
        'found': len(found), 'statuses': sorted({r.status.name for r in calls}),
        'regions': len(scene.regions),
        'grid_z': None if grid_best is None else -grid_best,
        'grid_ms': round(grid_time * 1000, 1), 'grid_checked': grid_outcome.rollouts,
        'grid_feasible': len(grid_outcome.feasible),
        'best_z': [-r.candidates[0].objective for r in found],
        'first_feasible': [s.time_to_first_feasible for s in stats],
        'best': [s.time_to_best for s in stats],
        'search': [s.search_time for s in stats],
        'motion': [s.motion_time for s in stats],
        'call': [r.statistics.total_time for r in calls],
        'rollouts': [s.rollouts for s in stats],
    }
    out['gap'] = ([z - out['grid_z'] for z in out['best_z']] if out['grid_z'] is not None
                  else [])
    for method, runs in traces.items():
        times = [_time_to(o, reference) if reference is not None else None for o in runs]
        out[f'{method}_within'] = times
        out[f'{method}_rollouts'] = [o.rollouts for o in runs]
        out[f'{method}_censored'] = sum(t is None for t in times)
    return out


def _pair_row(name: str, p: dict, search_budget: float) -> tuple[str, dict]:
    def censored(times):
        return [search_budget if t is None else t for t in times]

    mcts, rand = censored(p['mcts_within']), censored(p['random_within'])
    reachable = p['found'] and (p['grid_z'] is not None or p['best_z'])
    speedup = (_median(rand) / _median(mcts) if reachable and _median(mcts) > 0 else None)
    figures = {
        'expected': p['expected'], 'found': p['found'], 'runs': p['runs'],
        'outcome_ok': (p['found'] == p['runs']) if p['expected'] == ex.FOUND
        else p['found'] == 0,
        'regions': p['regions'],
        'grid_z': None if p['grid_z'] is None else round(p['grid_z'], 4),
        'best_z_median': round(_median(p['best_z']), 4) if p['best_z'] else None,
        'gap_mm_median': round(_median(p['gap']) * 1000, 1) if p['gap'] else None,
        'first_feasible_ms': _ms(_median(p['first_feasible'])),
        'best_ms': _ms(_median(p['best'])), 'motion_ms': _ms(_median(p['motion'])),
        'call_ms': _ms(_median(p['call'])), 'grid_ms': p['grid_ms'],
        'mcts_within_ms': _ms(_median(mcts)) if reachable else None,
        'random_within_ms': _ms(_median(rand)) if reachable else None,
        'mcts_censored': p['mcts_censored'], 'random_censored': p['random_censored'],
        'speedup_vs_random': None if speedup is None else round(speedup, 2),
        'rollouts_median': _median(p['rollouts']) if p['rollouts'] else None,
    }

    def cell(value, censored_runs=0, unit=''):
        if value is None:
            return '-'
        mark = '>' if censored_runs * 2 > p['runs'] else ''
        return f'{mark}{value:g}{unit}'

    line = (f'{name:26s} {p["expected"]:5s} {p["found"]}/{p["runs"]}  '
            f'ff {cell(figures["first_feasible_ms"]):>7s}  best {cell(figures["best_ms"]):>7s}'
            f'  gap {cell(figures["gap_mm_median"]):>6s}  mcts5 '
            f'{cell(figures["mcts_within_ms"], p["mcts_censored"]):>7s}  rand5 '
            f'{cell(figures["random_within_ms"], p["random_censored"]):>7s}  x'
            f'{cell(figures["speedup_vs_random"]):>5s}  motion {cell(figures["motion_ms"]):>6s}'
            f'  call {cell(figures["call_ms"]):>6s}  grid z {cell(figures["grid_z"]):>6s} in '
            f'{p["grid_ms"] / 1000:.1f} s')
    return line, figures


def main(argv=None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seeds', type=int, default=5, help='runs per pair')
    parser.add_argument('--budget', type=float, default=1.0, help='time budget per call [s]')
    parser.add_argument('--grid-step', type=float, default=0.02, help='[m]')
    parser.add_argument('--grid-yaws', type=int, default=16)
    parser.add_argument('--pairs', default='', help="comma-separated '<scene>/<object>'")
    parser.add_argument('--proposed', action='store_true',
                        help='apply the proposed parameter changes (experiments.PROPOSED)')
    args = parser.parse_args(argv)
    warnings.filterwarnings('ignore', category=DeprecationWarning)
    entries = ex.select(args.pairs)
    cell = load_cell()
    config = load_planner_config()
    perception = None
    if args.proposed:
        config, perception = ex.proposed_planner(config), ex.proposed_perception()
    planner = PlacementPlanner(config, cell)
    grid = GridConfig(step=args.grid_step, yaw_steps=args.grid_yaws)
    search_budget = args.budget - min(config.motion_fraction * args.budget,
                                      config.max_motion_time)
    began = time.perf_counter()
    scenes, raw, rows = {}, {}, {}
    print(f'budget {args.budget} s (search {search_budget:.2f} s), {args.seeds} seeds, grid '
          f'{args.grid_step * 100:g} cm x {args.grid_yaws} yaws'
          + (', proposed changes ' + json.dumps(ex.PROPOSED) if args.proposed else ''))
    print('times in ms (medians over the runs that found one); gap = best z - grid z [mm]; '
          'mcts5/rand5: search time to within 5 mm of the optimum')
    for entry in entries:
        truth = ex.load_truth(entry.scene)
        key = (entry.scene, ex.min_height(entry, truth))
        if key not in scenes:
            scenes[key] = ex.experiment_scene(entry, perception, cell, truth)
        raw[entry.name] = run_pair(planner, scenes[key], entry, args.seeds, args.budget, grid)
        line, rows[entry.name] = _pair_row(entry.name, raw[entry.name], search_budget)
        print(line, flush=True)
    found = [p for p in raw.values() if p['found']]

    def pooled(key):
        return [v for p in found for v in p[key]]

    def pooled_within(key):
        return [search_budget if t is None else t for name, p in raw.items()
                if rows[name]['mcts_within_ms'] is not None for t in p[key]]

    speedups = [r['speedup_vs_random'] for r in rows.values()
                if r['speedup_vs_random'] is not None]
    headline = {
        'first_feasible_ms_median': _ms(_median(pooled('first_feasible'))),
        'best_ms_median': _ms(_median(pooled('best'))),
        'gap_to_grid_mm_median': (round(_median(pooled('gap')) * 1000, 2)
                                  if pooled('gap') else None),
        'gap_to_grid_mm_max': (round(max(pooled('gap')) * 1000, 2) if pooled('gap') else None),
        'mcts_within_5mm_ms_median': _ms(_median(pooled_within('mcts_within'))),
        'random_best_ms_median': _ms(_median(pooled_within('random_within'))),
        'speedup_vs_random': round(_median(speedups), 2) if speedups else None,
        'motion_ms_median': _ms(_median(pooled('motion'))),
        'call_ms_median': _ms(_median([t for p in raw.values() for t in p['call']])),
        'call_ms_max': _ms(max((t for p in raw.values() for t in p['call']), default=0.0)),
        'outcomes_matching': sum(r['outcome_ok'] for r in rows.values()),
        'pairs': len(rows), 'seeds': args.seeds, 'budget_s': args.budget,
        'grid_step_m': args.grid_step, 'grid_yaws': args.grid_yaws,
        'proposed': bool(args.proposed), 'seconds': round(time.perf_counter() - began, 1),
    }
    checks = {'first_feasible': headline['first_feasible_ms_median'],
              'best': headline['best_ms_median'], 'motion': headline['motion_ms_median'],
              'call': headline['call_ms_median']}
    headline['targets_met'] = {
        **{name: value is not None and value <= TARGETS[name] * 1000
           for name, value in checks.items()},
        'gap_5mm': headline['gap_to_grid_mm_median'] is not None
        and headline['gap_to_grid_mm_median'] <= WITHIN * 1000,
        'speedup_vs_random': headline['speedup_vs_random'] is not None
        and headline['speedup_vs_random'] >= TARGETS['speedup_vs_random']}
    print('; '.join(f'{k} {v}' for k, v in headline.items() if k != 'targets_met'))
    headline['per_pair'] = rows
    print(json.dumps(headline, sort_keys=True))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
