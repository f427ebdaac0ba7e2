# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Monte Carlo tree search for placements (Haustein et al., IROS 2019; thesis 2.5).

Each iteration descends the tree by UCB1 (mean reward + c sqrt(2 ln N / n)) against a score for
opening a new child (the children's mean reward + c sqrt(2 ln N / #children), infinite while a
node has none) until it reaches an unvisited node or a leaf, rolls out from there to a random
leaf, samples (x, y) from the leaf's points and a yaw in its interval, checks the placement and
back-propagates the reward to the root:
  1 for a feasible placement that improves the best objective;
  0 without IK, and 0 for anything else when the selected node is a leaf;
  otherwise the constraint relaxation (w_arm [arm free] + w_object [object free] +
  w_stable [stable] + w_objective [object free, stable and improving]) / sum of the weights.
The search is anytime: it runs until the deadline, a rollout cap, or (optionally) until the best
placement reaches the objective's upper bound.

Additions to Haustein et al.:
- batched rollouts: a rollout draws `batch` samples from the selected node's subtree at once
  (a random point of the node and a yaw in its interval each: a rollout to a random leaf
  weighted by its points), runs the cheap vectorised tests on all of them and the exact checks
  (IK, FCL) on the first that passes outside the cells the sweep has refuted; the batch
  doubles (up to max_batch) while batches have no survivors, so a barren region costs few
  iterations;
- a root prior: at the root, UCB1's exploration term of a region (and the score for opening
  one) is scaled by sqrt(R p) with p the region's share of the support points, so that many
  tiny regions do not dilute the tree;
- a sweep that refutes the search space cell by cell (search_tree.Lattice): every iteration
  also screens the next `sweep_chunk` open cells, or more chunks while they have no survivors
  (the regions take turns, lowest first in each round, so that a large infeasible low region
  does not hold back the others; regions pruned by the objective bound drop out, and once a
  feasible placement is known so do those that could beat it by less than sweep_gain) and
  checks one survivor exactly, those beside the lowest obstacles first (the shortest descents
  to check, the likeliest to be free; PlacementEvaluator.tops_nearby). Every check marks its
  cell; when no cell is left open the search is exhausted and NO_PLACEMENT is proven at that
  resolution (the rollouts' own samples never refute a cell, so the sweep alone decides what
  is refuted).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import time

import numpy as np

from placing_planner.errors import ConfigError
from placing_planner.outcome import Recorder, SearchOutcome
from placing_planner.placement import Evaluation, PlacementEvaluator
from placing_planner.search_tree import Lattice, sample_many, SearchNode, SearchSpace
from placing_planner.validation import check_flag, check_int, check_number

__all__ = ['MctsConfig', 'relaxation_reward', 'run_mcts']

# Survivors of the cheap tests refined first (PlacementEvaluator.refine), twice as many each
# time after that [1]: most survivors pass, and only one is checked exactly.
_REFINE_CHUNK = 1
# A sweep step screens chunks (the regions taking turns) until one has survivors, at most this
# many times the configured chunk in cells [1].
_SWEEP_CELLS = 16


@dataclass(frozen=True)
class MctsConfig:
    """
    Tree search settings.

    exploration: c of UCB1 [1] (0.5 as Haustein et al.); *_weight: constraint relaxation
    weights [1]; improvement_tolerance: a better objective must exceed the best by this
    [objective units]; max_rollouts: stop after this many iterations (0: only the deadline);
    stop_at_bound: stop once the best reaches the objective's upper bound;
    prune_regions: close a region once its objective bound cannot beat the best placement
    (for lowest-first: every region as high as the best one or higher; regions at the overall
    bound stay open for further candidates); an addition to
    Haustein et al., whose reward keeps returning to a solved region (0.75 for a feasible
    placement that does not improve); regions_by_bound: open the regions in order of their
    objective bound (lowest first) rather than randomly (also an addition); batch: samples
    drawn per rollout and screened together [1], doubled after a batch without survivors up
    to max_batch [1]; sweep_chunk: open cells screened per sweep
    step, doubled while the chunks have no survivors (0: no sweep) [1]; sweep_gain: once a
    feasible placement is known, the sweep passes over the regions whose bound beats it by
    at most this (the rollouts still search them) [objective units]; area_prior: weight
    the root's regions by their point count.
    """

    exploration: float = 0.5
    arm_weight: float = 0.25
    object_weight: float = 0.25
    stability_weight: float = 0.25
    objective_weight: float = 0.25
    improvement_tolerance: float = 1e-4
    max_rollouts: int = 0
    stop_at_bound: bool = True
    prune_regions: bool = True
    regions_by_bound: bool = True
    batch: int = 8
    max_batch: int = 1024
    sweep_chunk: int = 256
    sweep_gain: float = 0.01
    area_prior: bool = True

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'exploration',
                           check_number('exploration', self.exploration, 0.0, 100.0))
        for name in ('arm_weight', 'object_weight', 'stability_weight', 'objective_weight'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 100.0))
        if self.arm_weight + self.object_weight + self.stability_weight + \
                self.objective_weight <= 0:
            raise ConfigError('the relaxation weights must not all be 0')
        object.__setattr__(self, 'improvement_tolerance', check_number(
            'improvement_tolerance', self.improvement_tolerance, 0.0, 1.0))
        object.__setattr__(self, 'max_rollouts',
                           check_int('max_rollouts', self.max_rollouts, 0))
        object.__setattr__(self, 'stop_at_bound', check_flag('stop_at_bound', self.stop_at_bound))
        object.__setattr__(self, 'prune_regions', check_flag('prune_regions', self.prune_regions))
        object.__setattr__(self, 'regions_by_bound',
                           check_flag('regions_by_bound', self.regions_by_bound))
        object.__setattr__(self, 'batch', check_int('batch', self.batch, 1, 4096))
        object.__setattr__(self, 'max_batch', check_int('max_batch', self.max_batch, 1, 65536))
        object.__setattr__(self, 'sweep_chunk', check_int('sweep_chunk', self.sweep_chunk, 0))
        object.__setattr__(self, 'sweep_gain', check_number('sweep_gain', self.sweep_gain, 0.0,
                                                            10.0))
        object.__setattr__(self, 'area_prior', check_flag('area_prior', self.area_prior))


def relaxation_reward(evaluation: Evaluation, improved: bool, config: MctsConfig) -> float:
    """Return the constraint relaxation of an evaluation in [0, 1] (0 without IK)."""
    if not evaluation.reachable:
        return 0.0
    total = (config.arm_weight + config.object_weight + config.stability_weight
             + config.objective_weight)
    value = (config.arm_weight * evaluation.arm_free
             + config.object_weight * evaluation.object_free
             + config.stability_weight * evaluation.stable
             + config.objective_weight * (evaluation.object_free and evaluation.stable
                                          and improved))
    return value / total


def _select(space: SearchSpace, node: SearchNode, c: float,
            rng: np.random.Generator, prior: np.ndarray | None = None) -> SearchNode:
    """
    Descend by UCB1 / open-a-child scores to an unvisited node or a leaf.

    prior: (R,) weights of the regions at the root (mean 1 over them), or None.
    """
    while node.region < 0 or (node.visits > 0 and not node.leaf):
        children = space.open_children(node)
        can_open = len(children) < space.possible_children(node)
        if not children:
            if not can_open:
                return node
            node = space.add_child(node, rng)
            continue
        log_visits = math.log(node.visits) if node.visits > 0 else 0.0
        visits = np.fromiter((child.visits for child in children), float, len(children))
        means = np.fromiter((child.reward for child in children), float,
                            len(children)) / visits
        scale, open_scale = 1.0, 1.0
        if prior is not None and node.region < 0:
            scale = np.sqrt(np.fromiter((prior[child.region] for child in children), float,
                                        len(children)))
            open_scale = math.sqrt(space.next_region_weight(node, rng, prior))
        uct = means + c * scale * np.sqrt(2.0 * log_visits / visits)
        best = int(np.argmax(uct))
        if can_open and means.mean() + c * open_scale * math.sqrt(
                2.0 * log_visits / len(children)) >= uct[best]:
            node = space.add_child(node, rng)
        else:
            node = children[best]
    return node


def _sweep_step(lattice: Lattice, evaluator: PlacementEvaluator, recorder: Recorder,
                pending: list, chunk: list, rng: np.random.Generator,
                retried: set, skip=frozenset()) -> Evaluation | None:
    """
    Screen the next chunks of open cells, check one survivor exactly; return its evaluation.

    Chunks are screened (the regions taking turns) until one has survivors of the cheap
    tests or _SWEEP_CELLS times the configured size has been screened, so that barren low
    regions do not cost an iteration (and a rollout) each. The cheap tests screen a whole
    chunk at once; the refined support tests run on its
    survivors as they come up, one at first, twice as many each time after that (so that a
    survivor near the front is checked exactly without refining the whole chunk first).
    chunk: [cells per screen, configured size, whether a survivor of the current chunk passed
    the refined tests, survivors refined next]; the size is doubled (up to 16 times the
    configured size) after a chunk without such a survivor, back to the configured size after
    one with one. A cell whose IK failed other than by being out of reach is checked a second
    time before it is refuted (retried: the cells checked twice).
    """
    screened = 0
    while not pending and screened < _SWEEP_CELLS * chunk[1]:
        chunk[0] = chunk[1] if chunk[2] else min(16 * chunk[1], 2 * chunk[0])
        chunk[2] = False
        region, cells, xs, ys, yaws = lattice.next_open(chunk[0], skip)
        if region < 0:
            return None
        codes = evaluator.screen(region, xs, ys, yaws, refine=False)
        screened += len(cells)
        recorder.record_screened(codes[codes > 0])
        lattice.refute(cells[codes > 0])
        keep = np.flatnonzero(codes == 0)
        if len(keep) > 1:
            # the survivors beside the lowest obstacles first: the quickest to check exactly
            # and the likeliest to be free (a stable order: the lattice's among equals)
            tops = evaluator.tops_nearby(region, xs[keep], ys[keep], yaws[keep])
            keep = keep[np.argsort(tops, kind='stable')]
        pending.extend([region, int(cells[i]), float(xs[i]), float(ys[i]), float(yaws[i]),
                        False] for i in keep[::-1])
        chunk[3] = _REFINE_CHUNK
    while pending:
        if not pending[-1][5]:
            _refine_pending(lattice, evaluator, recorder, pending, chunk)
            continue
        region, cell, x, y, yaw, _ = pending.pop()
        if lattice.state[cell] != Lattice.OPEN:
            continue
        evaluation = evaluator.evaluate(region, x, y, yaw, rng, screen=False)
        if (not evaluation.reachable and not evaluation.screened and evaluation.reach_checked
                and 'out of reach' not in evaluation.reason and cell not in retried):
            # IK that timed out or did not converge proves nothing: once more, later.
            retried.add(cell)
            pending.insert(0, [region, cell, x, y, yaw, True])
            return evaluation
        lattice.mark(cell, Lattice.FEASIBLE if evaluation.feasible else Lattice.REFUTED)
        return evaluation
    return None


def _refine_pending(lattice: Lattice, evaluator: PlacementEvaluator, recorder: Recorder,
                    pending: list, chunk: list) -> None:
    """Refine the next chunk[3] unrefined survivors at the end of pending (one region's)."""
    count, region = 0, pending[-1][0]
    while (count < min(chunk[3], len(pending)) and not pending[-1 - count][5]
           and pending[-1 - count][0] == region):
        count += 1
    entries = [pending[-1 - k] for k in range(count)]
    codes = evaluator.refine(region, np.array([e[2] for e in entries]),
                             np.array([e[3] for e in entries]),
                             np.array([e[4] for e in entries]))
    del pending[len(pending) - count:]
    passed = [e for e, code in zip(entries, codes) if code == 0]
    for entry in passed:
        entry[5] = True
    pending.extend(passed[::-1])
    recorder.record_screened(codes[codes > 0])
    lattice.refute(np.array([e[1] for e, code in zip(entries, codes) if code > 0],
                            dtype=np.int64))
    chunk[2] = chunk[2] or bool(passed)
    chunk[3] *= 2


def _batch_rollout(space: SearchSpace, node: SearchNode, evaluator: PlacementEvaluator,
                   recorder: Recorder, lattice: Lattice | None, batch: list,
                   rng: np.random.Generator) -> Evaluation:
    """
    Draw a batch of samples from node's subtree, screen them, check one survivor exactly.

    batch: [samples per rollout, configured size, largest size]; doubled after a batch
    without survivors, back to the configured size after one with survivors. The survivor
    checked is the first whose lattice cell the sweep has not refuted (else the first).
    """
    count = batch[0]
    region = node.region
    xs, ys, yaws = sample_many(space, node, count, rng)
    codes = evaluator.screen(region, xs, ys, yaws, refine=False)
    survivors = np.flatnonzero(codes == 0)
    batch[0] = batch[1] if len(survivors) else min(batch[2], 2 * batch[0])
    if lattice is not None and len(survivors) > 1:
        states = lattice.states(region, xs[survivors], ys[survivors], yaws[survivors])
        fresh = states != Lattice.REFUTED
        survivors = np.concatenate([survivors[fresh], survivors[~fresh]])
    # The refined support tests on the survivors in that order, one, then twice as many each
    # time, until one passes: only it is checked exactly.
    i, start, size = -1, 0, _REFINE_CHUNK
    while start < len(survivors):
        chunk = survivors[start:start + size]
        codes[chunk] = evaluator.refine(region, xs[chunk], ys[chunk], yaws[chunk])
        passed = chunk[codes[chunk] == 0]
        if len(passed):
            i = int(passed[0])
            break
        start, size = start + size, 2 * size
    if i < 0:
        recorder.record_screened(codes)
        last = count - 1
        return evaluator.screened_evaluation(region, float(xs[last]), float(ys[last]),
                                             float(yaws[last]), int(codes[last]))
    recorder.record_screened(codes[:i + 1])
    evaluation = evaluator.evaluate(region, float(xs[i]), float(ys[i]), float(yaws[i]), rng,
                                    screen=False)
    if lattice is not None and evaluation.feasible:
        # Only the sweep refutes a cell (at its centre); a feasible sample anywhere counts.
        lattice.mark(lattice.index(region, xs[i], ys[i], yaws[i]), Lattice.FEASIBLE)
    return evaluation


def run_mcts(space: SearchSpace, evaluator: PlacementEvaluator, deadline: float,
             rng: np.random.Generator, config: MctsConfig = MctsConfig(),
             wanted: int = 1, lattice: Lattice | None = None,
             started: float | None = None) -> SearchOutcome:
    """
    Search until time.perf_counter() reaches deadline [s] (or a stop rule); see module.

    wanted: with stop_at_bound, stop only once this many feasible placements reach the bound
    (so that several candidates can be returned). lattice: the cells to account for (and to
    sweep, see MctsConfig.sweep_chunk), or None. max_rollouts counts the tree's iterations
    (each a batch of samples and a sweep step), so a run bounded by it does not depend on the
    clock; SearchOutcome.rollouts counts every placement checked. started: perf_counter
    value the outcome's times count from (None: now; the planner passes the start of its
    set-up, the lattice included).
    """
    recorder = Recorder('mcts', config.improvement_tolerance, started=started)
    root = space.root
    if not space.region_indices:
        return _finish(recorder, 'exhausted', lattice)
    bound = evaluator.objective_bound
    region_bounds = evaluator.region_bounds()
    if config.regions_by_bound:
        space.set_region_priority(region_bounds)
    prior = None
    if config.area_prior:
        counts = np.array([len(r.point_indices) for r in space.regions], dtype=np.float64)
        open_counts = counts[list(space.region_indices)]
        prior = counts / max(1e-12, open_counts.mean())
    at_bound = 0
    stopped = 'budget'
    pending = []
    chunk = [config.sweep_chunk, config.sweep_chunk, True, _REFINE_CHUNK]
    batch = [config.batch, config.batch, max(config.batch, config.max_batch)]
    retried = set()
    skip, skip_below = frozenset(), None
    iterations = 0
    while True:
        if time.perf_counter() >= deadline:
            break
        if config.max_rollouts and iterations >= config.max_rollouts:
            stopped = 'rollouts'
            break
        iterations += 1
        if lattice is not None and lattice.exhausted():
            stopped = 'exhausted'
            break
        if lattice is not None and config.sweep_chunk:
            best = recorder.outcome.best
            if best is not None and best.evaluation.objective != skip_below:
                # Regions that could improve the best by less than sweep_gain are left to the
                # rollouts (their cells stay open).
                skip_below = best.evaluation.objective
                skip = frozenset(int(r) for r in np.flatnonzero(
                    region_bounds <= skip_below + config.sweep_gain))
                pending[:] = [p for p in pending if p[0] not in skip]
            swept = _sweep_step(lattice, evaluator, recorder, pending, chunk, rng, retried,
                                skip)
            if swept is not None:
                recorder.record(swept)
            if time.perf_counter() >= deadline:
                break
        node = _select(space, root, config.exploration, rng, prior)
        if node.region < 0:
            stopped = 'exhausted'
            break
        evaluation = _batch_rollout(space, node, evaluator, recorder, lattice, batch, rng)
        improved = (recorder.record(evaluation) if not evaluation.screened else False)
        if evaluation.feasible and improved:
            reward = 1.0
        elif node.leaf:
            reward = 0.0
        else:
            reward = relaxation_reward(evaluation, improved, config)
        while node is not None:
            node.visits += 1
            node.reward += reward
            node = node.parent
        best = recorder.outcome.best
        if best is None:
            continue
        if best.evaluation.objective >= bound - config.improvement_tolerance and (
                config.stop_at_bound):
            at_bound = sum(f.evaluation.objective >= bound - config.improvement_tolerance
                           for f in recorder.outcome.feasible)
            if at_bound >= wanted:
                stopped = 'bound'
                break
        if config.prune_regions and (improved or evaluation is not None):
            # Regions that cannot improve on the best placement, except those that can reach the
            # overall bound (they may still add candidates once the best is there).
            limit = best.evaluation.objective + config.improvement_tolerance
            useless = (region_bounds <= limit) & (
                region_bounds < bound - config.improvement_tolerance)
            for region in np.flatnonzero(useless):
                if int(region) not in space.closed:
                    space.close_region(int(region))
                    if lattice is not None:
                        lattice.prune(int(region))
    return _finish(recorder, stopped, lattice)


def _finish(recorder: Recorder, stopped: str, lattice: Lattice | None) -> SearchOutcome:
    outcome = recorder.finish(stopped)
    if lattice is not None:
        outcome.coverage = lattice.covered()
        outcome.cells = lattice.size
    return outcome
