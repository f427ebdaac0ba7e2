# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Scoring one perceived scene against its truth.

Region verdicts, recall and precision, the thesis checks, the strict figures (fragments,
must-not regions, uncovered truth points, blocked free floor) and their pooling over scenes.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from placing_common.scene import Scene
from placing_eval.perception.truth_pieces import (_object_hulls, _points_on, _toolbox_side_share,
                                                  _truth_scenes, EvaluationConfig, Grid, mask_iou,
                                                  polygon_mask, region_footprint, surface_pieces,
                                                  truth_obstacle_points, unobservable)
from placing_perception.obstacles import points_inside_boxes
from placing_perception.transform import WorkingVolumeConfig
import shapely
from shapely.geometry import Polygon
from shapely.ops import unary_union

__all__ = ['RegionVerdict', 'SceneScore', 'score_scene', 'FREE_HEIGHT', 'strict_figures', 'BESIDE',
           'pool_figures']


_NO_REGION_KINDS = ('ball', 'toy_car')


@dataclass(frozen=True)
class RegionVerdict:
    """
    One detected region's score.

    region_id, height [m], area (outline) [m^2], points; verdict: 'match', 'fragment' or
    'false'; piece: the matched piece's or the surface's name ('' for false); iou: best IoU
    with a height-compatible piece; on_object: name of the object the region's points lie on
    ('' when none or the container).
    """

    region_id: int
    height: float
    area: float
    points: int
    verdict: str
    piece: str
    iou: float
    on_object: str


@dataclass(frozen=True, eq=False)
class SceneScore:
    """The score of one scene's last frame; see summarise() for the JSON figures."""

    scene: str
    resolution: str
    frames: int
    pieces: tuple
    piece_matches: dict
    regions: tuple
    truth_points: int
    uncovered_points: int
    uncovered_unmeasured: int
    transparent_points: int
    uncovered_transparent: int
    uncovered_by_margin: dict
    checks: dict
    timing_ms_median: float

    @property
    def expected(self) -> tuple:
        """Return the expected pieces."""
        return tuple(p for p in self.pieces if p.expected)

    @property
    def matched(self) -> tuple:
        """Return the expected pieces some region matched."""
        return tuple(p for p in self.expected if p.name in self.piece_matches)

    def height_errors(self) -> list:
        """Return |region - surface| height [m] of every matched expected piece."""
        return [self.piece_matches[p.name][1] for p in self.matched]


def score_scene(truth, scene: Scene, config: EvaluationConfig | None = None,
                volume: WorkingVolumeConfig | None = None, frames: int = 1,
                timing_ms_median: float = math.nan, measured=None,
                prepared: dict | None = None) -> SceneScore:
    """
    Score one processed frame (scene) against its ground truth.

    measured: optional (H, W) bool, pixels valid in some frame of the sequence: uncovered
    truth points on pixels never measured are counted apart (uncovered_unmeasured, -1 without);
    prepared: a dict that keeps the truth's ray-casting scenes, pieces and truth points between
    calls on the same truth (filled on the first call).
    """
    config = config if config is not None else EvaluationConfig()
    volume = volume if volume is not None else WorkingVolumeConfig()
    prepared = prepared if prepared is not None else {}
    if 'scenes' not in prepared:
        prepared['scenes'] = _truth_scenes(truth)
    scenes = prepared['scenes']
    half = np.array(truth.container.inner_size) / 2 + config.margin
    grid = Grid.around(-half, half, config.cell_size)
    if 'pieces' not in prepared:
        prepared['pieces'] = surface_pieces(truth, grid, config, volume, scenes.blocking)
    pieces = prepared['pieces']
    exposed = {s.name: polygon_mask(grid, s.outline, s.holes) for s in truth.surfaces}
    hulls = _object_hulls(truth)
    points = scene.support_points.astype(np.float64)

    def compatible(region, surface) -> bool:
        slack = surface.tolerance if surface.kind == 'soft' else 0.0
        return abs(region.height - surface.height) <= config.height_gate + slack

    verdicts, piece_matches = [], {}
    for region in scene.regions:
        own = points[region.point_indices]
        foot = region_footprint(grid, own, config.footprint_factor)
        best_iou, best_piece = 0.0, None
        for piece in pieces:
            if not compatible(region, piece.surface):
                continue
            iou = mask_iou(foot, piece.mask)
            if iou > best_iou:
                best_iou, best_piece = iou, piece
        verdict, name = 'false', ''
        if best_piece is not None and best_iou >= config.iou_threshold:
            verdict, name = 'match', best_piece.name
            error = abs(region.height - best_piece.surface.height)
            if best_piece.name not in piece_matches or best_iou > piece_matches[
                    best_piece.name][2]:
                piece_matches[best_piece.name] = (region.id, error, best_iou)
        else:
            area = max(np.count_nonzero(foot), 1)
            shares = [(np.count_nonzero(foot & exposed[s.name]) / area, s.name)
                      for s in truth.surfaces if compatible(region, s)]
            if shares and max(shares)[0] >= config.fragment_share:
                verdict, name = 'fragment', max(shares)[1]
        on_object = ''
        for entry in hulls:
            if _points_on(entry, own).mean() >= 0.5:
                on_object = entry[0].name
        verdicts.append(RegionVerdict(region.id, region.height, region.area,
                                      len(region.point_indices), verdict, name,
                                      float(best_iou), on_object))
    checks = _checks(truth, scene, points, hulls, grid, config)
    if 'truth_points' not in prepared:
        prepared['truth_points'] = truth_obstacle_points(truth, volume, scenes)
    truth_points = prepared['truth_points']
    centers, sizes = scene.obstacle_centers, scene.obstacle_sizes
    inside = points_inside_boxes(truth_points.opaque, centers, sizes, config.points_tolerance)
    outside = truth_points.opaque[~inside]
    by_margin = {}
    for margin in (0.001, 0.005, 0.01, 0.02):
        by_margin[f'{margin * 1e3:g}mm'] = int(np.count_nonzero(
            ~points_inside_boxes(outside, centers, sizes, margin))) if len(outside) else 0
    unmeasured = -1
    if measured is not None:
        unmeasured = int(np.count_nonzero(
            ~np.asarray(measured, bool).ravel()[truth_points.opaque_pixel[~inside]]))
    clear_inside = points_inside_boxes(truth_points.clear, centers, sizes,
                                       config.points_tolerance)
    return SceneScore(truth.scene, f'{truth.camera.width}x{truth.camera.height}', frames,
                      pieces, piece_matches, tuple(verdicts), len(truth_points.opaque),
                      int(np.count_nonzero(~inside)), unmeasured, len(truth_points.clear),
                      int(np.count_nonzero(~clear_inside)), by_margin, checks,
                      timing_ms_median)


def _checks(truth, scene: Scene, points: np.ndarray, hulls: list, grid: Grid,
            config: EvaluationConfig) -> dict:
    """Return {check name: {'passed': bool, 'detail': str}} for the scene's special objects."""
    checks = {}
    for entry in hulls:
        obj = entry[0]
        if obj.kind in _NO_REGION_KINDS:
            hits = [r.id for r in scene.regions
                    if _points_on(entry, points[r.point_indices]).mean() >= 0.2]
            checks[f'no_region_on_{obj.name}'] = {
                'passed': not hits, 'detail': f'regions on it: {hits}'}
        if obj.kind == 'toolbox':
            shares = {r.id: _toolbox_side_share(entry, truth, points[r.point_indices])
                      for r in scene.regions}
            bad = [k for k, v in shares.items() if v >= 0.2]
            checks[f'{obj.name}_sides_rejected'] = {
                'passed': not bad,
                'detail': f'regions with >= 20 % of their points on the sides: {bad}'}
    for surface in truth.surfaces:
        if surface.kind != 'film':
            continue
        film = polygon_mask(grid, surface.outline)
        film_cells = max(np.count_nonzero(film), 1)
        largest = 0.0
        for region in scene.regions:
            if abs(region.height - surface.height) > config.height_gate:
                continue
            foot = region_footprint(grid, points[region.point_indices], config.footprint_factor)
            if np.count_nonzero(foot & film) >= 0.5 * max(np.count_nonzero(foot), 1):
                largest = max(largest, np.count_nonzero(foot & film) / film_cells)
        checks[f'{surface.name}_only_small'] = {
            'passed': largest < config.film_small_share,
            'detail': f'largest region covers {largest:.0%} of the film'}
    return checks


FREE_HEIGHT = 0.02  # [m] a cuboid taller than this above the floor blocks the floor under it


def strict_figures(score: SceneScore, scene: Scene, truth, grid_cell: float = 0.002,
                   must_not: tuple = (), config: EvaluationConfig | None = None,
                   prepared: dict | None = None) -> dict:
    """
    Return the strict figures of one scored frame.

    expected, found: expected pieces and those some region matches (IoU >= 0.5, |dh| <= 2 cm);
    regions, strict: regions and those that match a piece of a truth surface (expected or not:
    can lids, soft tops) at IoU >= 0.5 and |dh| <= 2 cm; fragments: per found piece, the regions
    with at least half of their footprint on it at a compatible height; must_not: regions with
    at least 20 % of their points on an object named in must_not (or a ball, a toy car);
    uncovered: opaque truth points outside every cuboid; free_cells, blocked_cells: visible free
    floor cells (the container floor's visible exposed area) and those under a cuboid taller
    than FREE_HEIGHT; unobservable_cells: free_cells that no stereo camera at the truth's pose
    shows free at FREE_HEIGHT (behind an object or in a stereo shadow, truth_pieces.unobservable:
    what any conservative map must block). prepared: score_scene's, whose ray-casting scenes
    are reused.
    """
    config = config if config is not None else EvaluationConfig()
    half = np.array(truth.container.inner_size) / 2 + config.margin
    grid = Grid.around(-half, half, config.cell_size)
    points = scene.support_points.astype(np.float64)
    by_name = {p.name: p for p in score.pieces}
    feet = {r.id: region_footprint(grid, points[r.point_indices], config.footprint_factor)
            for r in scene.regions}
    fragments = []
    for piece in score.matched:
        count = 0
        for region in scene.regions:
            if abs(region.height - piece.surface.height) > config.height_gate:
                continue
            foot = feet[region.id]
            if np.count_nonzero(foot & piece.mask) >= 0.5 * max(np.count_nonzero(foot), 1):
                count += 1
        fragments.append(max(count, 1))
    hulls = {entry[0].name: entry for entry in _object_hulls(truth)}
    bad = [name for name, entry in hulls.items()
           if name in must_not or entry[0].kind in _NO_REGION_KINDS]
    on_bad = sum(1 for r in scene.regions
                 if any(_points_on(hulls[name], points[r.point_indices]).mean() >= 0.2
                        for name in bad))
    floor = np.zeros(grid.shape, bool)
    for piece in score.pieces:
        if piece.surface.owner == 'container':
            floor |= piece.mask
    cells = np.argwhere(floor)
    probe = np.column_stack([grid.x0 + (cells[:, 0] + 0.5) * grid.cell,
                             grid.y0 + (cells[:, 1] + 0.5) * grid.cell,
                             np.full(len(cells), FREE_HEIGHT + 1e-4)])
    under = points_inside_boxes(probe, scene.obstacle_centers, scene.obstacle_sizes, 0.0)
    blocked = int(np.count_nonzero(under))
    scenes = (prepared or {}).get('scenes') or _truth_scenes(truth)
    hidden = int(np.count_nonzero(unobservable(truth, probe, scenes)))
    beside_object, beside_wall = _beside(probe[:, :2], hulls.values(), truth.container)
    verdicts = [r.verdict for r in score.regions]
    del by_name
    return {'expected': len(score.expected), 'found': len(score.matched),
            'regions': len(verdicts), 'strict': verdicts.count('match'),
            'fragments': fragments, 'must_not': on_bad, 'uncovered': score.uncovered_points,
            'truth_points': score.truth_points, 'free_cells': len(cells),
            'blocked_cells': blocked, 'unobservable_cells': hidden,
            'blocked_beside_objects': int(np.count_nonzero(under & beside_object)),
            'blocked_beside_walls': int(np.count_nonzero(under & beside_wall & ~beside_object))}


BESIDE = 0.03  # [m] free floor this near an object's outline or a wall is beside it


def _beside(xy: np.ndarray, hulls, container) -> tuple[np.ndarray, np.ndarray]:
    """
    Return which floor points lie beside an object and which beside a wall, (N,) bool each.

    xy: (N, 2) world points [m]; beside an object: within BESIDE of its outline (its convex
    hull seen from above); beside a wall: within BESIDE of the container's inner faces.
    """
    outlines = [Polygon(entry[1]) for entry in hulls]
    points = shapely.points(xy)
    near_object = np.zeros(len(xy), bool)
    if outlines:
        near_object = shapely.distance(unary_union(outlines), points) <= BESIDE
    half = np.asarray(container.inner_size, np.float64)[:2] / 2
    near_wall = np.min(half - np.abs(xy), axis=1) <= BESIDE
    return near_object, near_wall


def pool_figures(items) -> dict:
    """Return recall, strict precision, fragments median, must-not, uncovered, free blocked."""
    expected = sum(i['expected'] for i in items)
    regions = sum(i['regions'] for i in items)
    fragments = [f for i in items for f in i['fragments']]
    free = sum(i['free_cells'] for i in items)

    def free_share(key: str):
        return sum(i[key] for i in items) / free if free else None

    return {
        'scenes': len(items),
        'recall': sum(i['found'] for i in items) / expected if expected else None,
        'precision_strict': sum(i['strict'] for i in items) / regions if regions else None,
        'fragments_median': float(np.median(fragments)) if fragments else None,
        'fragments_max': int(max(fragments)) if fragments else None,
        'must_not': sum(i['must_not'] for i in items),
        'uncovered_points': sum(i['uncovered'] for i in items),
        'truth_points': sum(i['truth_points'] for i in items),
        'free_blocked': free_share('blocked_cells'),
        'free_blocked_beside_objects': free_share('blocked_beside_objects'),
        'free_blocked_beside_walls': free_share('blocked_beside_walls'),
        'free_unobservable': free_share('unobservable_cells'),
        'expected_pieces': expected, 'regions': regions}
