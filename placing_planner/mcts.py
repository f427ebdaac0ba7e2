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
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import time

import numpy as np

from placing_planner.errors import ConfigError
from placing_planner.outcome import Recorder, SearchOutcome
from placing_planner.placement import Evaluation, PlacementEvaluator
from placing_planner.search_tree import SearchNode, SearchSpace
from placing_planner.validation import check_int, check_number

__all__ = ['MctsConfig', 'relaxation_reward', 'run_mcts']


@dataclass(frozen=True)
class MctsConfig:
    """
    Tree search settings.

    exploration: c of UCB1 [1] (0.5 as Haustein et al.); *_weight: constraint relaxation
    weights [1]; improvement_tolerance: a better objective must exceed the best by this
    [objective units]; max_rollouts: stop after this many (0: only the deadline);
    stop_at_bound: stop once the best reaches the objective's upper bound;
    prune_regions: close a region once its objective bound cannot beat the best placement
    (for lowest-first: every region as high as the best one or higher; regions at the overall
    bound stay open for further candidates); an addition to
    Haustein et al., whose reward keeps returning to a solved region (0.75 for a feasible
    placement that does not improve); regions_by_bound: open the regions in order of their
    objective bound (lowest first) rather than randomly (also an addition).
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
        object.__setattr__(self, 'stop_at_bound', bool(self.stop_at_bound))
        object.__setattr__(self, 'prune_regions', bool(self.prune_regions))
        object.__setattr__(self, 'regions_by_bound', bool(self.regions_by_bound))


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
            rng: np.random.Generator) -> SearchNode:
    """Descend by UCB1 / open-a-child scores to an unvisited node or a leaf."""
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
        uct = means + c * np.sqrt(2.0 * log_visits / visits)
        best = int(np.argmax(uct))
        if can_open and means.mean() + c * math.sqrt(2.0 * log_visits / len(children)) \
                >= uct[best]:
            node = space.add_child(node, rng)
        else:
            node = children[best]
    return node


def run_mcts(space: SearchSpace, evaluator: PlacementEvaluator, deadline: float,
             rng: np.random.Generator, config: MctsConfig = MctsConfig(),
             wanted: int = 1) -> SearchOutcome:
    """
    Search until time.perf_counter() reaches deadline [s] (or a stop rule); see module.

    wanted: with stop_at_bound, stop only once this many feasible placements reach the bound
    (so that several candidates can be returned).
    """
    recorder = Recorder('mcts', config.improvement_tolerance)
    root = space.root
    if not space.region_indices:
        return recorder.finish('exhausted')
    bound = evaluator.objective_bound
    region_bounds = evaluator.region_bounds()
    if config.regions_by_bound:
        space.set_region_priority(region_bounds)
    at_bound = 0
    stopped = 'budget'
    while True:
        if time.perf_counter() >= deadline:
            break
        if config.max_rollouts and recorder.outcome.rollouts >= config.max_rollouts:
            stopped = 'rollouts'
            break
        node = _select(space, root, config.exploration, rng)
        if node.region < 0:
            stopped = 'exhausted'
            break
        leaf = space.random_leaf(node, rng)
        evaluation = evaluator.evaluate(*space.sample(leaf, rng), rng)
        improved = recorder.record(evaluation)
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
        if best is None or not evaluation.feasible:
            continue
        if config.stop_at_bound and evaluation.objective >= bound - config.improvement_tolerance:
            at_bound += 1
            if at_bound >= wanted:
                stopped = 'bound'
                break
        if improved and config.prune_regions:
            # Regions that cannot improve on the best placement, except those that can reach the
            # overall bound (they may still add candidates once the best is there).
            limit = best.evaluation.objective + config.improvement_tolerance
            useless = (region_bounds <= limit) & (
                region_bounds < bound - config.improvement_tolerance)
            for region in np.flatnonzero(useless):
                space.close_region(int(region))
    return recorder.finish(stopped)
