# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Benchmark the planner on the thesis's chapter-4 scenes as perceived from their bags.

    python -m placing_eval.planner.bench_chapter4 [--seeds 5] [--budget 1.0] [--proposed]

Per experiment (placing_eval.planner.experiments) on the PERCEIVED scene of its bag:

- the fine reference: every cell of the tree search's own lattice (1 cm x 2 pi / 32 yaw), with
  the same checks, once; cached per scene, object and planner settings under
  placing_eval/out/bench_cache (--no-cache recomputes it); a pair is solvable when the
  reference finds a placement;
- the configured planner (MCTS) through plan(), budget --budget, --seeds seeds: its status
  (a NO_PLACEMENT on a solvable pair is a false one), time to the first feasible placement and
  to the best (both from the start of the search, its set-up such as the lattice included; the
  scene's collision world and support tree are built by the reference before, once per
  scene), arm motion time, the whole call; every returned trajectory resampled at 1 kHz
  against the velocity and acceleration limits (timing.limit_violations) and its duration;
  gap = best bottom z of each call - the reference's [mm];
- the search alone (the planner's search share of the budget) for MCTS and for uniform random
  sampling of regions, points and yaws with the same checks: the time each needs to come within
  5 mm of the reference (or of the best any run found when that is better; MCTS's time counts
  its set-up, random sampling has none); runs that never
  get there count as the search budget (censored, marked '>'). speedup_vs_random is the median
  over pairs of random's median time / MCTS's median time;
- checks per second of one MCTS search with every check exact (the cheap tests off, as
  before this change) and with the staged checks, side by side on the same input;
- the place motion's duration with the retiming the planner had when issue 13 was filed
  (baselines.stop_at_every_waypoint: a stop at every transit waypoint) on the very path each
  call returned, beside today's trajectory: motion_speedup_vs_filing is the median over the
  calls of that duration / today's; beside them the least any retiming within the same limits
  can take on that path (baselines.fastest_possible): motion_speedup_bound, the median of the
  filing's duration / that bound, is the largest such ratio any retiming of these paths could
  show, motion_over_bound the median of today's duration / the bound.

Timing figures are medians over the runs that found a placement; the last line printed is one
JSON object with the headline figures and the per-pair ones.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import hashlib
import json
import math
import pathlib
import statistics
import time
import warnings

import numpy as np
from placing_common.cell import DEFAULT_CELL_FILE, load_cell
from placing_common.place import PlaceRequest, PlaceStatus
from placing_eval.planner import experiments as ex
from placing_eval.planner.baselines import fastest_possible, fine_searcher, random_searcher, \
    stop_at_every_waypoint
from placing_planner.object_model import top_grasp
from placing_planner.placement import PlacementProblem
from placing_planner.planner import DEFAULT_PLANNER_FILE, load_planner_config, PlacementPlanner
from placing_planner.timing import limit_violations

__all__ = ['main', 'run_pair', 'TARGETS', 'WITHIN']

# Targets [s] and the speed-up over uniform sampling [1] (issue 13).
TARGETS = {'first_feasible': 0.020, 'best_within_5mm_median': 0.100,
           'best_within_5mm_p100': 0.300, 'speedup_vs_random': 3.0, 'checks_ratio': 10.0,
           'motion_speedup_vs_filing': 2.0}
CACHE_DIR = pathlib.Path(__file__).resolve().parents[1] / 'out' / 'bench_cache'
# "Near the optimum": within this much of the reference objective [m of height].
WITHIN = 0.005
# Part of a reference's cache key: raised when the checks change what is feasible (2: the
# support test at the release height; 3: the release at the level min_points carry), so that
# no stale reference is reused.
REFERENCE_VERSION = 3


def _median(values) -> float:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return float(statistics.median(values)) if values else float('nan')


def _median_ratio(numerators: list, denominators: list) -> float | None:
    """Return the median of numerators[i] / denominators[i] (2 decimals), None without any."""
    ratios = [a / b for a, b in zip(numerators, denominators) if b > 0]
    return round(_median(ratios), 2) if ratios else None


def _ms(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else round(value * 1000, 1)


def _time_to(outcome, reference: float) -> float | None:
    """Seconds until a search's feasible placement came within WITHIN of reference."""
    for found in outcome.feasible:
        if found.evaluation.objective >= reference - WITHIN:
            return found.time
    return None


def _digest(scene, entry, planner) -> str:
    """Key of a fine reference: the scene's arrays, the object and the planner's settings."""
    digest = hashlib.sha1(f'reference {REFERENCE_VERSION}'.encode())
    for array in (scene.support_points, scene.obstacle_centers, scene.obstacle_sizes):
        digest.update(np.ascontiguousarray(array).tobytes())
    for region in scene.regions:
        digest.update(np.ascontiguousarray(region.point_indices).tobytes())
        digest.update(repr(round(float(region.height), 9)).encode())
    config = planner.config
    digest.update(repr((entry.name, config.support, config.placement, config.tree,
                        config.collision, config.ik, config.objective, config.robot)).encode())
    return digest.hexdigest()[:16]


def fine_reference(planner: PlacementPlanner, scene, entry, problem, cache: bool = True
                   ) -> dict:
    """Return {'objective', 'feasible', 'checked', 'seconds'} of the fine lattice (cached)."""
    path = CACHE_DIR / f'{entry.name.replace("/", "__")}_{_digest(scene, entry, planner)}.json'
    if cache and path.is_file():
        return {**json.loads(path.read_text()), 'cached': True}
    began = time.perf_counter()
    outcome, _ = planner.search(scene, problem, np.random.default_rng(0), math.inf,
                                searcher=fine_searcher(planner.config.tree,
                                                       planner.config.mcts.improvement_tolerance))
    out = {'objective': outcome.best.evaluation.objective if outcome.best else None,
           'feasible': len(outcome.feasible), 'checked': outcome.rollouts,
           'seconds': round(time.perf_counter() - began, 3)}
    if cache:
        CACHE_DIR.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(out))
    return {**out, 'cached': False}


def checks_per_second(planner: PlacementPlanner, scene, problem, grasp, budget: float
                      ) -> tuple:
    """Return (exact only, staged) checks per second of one MCTS search of budget [s] each."""
    rates = []
    for screen in (False, True):
        placement = replace(planner.config.placement, screen=screen)
        other = planner.with_config(placement=placement)
        staged = PlacementProblem(problem.model, grasp, placement)
        outcome, _ = other.search(scene, staged, np.random.default_rng(99),
                                  time.perf_counter() + budget)
        rates.append(outcome.rollouts / max(outcome.elapsed, 1e-9))
    return tuple(rates)


class _MotionRecorder:
    """Passes every call on to a MotionPlanner and keeps the last successful MotionResult."""

    def __init__(self, motion) -> None:
        """Initialise; see the class docstring."""
        self._motion = motion
        self.last = None

    def __getattr__(self, name: str):
        """Everything else is the wrapped planner's."""
        return getattr(self._motion, name)

    def plan(self, *args, **kwargs):
        """Plan as the wrapped planner does; keep the result when it succeeded."""
        result = self._motion.plan(*args, **kwargs)
        if result.success:
            self.last = result
        return result


def _path_durations(planner: PlacementPlanner, motion) -> tuple[float, float]:
    """
    Return the durations [s] along a MotionResult's path: (filing-time retiming, bound).

    The bound is the least any retiming within the same limits can take (fastest_possible).
    """
    tools = np.array([planner.robot.tool_pose(q)[:3, 3] for q in motion.path])
    arguments = (motion.path, motion.descent_index, tools, planner.robot.velocity_limits,
                 planner.config.motion)
    return stop_at_every_waypoint(*arguments), fastest_possible(*arguments)


def _plan_recorded(planner: PlacementPlanner, scene, request, rng) -> tuple:
    """Return (PlaceResult, (filing-time duration, bound) [s] on its path or None)."""
    recorder = _MotionRecorder(planner.motion)
    planner.motion = recorder
    try:
        result = planner.plan(scene, request, rng)
    finally:
        planner.motion = recorder._motion
    if result.status is not PlaceStatus.SUCCESS or recorder.last is None:
        return result, None
    return result, _path_durations(planner, recorder.last)


def run_pair(planner: PlacementPlanner, scene, entry, seeds: int, budget: float,
             cache: bool = True) -> dict:
    """Benchmark one experiment on its perceived scene; return its figures (seconds, m)."""
    model = planner.catalog[entry.object_name]
    request = PlaceRequest(object_name=entry.object_name, grasp=top_grasp(model),
                           time_budget=budget, max_candidates=5)
    problem = PlacementProblem(model, request.grasp, planner.config.placement)
    tolerance = planner.config.mcts.improvement_tolerance
    fine = fine_reference(planner, scene, entry, problem, cache)
    fine_best = fine['objective']
    search_budget = budget - min(planner.config.motion_fraction * budget,
                                 planner.config.max_motion_time)
    calls, filing, bounds, traces = [], [], [], {'mcts': [], 'random': []}
    searchers = {'mcts': None,
                 'random': random_searcher(planner.config.mcts.max_rollouts, tolerance)}
    for seed in range(seeds):
        result, durations = _plan_recorded(planner, scene, request, np.random.default_rng(seed))
        calls.append(result)
        if durations is not None:
            filing.append(durations[0])
            bounds.append(durations[1])
        for method in traces:
            outcome, _ = planner.search(scene, problem, np.random.default_rng(1000 + seed),
                                        time.perf_counter() + search_budget,
                                        wanted=request.max_candidates,
                                        searcher=searchers[method])
            traces[method].append(outcome)
    exact_rate, staged_rate = checks_per_second(planner, scene, problem, request.grasp,
                                                search_budget)
    bests = [o.best.evaluation.objective for runs in traces.values() for o in runs if o.best]
    bests += [r.candidates[0].objective for r in calls if r.candidates]
    reference = fine_best
    if bests and (reference is None or max(bests) > reference + WITHIN):
        reference = max(bests)
    found = [r for r in calls if r.status is PlaceStatus.SUCCESS]
    stats = [r.statistics for r in found]
    timing = planner.config.motion.timing
    out = {
        'section': entry.section, 'expected': entry.expected, 'runs': len(calls),
        'found': len(found), 'statuses': sorted({r.status.name for r in calls}),
        'regions': len(scene.regions),
        'reference_z': None if fine_best is None else -fine_best,
        'reference_s': fine['seconds'], 'reference_checked': fine['checked'],
        'reference_feasible': fine['feasible'], 'reference_cached': fine['cached'],
        'false_no_placement': sum(r.status is PlaceStatus.NO_PLACEMENT for r in calls)
        if fine_best is not None else 0,
        'best_z': [-r.candidates[0].objective for r in found],
        'first_feasible': [s.time_to_first_feasible for s in stats],
        'best': [s.time_to_best for s in stats],
        'search': [s.search_time for s in stats],
        'motion': [s.motion_time for s in stats],
        'call': [r.statistics.total_time for r in calls],
        'rollouts': [s.rollouts for s in stats],
        'motion_duration': [r.trajectory.duration for r in found],
        'motion_duration_filing': filing,
        'motion_duration_bound': bounds,
        'limit_violations': sum(limit_violations(r.trajectory, planner.robot.velocity_limits,
                                                 timing) for r in found),
        'checks_per_s_exact': exact_rate, 'checks_per_s': staged_rate,
    }
    out['gap'] = ([z - out['reference_z'] for z in out['best_z']]
                  if out['reference_z'] is not None else [])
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
    reachable = p['reference_z'] is not None or bool(p['best_z'])
    speedup = (_median(rand) / _median(mcts) if reachable and _median(mcts) > 0 else None)
    figures = {
        'expected': p['expected'], 'found': p['found'], 'runs': p['runs'],
        'outcome_ok': (p['found'] == p['runs']) if p['expected'] == ex.FOUND
        else p['found'] == 0,
        'regions': p['regions'],
        'reference_z': None if p['reference_z'] is None else round(p['reference_z'], 4),
        'reference_s': p['reference_s'], 'reference_feasible': p['reference_feasible'],
        'false_no_placement': p['false_no_placement'],
        'statuses': p['statuses'],
        'motion_duration_s': round(_median(p['motion_duration']), 3)
        if p['motion_duration'] else None,
        'motion_duration_filing_s': round(_median(p['motion_duration_filing']), 3)
        if p['motion_duration_filing'] else None,
        'motion_duration_bound_s': round(_median(p['motion_duration_bound']), 3)
        if p['motion_duration_bound'] else None,
        'limit_violations': p['limit_violations'],
        'checks_per_s_exact': round(p['checks_per_s_exact']),
        'checks_per_s': round(p['checks_per_s']),
        'best_z_median': round(_median(p['best_z']), 4) if p['best_z'] else None,
        'gap_mm_median': round(_median(p['gap']) * 1000, 1) if p['gap'] else None,
        'first_feasible_ms': _ms(_median(p['first_feasible'])),
        'best_ms': _ms(_median(p['best'])), 'motion_ms': _ms(_median(p['motion'])),
        'call_ms': _ms(_median(p['call'])),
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
            f'  call {cell(figures["call_ms"]):>6s}  ref z {cell(figures["reference_z"]):>6s} in '
            f'{p["reference_s"]:.1f} s  checks/s {figures["checks_per_s_exact"]} -> '
            f'{figures["checks_per_s"]}  traj {cell(figures["motion_duration_s"])} s '
            f'(at filing {cell(figures["motion_duration_filing_s"])} s, '
            f'bound {cell(figures["motion_duration_bound_s"])} s) '
            f'{",".join(p["statuses"])}')
    return line, figures


def main(argv=None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seeds', type=int, default=5, help='runs per pair')
    parser.add_argument('--budget', type=float, default=1.0, help='time budget per call [s]')
    parser.add_argument('--no-cache', action='store_true',
                        help='recompute the fine references (cached under '
                             'placing_eval/out/bench_cache)')
    ex.add_experiment_arguments(parser)
    args = parser.parse_args(argv)
    warnings.filterwarnings('ignore', category=DeprecationWarning)
    entries = ex.select(args.pairs)
    cell = load_cell(args.cell_file or DEFAULT_CELL_FILE)
    config = load_planner_config(args.planner_file or DEFAULT_PLANNER_FILE)
    perception = None
    if args.proposed:
        config, perception = ex.proposed_planner(config), ex.proposed_perception()
    planner = PlacementPlanner(config, cell)
    tree = config.tree
    search_budget = args.budget - min(config.motion_fraction * args.budget,
                                      config.max_motion_time)
    began = time.perf_counter()
    scenes, raw, rows = {}, {}, {}
    print(f'budget {args.budget} s (search {search_budget:.2f} s), {args.seeds} seeds, fine '
          f'reference {tree.cell_step * 100:g} cm x {tree.cell_yaws} yaws'
          + (', proposed changes ' + json.dumps(ex.PROPOSED) if args.proposed else ''))
    print('times in ms (medians over the runs that found one); gap = best z - reference z '
          '[mm]; mcts5/rand5: search time to within 5 mm of the reference')
    for entry in entries:
        truth = ex.load_truth(entry.scene)
        key = (entry.scene, ex.min_height(entry, truth))
        if key not in scenes:
            scenes[key] = ex.experiment_scene(entry, perception, cell, truth)
        raw[entry.name] = run_pair(planner, scenes[key], entry, args.seeds, args.budget,
                                   not args.no_cache)
        line, rows[entry.name] = _pair_row(entry.name, raw[entry.name], search_budget)
        print(line, flush=True)
    found = [p for p in raw.values() if p['found']]

    def pooled(key):
        return [v for p in found for v in p[key]]

    solvable = [name for name, p in raw.items() if p['reference_z'] is not None]

    def pooled_within(key):
        return [search_budget if t is None else t for name in solvable
                for t in raw[name][key]]

    speedups = [rows[name]['speedup_vs_random'] for name in solvable
                if rows[name]['speedup_vs_random'] is not None]
    within = pooled_within('mcts_within')
    exact = [p['checks_per_s_exact'] for p in raw.values()]
    staged = [p['checks_per_s'] for p in raw.values()]
    headline = {
        'first_feasible_ms_median': _ms(_median(pooled('first_feasible'))),
        'best_ms_median': _ms(_median(pooled('best'))),
        'gap_to_reference_mm_median': (round(_median(pooled('gap')) * 1000, 2)
                                       if pooled('gap') else None),
        'gap_to_reference_mm_max': (round(max(pooled('gap')) * 1000, 2)
                                    if pooled('gap') else None),
        'best_within_5mm_ms_median': _ms(_median(within)),
        'best_within_5mm_ms_p100': _ms(max(within)) if within else None,
        'best_within_5mm_censored': sum(raw[name]['mcts_censored'] for name in solvable),
        'random_within_5mm_ms_median': _ms(_median(pooled_within('random_within'))),
        'speedup_vs_random': round(_median(speedups), 2) if speedups else None,
        'checks_per_s': round(_median(staged)),
        'checks_per_s_exact_only': round(_median(exact)),
        'checks_ratio': round(_median([b / a for a, b in zip(exact, staged) if a > 0]), 1),
        'false_no_placement': sum(p['false_no_placement'] for p in raw.values()),
        'trajectory_limit_violations': sum(p['limit_violations'] for p in raw.values()),
        'trajectories': sum(len(p['motion_duration']) for p in raw.values()),
        'motion_duration_s_median': (round(_median(pooled('motion_duration')), 3)
                                     if pooled('motion_duration') else None),
        'motion_duration_filing_s_median': (round(_median(pooled('motion_duration_filing')), 3)
                                            if pooled('motion_duration_filing') else None),
        'motion_speedup_vs_filing': _median_ratio(pooled('motion_duration_filing'),
                                                  pooled('motion_duration')),
        'motion_duration_bound_s_median': (round(_median(pooled('motion_duration_bound')), 3)
                                           if pooled('motion_duration_bound') else None),
        'motion_speedup_bound': _median_ratio(pooled('motion_duration_filing'),
                                              pooled('motion_duration_bound')),
        'motion_over_bound': _median_ratio(pooled('motion_duration'),
                                           pooled('motion_duration_bound')),
        'motion_ms_median': _ms(_median(pooled('motion'))),
        'call_ms_median': _ms(_median([t for p in raw.values() for t in p['call']])),
        'call_ms_max': _ms(max((t for p in raw.values() for t in p['call']), default=0.0)),
        'outcomes_matching': sum(r['outcome_ok'] for r in rows.values()),
        'solvable_pairs': len(solvable),
        'pairs': len(rows), 'seeds': args.seeds, 'budget_s': args.budget,
        'reference_step_m': tree.cell_step, 'reference_yaws': tree.cell_yaws,
        'proposed': bool(args.proposed), 'seconds': round(time.perf_counter() - began, 1),
    }

    def at_most(name, key):
        value = headline[key]
        return value is not None and value <= TARGETS[name] * 1000

    headline['targets_met'] = {
        'first_feasible': at_most('first_feasible', 'first_feasible_ms_median'),
        'best_within_5mm_median': at_most('best_within_5mm_median',
                                          'best_within_5mm_ms_median'),
        'best_within_5mm_p100': at_most('best_within_5mm_p100', 'best_within_5mm_ms_p100')
        and headline['best_within_5mm_censored'] == 0,
        'speedup_vs_random': headline['speedup_vs_random'] is not None
        and headline['speedup_vs_random'] >= TARGETS['speedup_vs_random'],
        'checks_ratio': headline['checks_ratio'] >= TARGETS['checks_ratio'],
        'false_no_placement': headline['false_no_placement'] == 0,
        'trajectory_limit_violations': headline['trajectory_limit_violations'] == 0,
        'motion_speedup_vs_filing': headline['motion_speedup_vs_filing'] is not None
        and headline['motion_speedup_vs_filing'] >= TARGETS['motion_speedup_vs_filing']}
    print('; '.join(f'{k} {v}' for k, v in headline.items() if k != 'targets_met'))
    headline['per_pair'] = rows
    print(json.dumps(headline, sort_keys=True))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
