# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Placement objectives xi (higher is better): lowest first by default, clearance, packing.

Each objective scores a placement from its footprint (K, 3) (the placement face's vertices in
the world frame [m]) and the height of its bottom face [m], and knows an upper bound of its
value so that a search can stop once nothing better can exist.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from placing_common.cell import Container
from placing_planner.errors import ConfigError
from placing_planner.validation import check_number

__all__ = ['ObjectiveConfig', 'Objective', 'LowestFirst', 'Clearance', 'Packing',
           'make_objective', 'OBJECTIVES']

OBJECTIVES = ('lowest', 'clearance', 'packing')


@dataclass(frozen=True)
class ObjectiveConfig:
    """
    kind: one of OBJECTIVES.

    'lowest': xi = -z of the bottom face [m] (thesis: lowest layer first).
    'clearance': xi = -z + clearance_weight * min(clearance, max_clearance), clearance being
        the horizontal gap between the footprint and the nearest obstacle that rises above the
        bottom face by more than step_tolerance [m].
    'packing': xi = -z - packing_weight * (gap to the nearest x wall + gap to the nearest y
        wall) [m]: corners first, then walls.
    """

    kind: str = 'lowest'
    clearance_weight: float = 0.1
    max_clearance: float = 0.10
    packing_weight: float = 0.1
    step_tolerance: float = 0.01

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        if self.kind not in OBJECTIVES:
            raise ConfigError(f'objective kind must be one of {OBJECTIVES}, got {self.kind!r}')
        for name, high in (('clearance_weight', 100.0), ('max_clearance', 1.0),
                           ('packing_weight', 100.0), ('step_tolerance', 0.1)):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, high))


class Objective:
    """Interface: value(footprint (K, 3), bottom_z) -> float; upper_bound(lowest_z) -> float."""

    name = 'objective'

    def value(self, footprint: np.ndarray, bottom_z: float) -> float:
        """Score a placement; higher is better."""
        raise NotImplementedError

    def upper_bound(self, lowest_z: float) -> float:
        """Largest value any placement can reach when no bottom face can sit below lowest_z."""
        raise NotImplementedError


class LowestFirst(Objective):
    """xi = -z of the bottom face [m]."""

    name = 'lowest'

    def value(self, footprint: np.ndarray, bottom_z: float) -> float:
        """Return -bottom_z."""
        return -float(bottom_z)

    def upper_bound(self, lowest_z: float) -> float:
        """Return -lowest_z."""
        return -float(lowest_z)


class Clearance(Objective):
    """
    Lowest first, plus a bonus for horizontal clearance from taller obstacles.

    obstacle_centers, obstacle_sizes: (N, 3) world-frame cuboids [m] (the container included).
    """

    name = 'clearance'

    def __init__(self, config: ObjectiveConfig, obstacle_centers: np.ndarray,
                 obstacle_sizes: np.ndarray) -> None:
        """Initialise; see the class docstring."""
        self.config = config
        centres = np.asarray(obstacle_centers, dtype=np.float64).reshape(-1, 3)
        sizes = np.asarray(obstacle_sizes, dtype=np.float64).reshape(-1, 3)
        self.low = centres[:, :2] - sizes[:, :2] / 2
        self.high = centres[:, :2] + sizes[:, :2] / 2
        self.top = centres[:, 2] + sizes[:, 2] / 2

    def clearance(self, footprint: np.ndarray, bottom_z: float) -> float:
        """Horizontal gap from the footprint polygon to the nearest taller obstacle [m]."""
        taller = self.top > bottom_z + self.config.step_tolerance
        if not np.any(taller):
            return self.config.max_clearance
        low, high = self.low[taller], self.high[taller]
        polygon = np.asarray(footprint, dtype=np.float64)[:, :2]
        # Footprint vertices to the rectangles.
        gap = np.maximum(np.maximum(low[None] - polygon[:, None], polygon[:, None] - high[None]),
                         0.0)
        best = np.linalg.norm(gap, axis=2).min(axis=0)
        # Rectangle corners to the footprint's edges.
        corners = np.stack([low, np.stack([high[:, 0], low[:, 1]], axis=1), high,
                            np.stack([low[:, 0], high[:, 1]], axis=1)], axis=1).reshape(-1, 2)
        start = polygon
        edge = np.roll(polygon, -1, axis=0) - polygon
        relative = corners[:, None, :] - start[None, :, :]
        t = np.clip(np.einsum('cek,ek->ce', relative, edge) / np.einsum('ek,ek->e', edge, edge),
                    0.0, 1.0)
        nearest = start[None] + t[..., None] * edge[None]
        corner_gap = np.linalg.norm(corners[:, None, :] - nearest, axis=2).min(axis=1)
        best = np.minimum(best, corner_gap.reshape(-1, 4).min(axis=1))
        # (An obstacle overlapping the footprint makes the placement collide anyway.)
        return float(min(best.min(), self.config.max_clearance))

    def value(self, footprint: np.ndarray, bottom_z: float) -> float:
        """Return -bottom_z + clearance_weight * capped clearance."""
        return -float(bottom_z) + self.config.clearance_weight * self.clearance(footprint,
                                                                                bottom_z)

    def upper_bound(self, lowest_z: float) -> float:
        """Return -lowest_z + clearance_weight * max_clearance."""
        return -float(lowest_z) + self.config.clearance_weight * self.config.max_clearance


class Packing(Objective):
    """
    Lowest first, then close to the container's walls (corners best).

    container: the known container (inner faces at x = +-sx/2, y = +-sy/2 in the world).
    """

    name = 'packing'

    def __init__(self, config: ObjectiveConfig, container: Container) -> None:
        """Initialise; see the class docstring."""
        self.config = config
        self.half = np.array(container.inner_size, dtype=np.float64) / 2

    def value(self, footprint: np.ndarray, bottom_z: float) -> float:
        """Return -bottom_z - packing_weight * (x gap + y gap) to the nearest walls."""
        xy = np.asarray(footprint, dtype=np.float64)[:, :2]
        gaps = np.minimum(self.half - xy.max(axis=0), xy.min(axis=0) + self.half)
        return -float(bottom_z) - self.config.packing_weight * float(np.maximum(gaps, 0).sum())

    def upper_bound(self, lowest_z: float) -> float:
        """Return -lowest_z (flush in a corner)."""
        return -float(lowest_z)


def make_objective(config: ObjectiveConfig, obstacle_centers: np.ndarray,
                   obstacle_sizes: np.ndarray, container: Container) -> Objective:
    """Build the configured objective for one scene's obstacles (N, 3) and the container."""
    if config.kind == 'clearance':
        return Clearance(config, obstacle_centers, obstacle_sizes)
    if config.kind == 'packing':
        return Packing(config, container)
    return LowestFirst()
