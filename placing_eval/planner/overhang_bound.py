# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The least edge overhang that any pose of an object can have on a scene's ground truth.

    python -m placing_eval.planner.overhang_bound [--pairs water_bottles/box_26x20 ...]
        [--cell 0.002] [--yaw-step 1.0] [--no-cache]

`make eval-planner` measures every returned placement's overhang with
DropTester.support_of: the largest distance from a point of a bottom-face edge to the nearest
spot where the truth holds the face up. This command asks the converse for each chapter-4
pair: over every pose of the object's bottom face (x, y on a grid of `cell`, yaw every
`yaw_step` degrees) at every support level at or above the pair's lowest allowed height
(experiments.min_height), resting on nothing higher than the level, what is the smallest
largest overhang? When it exceeds the planner's support radius, no placement of the pair can
meet both "found" and "largest overhang <= the support radius".

The truth's tops come from the same MuJoCo scene and the same rule as support_of (straight
rays from above; a level supports where its top lies at most support_gap below it, and a top
more than 5 mm above it blocks the face). The poses are sampled, so `slack` says how much a
pose between the samples could do better: one cell's half diagonal for the position, for the
rounding of the edge points and for the raster of the tops each, the yaw step's sweep of
the farthest corner, and half of support_of's own step along an edge (its largest distance
can fall that short of the edge's). `lower_bound` = the sampled least minus slack: no pose
does better, as long as every support is wider than a cell (a thinner one can fall between
the raster's rays).
Results are kept in placing_eval/out/overhang_cache (bound_cache), which `make eval-planner`
reads; a pair takes 0.2-6 minutes.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
import math

import numpy as np
from placing_common.cell import DEFAULT_CELL_FILE, load_cell
from placing_eval.planner import bound_cache, experiments as ex
from placing_eval.planner.physics import DropTester, PhysicsConfig, truth_shapes
from placing_planner.planner import DEFAULT_PLANNER_FILE, load_planner_config, PlacementPlanner
from scipy import ndimage, signal

__all__ = ['OverhangBound', 'least_overhang', 'figures', 'pair_bound', 'DEFAULT_CELL',
           'DEFAULT_YAW_STEP', 'main']

_ABOVE = 0.005  # [m] a top this far above the face holds it up or blocks it (support_of's)
DEFAULT_CELL, DEFAULT_YAW_STEP = bound_cache.DEFAULT_CELL, bound_cache.DEFAULT_YAW_STEP


@dataclass(frozen=True)
class OverhangBound:
    """
    The least largest edge overhang over the sampled poses of one object.

    overhang: that least, as support_of reports it [m] (inf: no pose rests on any level);
    level: the support height of the best pose [m]; pose: its (x [m], y [m], yaw [rad]);
    slack: how much better a pose between the samples can be [m]; levels: the support heights
    looked at [m].
    """

    overhang: float
    level: float
    pose: tuple
    slack: float
    levels: tuple

    @property
    def lower_bound(self) -> float:
        """Return the overhang that no pose beats [m]."""
        return max(self.overhang - self.slack, 0.0)


def _levels(tops: np.ndarray, lowest: float, cell: float, smallest_area: float) -> list:
    """
    Return the support heights (1 mm bins) at or above lowest with smallest_area of tops.

    The largest first: a flat face that holds the object ends the search early.
    """
    finite = tops[np.isfinite(tops) & (tops >= lowest - 0.0005)]
    if not finite.size:
        return []
    bins, counts = np.unique(np.round(finite, 3), return_counts=True)
    order = np.argsort(-counts, kind='stable')
    return [float(bins[k]) for k in order if counts[k] * cell * cell >= smallest_area]


def _outline(size, yaw: float, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the rectangle's edge cells (K, 2) int offsets and its filled (n, m) bool mask.

    size: (2,) edges [m]; the offsets are from the centre cell, the mask centred on it.
    """
    half = np.asarray(size, dtype=np.float64)[:2] / 2
    c, s = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[c, -s], [s, c]])
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half @ rotation.T
    points = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / (cell / 2))))
        t = np.linspace(0.0, 1.0, count + 1)[:, None]
        points.append(a + t * (b - a))
    edge = np.unique(np.round(np.vstack(points) / cell).astype(np.int64), axis=0)
    reach = int(np.abs(edge).max())
    grid = np.arange(-reach, reach + 1) * cell
    xy = np.stack(np.meshgrid(grid, grid, indexing='ij'), axis=-1) @ rotation
    filled = np.all(np.abs(xy) <= half + 1e-9, axis=-1)
    return edge, filled


def _shifted_max(distance: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Return (NX, NY): at each cell the largest distance at cell + offset (inf outside)."""
    out = np.zeros_like(distance)
    nx, ny = distance.shape
    padded = np.full((nx + 2 * nx, ny + 2 * ny), np.inf)
    padded[nx:2 * nx, ny:2 * ny] = distance
    for di, dj in offsets:
        if abs(di) >= nx or abs(dj) >= ny:
            return np.full_like(distance, np.inf)
        np.maximum(out, padded[nx + di:2 * nx + di, ny + dj:2 * ny + dj], out=out)
    return out


def _enclosing_radius(mask: np.ndarray, cell: float) -> float:
    """Return a radius [m] of a disk that holds every true cell of mask (half its box's span)."""
    cells = np.argwhere(mask)
    if not len(cells):
        return 0.0
    span = (cells.max(axis=0) - cells.min(axis=0) + 1) * cell
    return float(np.hypot(span[0], span[1])) / 2


def least_overhang(tester: DropTester, size, low, high, lowest: float = -math.inf,
                   cell: float = DEFAULT_CELL, yaw_step: float = DEFAULT_YAW_STEP
                   ) -> OverhangBound:
    """
    Return the least largest edge overhang of a box's bottom face over the area low..high.

    tester: the scene's DropTester; size: (3,) box edges [m]; low, high: (2,) world xy corners
    of the area the face's centre may take [m]; lowest: the lowest support height looked at
    [m]; cell: the raster and position step [m]; yaw_step [rad] over half a turn (a
    rectangle's symmetry).
    """
    config: PhysicsConfig = tester.config
    size = np.asarray(size, dtype=np.float64)
    margin = float(np.hypot(size[0], size[1])) / 2 + cell
    xs = np.arange(low[0] - margin, high[0] + margin + 1e-9, cell)
    ys = np.arange(low[1] - margin, high[1] + margin + 1e-9, cell)
    nodes = np.stack(np.meshgrid(xs, ys, indexing='ij'), axis=-1).reshape(-1, 2)
    tops = tester.surface_tops(nodes, 10.0).reshape(len(xs), len(ys))
    centres = ((xs[:, None] >= low[0]) & (xs[:, None] <= high[0])
               & (ys[None, :] >= low[1]) & (ys[None, :] <= high[1]))
    levels = _levels(tops, lowest, cell, (2 * cell) ** 2)
    # support_of samples each edge every overhang_step: its largest distance can fall short of
    # the edge's by half a step
    slack = 3 * cell / math.sqrt(2) + margin * yaw_step / 2 + config.overhang_step / 2
    best = OverhangBound(math.inf, math.nan, (math.nan, math.nan, math.nan), slack,
                         tuple(levels))
    shapes = [_outline(size, yaw, cell) for yaw in np.arange(0.0, math.pi, yaw_step)]
    half_diagonal = float(np.hypot(size[0], size[1])) / 2
    half_short = float(min(size[0], size[1])) / 2
    for level in levels:
        if best.overhang == 0.0:
            break
        supported = (tops >= level - config.support_gap) & (tops <= level + _ABOVE)
        # a face's farthest corner lies at least its half diagonal from any point, so a
        # support within a disk of radius r leaves it half_diagonal - r past it
        if half_diagonal - _enclosing_radius(supported, cell) >= best.overhang + slack:
            continue
        blocked = tops > level + _ABOVE
        # a free face holds its inscribed disk free
        room = ndimage.distance_transform_edt(~blocked) * cell
        if not np.any(centres & (room >= half_short - cell)):
            continue
        blocked = blocked.astype(np.float64)
        distance = ndimage.distance_transform_edt(~supported) * cell
        for index, (edge, filled) in enumerate(shapes):
            over = signal.fftconvolve(blocked, filled[::-1, ::-1].astype(np.float64), 'same')
            free = centres & (over < 0.5)
            if not free.any():
                continue
            worst = np.where(free, _shifted_max(distance, edge), np.inf)
            i, j = np.unravel_index(int(np.argmin(worst)), worst.shape)
            value = max(0.0, float(worst[i, j]) - config.overhang_step / 2)
            if value < best.overhang:
                best = OverhangBound(value, level, (float(xs[i]), float(ys[j]),
                                                    index * yaw_step), slack, tuple(levels))
    return best


def figures(bound: OverhangBound, radius: float) -> dict:
    """Return the JSON figures of a bound (support radius [m])."""
    return {'least_overhang_mm': round(bound.overhang * 1e3, 1),
            'lower_bound_mm': round(bound.lower_bound * 1e3, 1),
            'level_m': round(bound.level, 3), 'pose': [round(v, 4) for v in bound.pose],
            'slack_mm': round(bound.slack * 1e3, 1),
            'above_support_radius': bound.lower_bound > radius}


def pair_bound(entry, planner: PlacementPlanner, cell: float = DEFAULT_CELL,
               yaw_step: float = DEFAULT_YAW_STEP, config: PhysicsConfig = PhysicsConfig(),
               cache: bool = True) -> tuple[dict, bool]:
    """
    Return (figures, cached) of least_overhang for an experiment's object over its container.

    figures: figures() of the bound against the planner's support radius, read from
    bound_cache when it holds this pair (cached True), else computed and stored there.
    """
    truth = ex.load_truth(entry.scene)
    model = planner.catalog[entry.object_name]
    tester = DropTester(truth_shapes(truth.objects, config), model.size, model.mass, config)
    lowest = ex.min_height(entry, truth)
    key = (entry.name, tester.xml, model.size, lowest, cell, yaw_step)
    if cache:
        stored = bound_cache.read(*key)
        if stored is not None:
            return stored, True
    half = np.asarray(truth.container.inner_size[:2], dtype=np.float64) / 2
    bound = least_overhang(tester, model.size, -half, half, lowest, cell, yaw_step)
    out = figures(bound, planner.config.support.radius)
    if cache:
        bound_cache.write(*key, out)
    return out, False


def main(argv=None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--cell', type=float, default=DEFAULT_CELL, help='raster step [m]')
    parser.add_argument('--yaw-step', type=float, default=math.degrees(DEFAULT_YAW_STEP),
                        help='yaw step [deg]')
    parser.add_argument('--no-cache', action='store_true',
                        help='compute every bound again (and do not store it)')
    ex.add_experiment_arguments(parser)
    args = parser.parse_args(argv)
    planner_config = load_planner_config(args.planner_file or DEFAULT_PLANNER_FILE)
    radius = planner_config.support.radius
    planner = PlacementPlanner(planner_config, load_cell(args.cell_file or DEFAULT_CELL_FILE))
    out = {}
    for entry in ex.select(args.pairs):
        if entry.expected != ex.FOUND:
            continue
        bound, cached = pair_bound(entry, planner, args.cell, math.radians(args.yaw_step),
                                   cache=not args.no_cache)
        out[entry.name] = bound
        print(f'{entry.name:28s} least overhang {bound["least_overhang_mm"]:5.1f} mm (no pose '
              f'below {bound["lower_bound_mm"]:5.1f} mm) at level {bound["level_m"]:.3f} m'
              f'{" (cached)" if cached else ""}', flush=True)
    print(json.dumps({'support_radius_mm': radius * 1e3, 'pairs': out}, sort_keys=True))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
