# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
What a placement search found, shared by the tree search and the baselines.

The feasible placements in order of discovery, the best one, and when.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import time

import numpy as np

from placing_planner.placement import Evaluation, PlacementEvaluator

__all__ = ['Found', 'SearchOutcome', 'Recorder']

# The constraint each cheap test stands for (PlacementEvaluator.SCREEN_REASONS).
_SCREENED = {'out of reach': 'no IK', 'no support': 'support', 'obstacle': 'object'}


@dataclass(frozen=True, eq=False)
class Found:
    """A feasible placement and when the search saw it [s since the search started]."""

    evaluation: Evaluation
    time: float
    rollout: int


@dataclass(eq=False)
class SearchOutcome:
    """
    Result of one search.

    feasible: every feasible placement seen, in order; best: the highest objective (first seen
    on ties) or None; rollouts: placements evaluated; elapsed [s]; failures: how many
    evaluations failed each constraint ({'no IK', 'arm', 'object', 'support', 'approach'}; a
    placement refused by a cheap test counts under the constraint it tests); stopped: why the
    search ended ('budget', 'rollouts', 'bound', 'exhausted'); screened: placements refused by
    the cheap tests (part of rollouts); exact: placements that went through IK and FCL;
    coverage: share of the search space's cells refuted or pruned, or holding a feasible
    placement (-1 when not measured) [1]; cells: how many cells the space has.
    """

    method: str
    feasible: list = field(default_factory=list)
    best: Found | None = None
    first: Found | None = None
    rollouts: int = 0
    elapsed: float = 0.0
    failures: dict = field(default_factory=lambda: {'no IK': 0, 'arm': 0, 'object': 0,
                                                    'support': 0, 'approach': 0})
    stopped: str = ''
    screened: int = 0
    exact: int = 0
    coverage: float = -1.0
    cells: int = 0

    def summary(self) -> str:
        """One line for a person: rollouts, feasible count and failure tallies."""
        parts = ', '.join(f'{k} {v}' for k, v in self.failures.items())
        searched = (f', {100 * self.coverage:.1f} % of {self.cells} cells searched'
                    if self.coverage >= 0 else '')
        return (f'{self.method}: {self.rollouts} placements checked ({self.screened} by the '
                f'cheap tests alone) in {self.elapsed:.3f} s{searched}, {len(self.feasible)} '
                f'feasible; failures: {parts}')


class Recorder:
    """
    Keeps a SearchOutcome up to date.

    improvement_tolerance: an objective counts as better only when it beats the best by more
    than this [objective units]; started: time.perf_counter() value the search's times count
    from (None: now), so that a caller can count its set-up too.
    """

    def __init__(self, method: str, improvement_tolerance: float = 1e-4,
                 keep: int = 1000, started: float | None = None) -> None:
        """Initialise; see the class docstring."""
        self.outcome = SearchOutcome(method)
        self.tolerance = improvement_tolerance
        self.keep = keep
        self.start = time.perf_counter() if started is None else float(started)

    def now(self) -> float:
        """Seconds since the search started."""
        return time.perf_counter() - self.start

    def improves(self, evaluation: Evaluation) -> bool:
        """Return True when evaluation's objective beats the best feasible one so far."""
        best = self.outcome.best
        return best is None or evaluation.objective > best.evaluation.objective + self.tolerance

    def record(self, evaluation: Evaluation) -> bool:
        """Count one evaluation; return True when it is feasible and improves the best."""
        outcome = self.outcome
        outcome.rollouts += 1
        if evaluation.screened:
            outcome.screened += 1
            outcome.failures[_SCREENED[evaluation.screened]] += 1
            return False
        outcome.exact += 1
        if not evaluation.reach_checked:
            outcome.failures['support'] += 1
        elif not evaluation.reachable:
            outcome.failures['no IK'] += 1
        else:
            outcome.failures['arm'] += not evaluation.arm_free
            outcome.failures['object'] += not evaluation.object_free
            outcome.failures['support'] += not evaluation.stable
            outcome.failures['approach'] += not evaluation.approach_free
        if not evaluation.feasible:
            return False
        improved = self.improves(evaluation)
        found = Found(evaluation, self.now(), outcome.rollouts)
        if len(outcome.feasible) < self.keep or improved:
            outcome.feasible.append(found)
        if outcome.first is None:
            outcome.first = found
        if improved:
            outcome.best = found
        return improved

    def record_screened(self, codes) -> None:
        """Count placements refused by the cheap tests (codes from PlacementEvaluator.screen)."""
        outcome = self.outcome
        tally = np.bincount(np.asarray(codes, dtype=np.int64),
                            minlength=len(PlacementEvaluator.SCREEN_REASONS) + 1)
        for code, reason in enumerate(PlacementEvaluator.SCREEN_REASONS, start=1):
            count = int(tally[code])
            outcome.rollouts += count
            outcome.screened += count
            outcome.failures[_SCREENED[reason]] += count

    def finish(self, stopped: str) -> SearchOutcome:
        """Stamp the elapsed time and the stop reason; return the outcome."""
        self.outcome.elapsed = self.now()
        self.outcome.stopped = stopped
        return self.outcome
