# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Support check: does the perceived surface carry the object's placement face.

Thesis 3.4: every vertex of the object's placement face needs at least n support-cloud points
within a radius r. Section 2.2 (Baumgartl et al., Haustein et al.): the centre of mass must also
project inside the support polygon, here the convex hull of the support points under the face
(within the radius of its plane), shrunk by a margin.

Choice of n and r: after the thesis's decimation by 4 a D435 at 848 x 480 samples about one point
every 4.5 mm at 0.5 m and 7.6 mm at 0.85 m (the container floor). A vertex over the inside of a
surface then sees 10-35 points within r = 15 mm, one on a surface's convex corner about a
quarter of that (3-8), one past an edge by more than r none. n = 3 keeps corner placements and
refuses an overhang beyond about r; a lone flying pixel (which the temporal filter mostly removes)
cannot carry a vertex. r = 15 mm is below the 2.5 cm radius of the can tops of thesis 4.1.2, so
a vertex between two cans still finds their tops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_planner.errors import InputError
from placing_planner.validation import check_int, check_number
from scipy.spatial import cKDTree, ConvexHull, QhullError

__all__ = ['SupportConfig', 'SupportResult', 'SupportChecker']


@dataclass(frozen=True)
class SupportConfig:
    """
    Support check settings.

    radius: r around each face vertex [m]; min_points: n within it [1];
    com_margin: the centre of mass must lie this far inside the support polygon [m] (1 cm as
    Haustein et al.); band: support points count for the polygon within this height of the
    face plane [m] (0: use radius).
    """

    radius: float = 0.015
    min_points: int = 3
    com_margin: float = 0.01
    band: float = 0.0

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'radius',
                           check_number('radius', self.radius, 0.0, 0.2, low_open=True))
        object.__setattr__(self, 'min_points', check_int('min_points', self.min_points, 1))
        object.__setattr__(self, 'com_margin',
                           check_number('com_margin', self.com_margin, 0.0, 0.2))
        object.__setattr__(self, 'band', check_number('band', self.band, 0.0, 0.2))


@dataclass(frozen=True, eq=False)
class SupportResult:
    """
    Outcome of a support check.

    stable: both tests passed; vertex_counts: (K,) points near each vertex;
    com_distance: centre of mass to the support polygon's boundary [m], + inside, -inf when
    there is no polygon; reason: '' or why it failed.
    """

    stable: bool
    vertex_counts: np.ndarray
    com_distance: float
    reason: str


class SupportChecker:
    """KD-tree over one scene's support cloud (P, 3) float32 world frame [m], built once."""

    def __init__(self, support_points: np.ndarray,
                 config: SupportConfig = SupportConfig()) -> None:
        """Initialise; see the class docstring."""
        points = np.asarray(support_points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise InputError(f'support points must be (P, 3), got {points.shape}')
        self.points = points[np.all(np.isfinite(points), axis=1)]
        self.config = config
        self.tree = cKDTree(self.points) if len(self.points) else None
        self.checks = 0

    def check(self, face: np.ndarray, com: np.ndarray, surface_z: float) -> SupportResult:
        """
        Check a placement face.

        face: (K, 3) vertices of the placement face in the world, a convex polygon (any
        orientation); com: (3,) world centre of mass; surface_z: height of the surface the face
        rests on [m] (the face is tested there, not at a release clearance above it).
        """
        self.checks += 1
        config = self.config
        face = np.array(face, dtype=np.float64).reshape(-1, 3)
        face[:, 2] += surface_z - face[:, 2].min()
        if self.tree is None:
            return SupportResult(False, np.zeros(len(face), int), -np.inf, 'no support points')
        counts = np.asarray(self.tree.query_ball_point(face, config.radius, return_length=True))
        if np.any(counts < config.min_points):
            worst = int(np.argmin(counts))
            return SupportResult(False, counts, -np.inf,
                                 f'vertex {worst} has {int(counts[worst])} support points within '
                                 f'{config.radius * 100:.1f} cm (needs {config.min_points})')
        distance = self._com_distance(face, np.asarray(com, dtype=np.float64), surface_z)
        if distance < config.com_margin:
            return SupportResult(False, counts, distance,
                                 f'centre of mass {distance * 100:.1f} cm inside the support '
                                 f'polygon (needs {config.com_margin * 100:.1f} cm)')
        return SupportResult(True, counts, distance, '')

    def _com_distance(self, face: np.ndarray, com: np.ndarray, surface_z: float) -> float:
        """Distance of com's xy to the boundary of the hull of the points under the face."""
        band = self.config.band or self.config.radius
        flat = face[:, :2]
        centre = flat.mean(axis=0)
        reach = float(np.max(np.linalg.norm(flat - centre, axis=1)))
        ids = self.tree.query_ball_point([centre[0], centre[1], surface_z],
                                         float(np.hypot(reach, band)))
        if len(ids) < 3:
            return -np.inf
        near = self.points[ids]
        near = near[np.abs(near[:, 2] - surface_z) <= band]
        inside = near[_inside_convex(flat, near[:, :2])][:, :2]
        if len(inside) < 3:
            return -np.inf
        try:
            hull = ConvexHull(inside)
        except QhullError:
            return -np.inf
        # equations: n . x + d <= 0 inside; distance to the boundary is min(-(n . x + d)).
        return float(np.min(-(hull.equations[:, :2] @ com[:2] + hull.equations[:, 2])))


def _inside_convex(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Return (M,) bool: which points (M, 2) lie inside the convex polygon (K, 2), any winding."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    relative = points[:, None, :] - polygon[None, :, :]
    cross = edges[None, :, 0] * relative[..., 1] - edges[None, :, 1] * relative[..., 0]
    return np.all(cross >= -1e-12, axis=1) | np.all(cross <= 1e-12, axis=1)
