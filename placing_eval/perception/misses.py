# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Why the strict recall misses a surface: each missed piece of a randomized split, its cause.

    python -m placing_eval.perception.misses [--split dev] [--count 50] [--resolution 848x480]
        [--scale 1.0] [--frames 2] [--jobs 2] [--set STAGE.FIELD=VALUE ...]

The scenes, frames and scoring are make eval-perception's (placing_eval.perception.random_split,
the last of --frames frames scored). A piece is missed when no region matches it (IoU >= 0.5
and |dh| <= 2 cm). Per missed piece: the scene, its camera's height, the piece, its area, the
regions at its height (|dh| <= 2 cm) that overlap it and the post-filter's candidates at its
height that overlap it, each with the share of the piece it covers. The cause:

- 'rejected: <reason>': a candidate at the piece's height covering at least COVER of it was
  refused by the post-filter (the largest such; its reason, e.g. tilt, bent, curvature);
- 'below IoU': accepted regions at its height cover at least COVER of it, but none matches
  (fragments of it, or a region that also spreads over its surroundings);
- 'joined to another height': nothing at its height covers COVER of it, and at least COVER of
  the grid points that lie on it (within 2 cm of its height) belong to a candidate whose median
  height is more than 2 cm away (a merge across a step: a low box's top taken into the floor);
- 'no region': nothing at its height covers COVER of it (HoPE's gates, the trim, min_points).

The strict precision's other side follows: each accepted region that matches no piece, with
its verdict ('fragment': most of it on one surface's exposed area, at its height, but at IoU
below 0.5; 'false': not), its best IoU, the surface or piece it lies on and the kind of object
its points lie on ('' for the container).

Tune on the dev split only; the test split is for reporting. Last line: one JSON object with
the count of each cause, the misses and the expected pieces, and the unmatched regions by
verdict and object kind.
"""

from __future__ import annotations

import argparse
from collections import Counter
from dataclasses import dataclass
import json
import multiprocessing

import numpy as np
from placing_eval.perception.evaluate import apply_overrides
from placing_eval.perception.random_split import render_setup, run_frames
from placing_eval.perception.scoring import score_scene
from placing_eval.perception.truth_pieces import EvaluationConfig, Grid, mask_iou, \
    region_footprint
from placing_eval.sim.camera import parse_resolution
from placing_eval.sim.errors import SimConfigError
from placing_eval.sim.noise import calibrated_config
from placing_perception.errors import ConfigError
from placing_perception.pipeline import PerceptionConfig

__all__ = ['COVER', 'Overlap', 'miss_cause', 'scene_misses', 'unmatched_regions', 'main']

COVER = 0.5  # [1] share of a piece a region or candidate must cover to name the cause


@dataclass(frozen=True)
class Overlap:
    """
    A region or candidate that overlaps a piece at its height.

    cover: share of the piece's cells it covers [1]; iou: IoU with the piece [1]; points:
    its point count; reason: the post-filter's reason ('' = accepted).
    """

    cover: float
    iou: float
    points: int
    reason: str


def miss_cause(candidates: list[Overlap], cover: float = COVER, elsewhere: float = 0.0) -> str:
    """
    Return the cause of a missed piece (see the module).

    candidates: those at its height; elsewhere: the share of its on-level grid points that
    belong to candidates at another height [1].
    """
    rejected = [c for c in candidates if c.reason and c.cover >= cover]
    if rejected:
        return 'rejected: ' + max(rejected, key=lambda c: c.cover).reason
    accepted = sum(c.cover for c in candidates if not c.reason)
    if accepted >= cover:
        return 'below IoU'
    return 'joined to another height' if elsewhere >= cover else 'no region'


@dataclass(frozen=True, eq=False)
class _Candidates:
    """
    A frame's post-filter candidates on the evaluation grid, found once for all its pieces.

    members: per candidate its (H, W) bool pixels; points: its (N, 3) float64 world points
    [m]; heights: its median height [m]; cells: (H, W, 2) int64 grid cell (i, j) of every pixel,
    inside: (H, W) bool that cell lies on the grid; z: (H, W) world heights [m].
    """

    candidates: tuple
    members: list
    points: list
    heights: list
    cells: np.ndarray
    inside: np.ndarray
    z: np.ndarray

    @classmethod
    def of(cls, result, grid) -> _Candidates:
        """Return the candidates of a PerceptionResult that has labels."""
        x, y, z = result.planes
        members = [result.labels == c.label for c in result.candidates]
        points = [np.stack([plane[inside] for plane in result.planes], axis=1).astype(np.float64)
                  for inside in members]
        heights = [float(np.median(p[:, 2])) if len(p) else np.nan for p in points]
        cells = np.stack([np.floor((x - grid.x0) / grid.cell),
                          np.floor((y - grid.y0) / grid.cell)], axis=-1).astype(np.int64)
        inside = ((cells[..., 0] >= 0) & (cells[..., 0] < grid.shape[0])
                  & (cells[..., 1] >= 0) & (cells[..., 1] < grid.shape[1]))
        return cls(tuple(result.candidates), members, points, heights, cells, inside, z)


def _joined_elsewhere(found: _Candidates, piece, gate: float) -> float:
    """Return the share of the piece's on-level grid points labelled at another height [1]."""
    on = np.zeros(found.z.shape, bool)
    cells = found.cells[found.inside]
    on[found.inside] = piece.mask[cells[:, 0], cells[:, 1]]
    on &= np.abs(found.z - piece.surface.height) <= gate
    if not on.any():
        return 0.0
    away = np.zeros(found.z.shape, bool)
    for members, height in zip(found.members, found.heights):
        if abs(height - piece.surface.height) > gate and np.any(on & members):
            away |= members
    return float(np.count_nonzero(on & away) / np.count_nonzero(on))


def _overlaps(grid, piece, found: _Candidates, factor: float, gate: float) -> list:
    """Return an Overlap per candidate whose points lie at the piece's height and touch it."""
    out = []
    cells = max(np.count_nonzero(piece.mask), 1)
    for candidate, points, height in zip(found.candidates, found.points, found.heights):
        if len(points) == 0 or abs(height - piece.surface.height) > gate:
            continue
        foot = region_footprint(grid, points, factor)
        shared = np.count_nonzero(foot & piece.mask)
        if shared:
            out.append(Overlap(shared / cells, mask_iou(foot, piece.mask),
                               int(candidate.points), candidate.reason))
    return out


def unmatched_regions(score, scene) -> list[dict]:
    """Return a dict per region of a SceneScore that matches no piece (see the module)."""
    kinds = {obj.name: obj.kind for obj in scene.model.objects}
    return [{'scene': scene.name, 'region': verdict.region_id, 'points': verdict.points,
             'area': round(float(verdict.area), 4), 'height': round(float(verdict.height), 3),
             'verdict': verdict.verdict, 'iou': round(float(verdict.iou), 2),
             'lies_on': verdict.piece, 'object_kind': kinds.get(verdict.on_object, '')}
            for verdict in score.regions if verdict.verdict != 'match']


def scene_misses(task) -> dict:
    """
    Return one randomized scene's misses: {'scene', 'expected', 'misses', 'unmatched'}.

    expected: its expected pieces; misses: a dict per missed one; unmatched: the regions
    that match no piece (unmatched_regions). task: (config, split, index, width, height,
    scale, frames, seed).
    """
    config, split, index, width, height, scale, frames, seed = task
    scene, renderer, truth = render_setup(split, index, width, height, frames, seed)
    result, _, measured = run_frames(config, scene, renderer, scale, frames, seed)
    score = score_scene(truth, result.scene, None, config.volume, int(frames), 0.0, measured)
    evaluation = EvaluationConfig()
    half = np.array(truth.container.inner_size) / 2 + evaluation.margin
    grid = Grid.around(-half, half, evaluation.cell_size)
    found = _Candidates.of(result, grid) if result.labels is not None else None
    misses = []
    for piece in score.expected:
        if piece.name in score.piece_matches:
            continue
        overlaps, elsewhere = [], 0.0
        if found is not None:
            overlaps = _overlaps(grid, piece, found, evaluation.footprint_factor,
                                 evaluation.height_gate)
            elsewhere = _joined_elsewhere(found, piece, evaluation.height_gate)
        misses.append({'scene': scene.name, 'camera_height': round(
            float(scene.camera_pose.position[2]), 3), 'piece': piece.name,
            'area': round(float(piece.area), 4),
            'cause': miss_cause(overlaps, elsewhere=elsewhere),
            'joined_elsewhere': round(elsewhere, 2),
            'overlaps': [(round(o.cover, 2), round(o.iou, 2), o.points, o.reason or 'accepted')
                         for o in sorted(overlaps, key=lambda o: -o.cover)[:4]]})
    return {'scene': scene.name, 'expected': len(score.expected), 'misses': misses,
            'unmatched': unmatched_regions(score, scene)}


def main(argv=None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--split', choices=('dev', 'test'), default='dev')
    parser.add_argument('--count', type=int, default=50, help='scenes (default 50)')
    parser.add_argument('--resolution', default='848x480')
    parser.add_argument('--scale', type=float, default=1.0,
                        help='noise scale on the calibrated D435 model (default 1)')
    parser.add_argument('--frames', type=int, default=2, help='frames per scene (default 2)')
    parser.add_argument('--jobs', type=int, default=2, help='worker processes (default 2)')
    parser.add_argument('--set', action='append', default=[], metavar='STAGE.FIELD=VALUE',
                        help='override a PerceptionConfig field')
    args = parser.parse_args(argv)
    try:
        width, height = parse_resolution(args.resolution)
        calibrated_config(args.scale)
        config = apply_overrides(PerceptionConfig(), args.set)
    except (ConfigError, SimConfigError, TypeError, ValueError) as err:
        parser.error(str(err))
    for name, low in (('count', 0), ('frames', 1), ('jobs', 1)):
        if getattr(args, name) < low:
            parser.error(f'--{name} must be at least {low}, got {getattr(args, name)}')
    tasks = [(config, args.split, index, width, height, args.scale, args.frames, 0)
             for index in range(args.count)]
    if args.jobs > 1:
        with multiprocessing.get_context('spawn').Pool(args.jobs) as pool:
            rows = pool.map(scene_misses, tasks)
    else:
        rows = [scene_misses(task) for task in tasks]
    misses = [m for scene in rows for m in scene['misses']]
    unmatched = [m for scene in rows for m in scene['unmatched']]
    for row in misses + unmatched:
        print(json.dumps(row))
    causes = Counter(m['cause'] for m in misses)
    others = Counter(f"{m['verdict']} on {m['object_kind'] or 'container'}" for m in unmatched)
    expected = sum(scene['expected'] for scene in rows)
    label = f'{args.split} {args.resolution} at {args.scale:g}x noise'
    print(f'{label}: {len(misses)} of {expected} expected pieces missed: '
          + ', '.join(f'{cause} {n}' for cause, n in causes.most_common()))
    print(f'{label}: {len(unmatched)} regions match no piece: '
          + ', '.join(f'{kind} {n}' for kind, n in others.most_common()))
    print(json.dumps({'split': args.split, 'resolution': args.resolution, 'scale': args.scale,
                      'expected': expected, 'missed': len(misses), 'causes': dict(causes),
                      'unmatched': len(unmatched), 'unmatched_by_kind': dict(others)}))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
