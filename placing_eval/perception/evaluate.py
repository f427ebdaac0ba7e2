# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Score the perception pipeline against the ground truth of the synthetic bags.

    python -m placing_eval.perception.evaluate [--bags bags] [--scenes toolbox ...]
        [--set hope.dz_max=0.008 ...] [--realdata]

Per scene every frame of the bag goes through one PerceptionPipeline (the temporal filter warms
up over the sequence) and the last frame's scene is scored:

- Surfaces in the horizontal plane, rasterised on a cell_size grid (2 mm): a ground-truth
  surface's visible exposed area is its outline minus its holes, limited to the cells the truth
  camera sees (noise-free ray cast of the truth meshes, inside the image and the depth range;
  films, which pass most rays, do not hide what is under them; bottles do). Its connected
  pieces after an opening of piece_opening (1 cm, drops slivers that no grid normal survives)
  are scored separately: an object on a surface can split it.
- A region's footprint is the set of cells within 0.75 of its point spacing (median
  nearest-neighbour distance) of one of its points: a lattice of points fills it without gaps.
  Its convex outline is not used: it would cover the holes of a non-convex surface.
- A region matches a piece when their IoU >= iou_threshold (0.5) and their heights differ by
  at most height_gate (+ the surface's tolerance for soft surfaces).
- Expected pieces (the recall's denominator): solid surfaces whose piece holds a disk of
  min_piece_width (8 cm, the short side of the smallest object of chapter 4, the 8 x 19 cm box)
  and has at least min_piece_area (8 x 19 cm). Film (seen through), soft (the bag, may or may not
  be found) and smaller solid pieces (can lids, bottle caps) are not expected, but a region on
  them is correct.
- recall = matched expected pieces / expected pieces. precision = correct regions / regions,
  where a region is correct when it matches a piece of any surface or (a fragment) at least
  fragment_share of its footprint lies on the exposed area of one height-compatible surface;
  precision_strict counts IoU matches only. Height error: |region height - surface height| of
  the matched expected pieces.
- Obstacles: ground-truth points are the noise-free first hits of the truth camera's rays on the
  objects (not on the known container) inside the working volume, opaque parts; a point is
  uncovered when no obstacle box holds it. "Zero tolerance" is 1 um (points_tolerance): float32
  rounding of a point lying exactly on a box face. First hits on transparent parts (films,
  bottles) are counted apart: the sensor mostly sees through them.
- Checks: no region on a ball or a toy car; no region on a toolbox's sloped sides; every region
  on a film covers less than film_small_share of the film.

The last printed line is one JSON object (recall, precision, height_error_mm_median,
uncovered_points, scenes, ...). --realdata runs the pipeline on the two real captures instead
(placing_eval.perception.realdata) and prints their regions.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, fields, is_dataclass, replace
import json
import math
import pathlib
import sys
import time

from matplotlib.path import Path as PolygonPath
from msg_adapters.bags import organized_clouds
import numpy as np
import open3d
from placing_common.cell import Cell, Container
from placing_common.resources import data_root
from placing_common.scene import Scene
from placing_eval.perception.realdata import level_pose, load_pcl_table, load_tum_desk
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.ground_truth import load
from placing_eval.sim.materials import MATERIALS
from placing_eval.sim.noise import calibrated_config
from placing_eval.sim.random_scenes import random_scene, scene_cell
from placing_eval.sim.render import D435Simulator, SceneRenderer
from placing_eval.sim.truth_builder import compute_ground_truth
from placing_perception.errors import ConfigError
from placing_perception.obstacles import points_inside_boxes
from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline
from placing_perception.transform import WorkingVolumeConfig
from placing_perception.validation import check_number
from scipy import ndimage
from scipy.spatial import cKDTree, ConvexHull
import shapely
from shapely.geometry import Polygon
from shapely.ops import unary_union

__all__ = ['EvaluationConfig', 'Grid', 'SurfacePiece', 'RegionVerdict', 'SceneScore',
           'TruthPoints', 'polygon_mask', 'footprint_mask', 'mask_iou', 'polygon_iou',
           'bag_clouds', 'surface_pieces', 'region_footprint', 'truth_obstacle_points',
           'score_scene', 'evaluate_bag', 'summarise', 'evaluate_realdata', 'apply_overrides',
           'truth_cell', 'main', 'REPO_ROOT', 'SCENES', 'EXPECTED_TEXT', 'strict_figures',
           'pool_figures', 'evaluate_random', 'plane_coverage', 'piece_coverage',
           'realdata_coverage', 'thesis_strict', 'JSON_KEYS', 'FREE_HEIGHT']

REPO_ROOT = data_root()
SCENES = ('toolbox', 'cans', 'pet_food', 'water_bottles', 'boxes', 'semi_filled', 'clutter')
_NO_REGION_KINDS = ('ball', 'toy_car')


@dataclass(frozen=True)
class EvaluationConfig:
    """
    Scoring settings.

    cell_size: raster cell edge [m]; iou_threshold [1]; height_gate: largest height difference
    of a region and a surface it may match [m]; piece_opening: opening radius that splits a
    surface into pieces [m]; min_piece_width, min_piece_area: an expected piece holds a disk of
    this diameter [m] and has this area [m^2]; footprint_factor: footprint radius / point
    spacing [1]; fragment_share: share of a region's footprint on one surface for it to count
    as a fragment of it [1]; film_small_share: largest share of a film a region may cover [1];
    points_tolerance: box tolerance of the obstacle check [m]; visibility_slack: a ray to a
    surface cell may stop this short of it [m]; margin: grid margin around the container [m].
    """

    cell_size: float = 0.002
    iou_threshold: float = 0.5
    height_gate: float = 0.02
    piece_opening: float = 0.01
    min_piece_width: float = 0.08
    min_piece_area: float = 0.08 * 0.19
    footprint_factor: float = 0.75
    fragment_share: float = 0.8
    film_small_share: float = 0.25
    points_tolerance: float = 1e-6
    visibility_slack: float = 0.003
    margin: float = 0.02

    def __post_init__(self) -> None:
        for item in fields(self):
            value = check_number(item.name, getattr(self, item.name), 0.0, 10.0)
            object.__setattr__(self, item.name, value)
        if not 0.0001 <= self.cell_size <= 0.05:
            raise ConfigError(f'cell_size must be in [0.0001, 0.05] m, got {self.cell_size}')
        for name in ('iou_threshold', 'fragment_share', 'film_small_share'):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise ConfigError(f'{name} must be in (0, 1], got {getattr(self, name)}')


@dataclass(frozen=True)
class Grid:
    """A world xy raster: origin (x0, y0) of cell (0, 0)'s corner [m], cell edge [m], (NX, NY)."""

    x0: float
    y0: float
    cell: float
    shape: tuple

    @classmethod
    def around(cls, low, high, cell: float) -> Grid:
        """Return the grid that covers the box low..high (two (2,) corners [m])."""
        low = np.floor(np.asarray(low, float) / cell) * cell
        count = np.ceil((np.asarray(high, float) - low) / cell).astype(int) + 1
        return cls(float(low[0]), float(low[1]), float(cell), (int(count[0]), int(count[1])))

    def centers(self, rows: slice = slice(None), cols: slice = slice(None)) -> np.ndarray:
        """Return (n, m, 2) cell centres [m] of the sub-grid rows x cols."""
        i = np.arange(self.shape[0])[rows]
        j = np.arange(self.shape[1])[cols]
        out = np.empty((len(i), len(j), 2))
        out[..., 0] = self.x0 + (i[:, None] + 0.5) * self.cell
        out[..., 1] = self.y0 + (j[None, :] + 0.5) * self.cell
        return out

    def window(self, low, high) -> tuple[slice, slice]:
        """Return the (rows, cols) slices of the cells that touch the box low..high [m]."""
        i0 = max(int(math.floor((low[0] - self.x0) / self.cell)), 0)
        j0 = max(int(math.floor((low[1] - self.y0) / self.cell)), 0)
        i1 = min(int(math.ceil((high[0] - self.x0) / self.cell)) + 1, self.shape[0])
        j1 = min(int(math.ceil((high[1] - self.y0) / self.cell)) + 1, self.shape[1])
        return slice(i0, max(i1, i0)), slice(j0, max(j1, j0))

    @property
    def cell_area(self) -> float:
        """Return one cell's area [m^2]."""
        return self.cell * self.cell


def polygon_mask(grid: Grid, polygon, holes=()) -> np.ndarray:
    """
    Return the (NX, NY) bool cells whose centres lie inside polygon and outside every hole.

    polygon, holes: (K, 2) simple polygons, any orientation, world xy [m].
    """
    out = np.zeros(grid.shape, bool)
    polygon = np.asarray(polygon, float).reshape(-1, 2)
    if len(polygon) < 3:
        return out
    rows, cols = grid.window(polygon.min(axis=0), polygon.max(axis=0))
    centers = grid.centers(rows, cols)
    if centers.size == 0:
        return out
    flat = centers.reshape(-1, 2)
    inside = PolygonPath(polygon).contains_points(flat)
    for hole in holes:
        hole = np.asarray(hole, float).reshape(-1, 2)
        if len(hole) >= 3:
            inside &= ~PolygonPath(hole).contains_points(flat)
    out[rows, cols] = inside.reshape(centers.shape[:2])
    return out


def footprint_mask(grid: Grid, xy, radius: float) -> np.ndarray:
    """Return the (NX, NY) bool cells whose centres lie within radius [m] of an (N, 2) point."""
    out = np.zeros(grid.shape, bool)
    xy = np.asarray(xy, float).reshape(-1, 2)
    if len(xy) == 0:
        return out
    rows, cols = grid.window(xy.min(axis=0) - radius, xy.max(axis=0) + radius)
    centers = grid.centers(rows, cols)
    if centers.size == 0:
        return out
    distance, _ = cKDTree(xy).query(centers.reshape(-1, 2), distance_upper_bound=radius)
    out[rows, cols] = np.isfinite(distance).reshape(centers.shape[:2])
    return out


def mask_iou(a: np.ndarray, b: np.ndarray) -> float:
    """Return |a & b| / |a | b| of two bool masks (0 when both are empty)."""
    union = np.count_nonzero(a | b)
    return np.count_nonzero(a & b) / union if union else 0.0


def polygon_iou(a, b, cell: float = 0.002, holes_a=(), holes_b=()) -> float:
    """Return the IoU of two (K, 2) polygons [m] (with holes) rasterised on a cell grid."""
    both = np.vstack([np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)])
    grid = Grid.around(both.min(axis=0) - cell, both.max(axis=0) + cell, cell)
    return mask_iou(polygon_mask(grid, a, holes_a), polygon_mask(grid, b, holes_b))


def bag_clouds(path: str | pathlib.Path, limit: int | None = None):
    """Yield the organized clouds (msg_adapters OrganizedCloud) of a bag, at most limit."""
    yield from organized_clouds(path, limit)


@dataclass(frozen=True, eq=False)
class SurfacePiece:
    """
    A connected piece of a surface's visible exposed area.

    surface: the placing_eval.sim SupportSurface; index: piece number within it; mask: (NX, NY)
    bool cells; area [m^2]; width: diameter of the largest disk inside [m]; expected: counts for
    the recall; name: '<surface>#<index>'.
    """

    surface: object
    index: int
    mask: np.ndarray
    area: float
    width: float
    expected: bool

    @property
    def name(self) -> str:
        """Return '<surface name>#<index>'."""
        return f'{self.surface.name}#{self.index}'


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


@dataclass(frozen=True, eq=False)
class _TruthScenes:
    """
    Open3D raycasting scenes of the truth meshes (world frame).

    full: every part; opaque: parts of non-transparent materials; blocking: opaque parts and
    transparent ones that pass less than half of the rays (the bottles, not the films);
    full_object, opaque_object: object index per geometry id, plus -1 for 'no hit' at the end;
    full_clear: per full geometry id, the part is transparent (False for 'no hit').
    """

    full: object
    opaque: object
    blocking: object
    full_object: np.ndarray
    opaque_object: np.ndarray
    full_clear: np.ndarray


def _truth_scenes(truth) -> _TruthScenes:

    full, opaque, blocking = (open3d.t.geometry.RaycastingScene() for _ in range(3))
    full_object, opaque_object, clear = [], [], []
    for index, obj in enumerate(truth.objects):
        for part in obj.parts:
            material = MATERIALS[part.material]
            vertices = open3d.core.Tensor(obj.world_vertices(part).astype(np.float32))
            triangles = open3d.core.Tensor(part.triangles.astype(np.uint32))
            full.add_triangles(vertices, triangles)
            full_object.append(index)
            clear.append(material.transparent)
            if not material.transparent:
                opaque.add_triangles(vertices, triangles)
                opaque_object.append(index)
            if not material.transparent or material.passes < 0.5:
                blocking.add_triangles(vertices, triangles)
    return _TruthScenes(full, opaque, blocking, np.array(full_object + [-1]),
                        np.array(opaque_object + [-1]), np.array(clear + [False]))


def _cast(scene, origin: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cast (N, 3) rays from origin; return (N,) t [directions' lengths] and geometry ids."""
    rays = np.hstack([np.broadcast_to(origin, directions.shape), directions]).astype(np.float32)
    result = scene.cast_rays(open3d.core.Tensor(rays))
    return (result['t_hit'].numpy().astype(np.float64),
            result['geometry_ids'].numpy().astype(np.int64))


def _visible(truth, blocking, grid: Grid, mask: np.ndarray, height: float,
             volume: WorkingVolumeConfig, slack: float) -> np.ndarray:
    """Return mask & the cells at height that the truth camera sees (see the module doc)."""
    out = np.zeros_like(mask)
    cells = np.argwhere(mask)
    if len(cells) == 0:
        return out
    xy = np.column_stack([grid.x0 + (cells[:, 0] + 0.5) * grid.cell,
                          grid.y0 + (cells[:, 1] + 0.5) * grid.cell])
    points = np.column_stack([xy, np.full(len(xy), height)])
    matrix = truth.camera_pose.matrix()
    origin = matrix[:3, 3]
    optical = (points - origin) @ matrix[:3, :3]
    pixels, depth = truth.camera.project(optical)
    seen = (depth >= volume.min_depth) & (depth <= volume.max_depth)
    seen &= (pixels[:, 0] >= -0.5) & (pixels[:, 0] <= truth.camera.width - 0.5)
    seen &= (pixels[:, 1] >= -0.5) & (pixels[:, 1] <= truth.camera.height - 0.5)
    toward = points - origin
    t_hit, _ = _cast(blocking, origin, toward)
    seen &= t_hit >= 1.0 - slack / np.linalg.norm(toward, axis=1)
    out[cells[seen, 0], cells[seen, 1]] = True
    return out


def _disk(radius_cells: int) -> np.ndarray:
    span = np.arange(-radius_cells, radius_cells + 1)
    return span[:, None] ** 2 + span[None, :] ** 2 <= radius_cells ** 2


def surface_pieces(truth, grid: Grid, config: EvaluationConfig,
                   volume: WorkingVolumeConfig | None = None, blocking=None) -> tuple:
    """
    Return every surface's SurfacePieces (see the module docstring) on grid.

    blocking: the raycasting scene of what hides a surface (default: the truth's opaque parts
    and the transparent parts that pass less than half of the rays).
    """
    volume = volume if volume is not None else WorkingVolumeConfig()
    if blocking is None:
        blocking = _truth_scenes(truth).blocking
    opening = _disk(max(int(round(config.piece_opening / grid.cell)), 1))
    pieces = []
    for surface in truth.surfaces:
        exposed = polygon_mask(grid, surface.outline, surface.holes)
        visible = _visible(truth, blocking, grid, exposed, surface.height, volume,
                           config.visibility_slack)
        core = ndimage.binary_opening(visible, structure=opening)
        labels, count = ndimage.label(core, structure=np.ones((3, 3), bool))
        if count == 0:
            continue
        inside = ndimage.distance_transform_edt(core) * grid.cell
        areas = np.bincount(labels.ravel(), minlength=count + 1) * grid.cell_area
        widths = 2.0 * np.asarray(ndimage.maximum(inside, labels, np.arange(1, count + 1)))
        for index in range(1, count + 1):
            expected = (surface.kind == 'solid' and widths[index - 1] >= config.min_piece_width
                        and areas[index] >= config.min_piece_area)
            pieces.append(SurfacePiece(surface, index - 1, labels == index,
                                       float(areas[index]), float(widths[index - 1]),
                                       bool(expected)))
    return tuple(pieces)


def region_footprint(grid: Grid, points: np.ndarray, factor: float = 0.75) -> np.ndarray:
    """
    Return a region's footprint: cells within factor x its point spacing of a point.

    points: (M, 3) or (M, 2) world points [m]; the spacing is the median distance of a point
    to its nearest neighbour in xy.
    """
    xy = np.asarray(points, float)[:, :2]
    if len(xy) < 2:
        return footprint_mask(grid, xy, grid.cell)
    distance, _ = cKDTree(xy).query(xy, k=2)
    spacing = float(np.median(distance[:, 1]))
    return footprint_mask(grid, xy, max(factor * spacing, grid.cell))


@dataclass(frozen=True, eq=False)
class TruthPoints:
    """
    Noise-free points the truth camera sees on the objects (world frame [m]).

    opaque: (P, 3) first hits on opaque parts (rays pass transparent ones); opaque_pixel: (P,)
    their flat pixel index v * W + u; clear, clear_pixel: the first hits that are on a
    transparent part (films, bottles).
    """

    opaque: np.ndarray
    opaque_pixel: np.ndarray
    clear: np.ndarray
    clear_pixel: np.ndarray


def truth_obstacle_points(truth, volume: WorkingVolumeConfig | None = None,
                          scenes=None) -> TruthPoints:
    """
    Return the TruthPoints of a recording inside the working volume, one ray per pixel.

    Hits on the container (known to the pipeline) are left out. scenes: _truth_scenes(truth).
    """
    volume = volume if volume is not None else WorkingVolumeConfig()
    scenes = scenes if scenes is not None else _truth_scenes(truth)
    container = np.array([obj.kind == 'container' for obj in truth.objects] + [True])
    matrix = truth.camera_pose.matrix()
    origin = matrix[:3, 3]
    directions = truth.camera.rays().reshape(-1, 3) @ matrix[:3, :3].T  # optical z = 1
    half = np.array(truth.container.inner_size) / 2 + volume.margin
    out = []
    for scene, objects, clear_only in ((scenes.opaque, scenes.opaque_object, False),
                                       (scenes.full, scenes.full_object, True)):
        t_hit, gid = _cast(scene, origin, directions)
        hit = np.isfinite(t_hit) & (t_hit >= volume.min_depth) & (t_hit <= volume.max_depth)
        gid = np.where(hit, np.minimum(gid, len(objects) - 1), len(objects) - 1)
        pixel = np.flatnonzero(hit)
        points = origin + t_hit[pixel, None] * directions[pixel]
        keep = np.all(np.abs(points[:, :2]) <= half, axis=1)
        keep &= points[:, 2] >= -volume.floor_tolerance
        keep &= ~container[objects[gid[pixel]]]
        if clear_only:
            keep &= scenes.full_clear[gid[pixel]]
        out += [points[keep], pixel[keep]]
    return TruthPoints(*out)


def _object_hulls(truth) -> list:
    hulls = []
    for obj in truth.objects:
        if obj.kind == 'container':
            continue
        vertices = obj.all_world_vertices()
        hull = ConvexHull(vertices[:, :2])
        hulls.append((obj, vertices[hull.vertices, :2], float(vertices[:, 2].min()),
                      float(vertices[:, 2].max())))
    return hulls


def _points_on(hull_entry, points: np.ndarray, low_margin: float = 0.005) -> np.ndarray:
    _, outline, z_min, z_max = hull_entry
    inside = PolygonPath(outline).contains_points(points[:, :2])
    return inside & (points[:, 2] > z_min + low_margin) & (points[:, 2] <= z_max + 0.01)


def _toolbox_side_share(hull_entry, truth, points: np.ndarray) -> float:
    """Share of the points that lie on a toolbox's sloped sides (not over its top face)."""
    obj, _, z_min, z_max = hull_entry
    on = _points_on(hull_entry, points)
    tops = [s for s in truth.surfaces if s.owner == obj.name]
    over_top = np.zeros(len(points), bool)
    for surface in tops:
        over_top |= PolygonPath(surface.outline).contains_points(points[:, :2])
    side = on & ~over_top & (points[:, 2] > z_min + 0.01) & (points[:, 2] < z_max - 0.01)
    return float(side.mean()) if len(points) else 0.0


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


def apply_overrides(config, settings) -> object:
    """
    Return a copy of a (nested) frozen config with 'a.b=value' settings applied.

    Values are parsed as JSON where possible (numbers, true / false), True / False as flags,
    else kept as text (a flag or a number given as other text is refused by the config).
    """
    for setting in settings or ():
        path, sep, text = str(setting).partition('=')
        if not sep:
            raise ConfigError(f'a setting is name=value, got {setting!r}')
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = {'True': True, 'False': False}.get(text.strip(), text)
        config = _replace_path(config, path.strip().split('.'), value, setting)
    return config


def _replace_path(config, names: list, value, setting: str):
    if not is_dataclass(config) or names[0] not in {f.name for f in fields(config)}:
        raise ConfigError(f'unknown setting {setting!r}')
    if len(names) == 1:
        return replace(config, **{names[0]: value})
    inner = _replace_path(getattr(config, names[0]), names[1:], value, setting)
    return replace(config, **{names[0]: inner})


def truth_cell(truth) -> Cell:
    """Return the Cell of a recording's ground truth."""
    return Cell(world_frame=truth.world_frame, container=truth.container,
                camera_frame=truth.camera_frame, camera_pose=truth.camera_pose)


def evaluate_bag(bag: str | pathlib.Path, config: PerceptionConfig | None = None,
                 evaluation: EvaluationConfig | None = None,
                 frames: int | None = None) -> tuple[SceneScore, object]:
    """Run a bag's frames through a fresh pipeline; score the last; return (score, result)."""
    config = config if config is not None else PerceptionConfig()
    truth = load(bag)
    pipeline = PerceptionPipeline(config, truth_cell(truth))
    result, totals, count, measured = None, [], 0, None
    for cloud in bag_clouds(bag, frames):
        result = pipeline.process(cloud.xyz, cloud.valid, cloud.stamp_ns, cloud.frame_id)
        totals.append(result.timings_ms['total'])
        measured = cloud.valid.copy() if measured is None else measured | cloud.valid
        count += 1
    if result is None:
        raise ConfigError(f'{bag}: no PointCloud2 message')
    score = score_scene(truth, result.scene, evaluation, config.volume, count,
                        float(np.median(totals)), measured)
    return score, result


def _scene_figures(score: SceneScore) -> dict:
    verdicts = [r.verdict for r in score.regions]
    errors = score.height_errors()
    return {
        'resolution': score.resolution, 'frames': score.frames,
        'expected': len(score.expected), 'matched': len(score.matched),
        'recall': len(score.matched) / len(score.expected) if score.expected else None,
        'regions': len(verdicts), 'match': verdicts.count('match'),
        'fragment': verdicts.count('fragment'), 'false': verdicts.count('false'),
        'precision': ((len(verdicts) - verdicts.count('false')) / len(verdicts)
                      if verdicts else None),
        'height_error_mm_median': float(np.median(errors) * 1e3) if errors else None,
        'height_error_mm_max': float(np.max(errors) * 1e3) if errors else None,
        'truth_points': score.truth_points, 'uncovered_points': score.uncovered_points,
        'uncovered_never_measured': score.uncovered_unmeasured,
        'uncovered_beyond': score.uncovered_by_margin,
        'transparent_points': score.transparent_points,
        'uncovered_transparent_points': score.uncovered_transparent,
        'missed': [p.name for p in score.expected if p.name not in score.piece_matches],
        'false_regions': [f'{r.region_id}@{r.height:.3f}m/{r.on_object or "-"}'
                          for r in score.regions if r.verdict == 'false'],
        'checks': {k: v['passed'] for k, v in score.checks.items()},
        'pipeline_ms_median': score.timing_ms_median,
    }


def summarise(scores) -> dict:
    """Return the overall figures of a list of SceneScores (the JSON line's content)."""
    expected = sum(len(s.expected) for s in scores)
    matched = sum(len(s.matched) for s in scores)
    regions = [r for s in scores for r in s.regions]
    correct = sum(r.verdict != 'false' for r in regions)
    strict = sum(r.verdict == 'match' for r in regions)
    errors = [e for s in scores for e in s.height_errors()]
    checks = {f'{s.scene}/{k}': v['passed'] for s in scores for k, v in s.checks.items()}
    return {
        'recall': matched / expected if expected else None,
        'precision': correct / len(regions) if regions else None,
        'precision_strict': strict / len(regions) if regions else None,
        'height_error_mm_median': float(np.median(errors) * 1e3) if errors else None,
        'height_error_mm_max': float(np.max(errors) * 1e3) if errors else None,
        'uncovered_points': sum(s.uncovered_points for s in scores),
        'uncovered_never_measured': sum(s.uncovered_unmeasured for s in scores),
        'truth_points': sum(s.truth_points for s in scores),
        'uncovered_transparent_points': sum(s.uncovered_transparent for s in scores),
        'transparent_points': sum(s.transparent_points for s in scores),
        'expected_pieces': expected, 'matched_pieces': matched, 'regions': len(regions),
        'checks_passed': all(checks.values()), 'checks': checks,
        'scenes': {s.scene: _scene_figures(s) for s in scores},
    }


EXPECTED_TEXT = (
    "expected = connected pieces (after a 1 cm opening) of a solid surface's visible exposed "
    'area (outline minus holes, seen by the noise-free truth camera) that hold an 8 cm disk and '
    'are >= 8 x 19 cm in area; film, soft and smaller pieces (lids, caps) are not expected but '
    'regions on them are correct; match = IoU >= 0.5 of the region footprint and the piece with '
    "|dh| <= 2 cm; fragment = >= 80 % of a region on one surface's exposed area")


def _print_scene(score: SceneScore) -> None:
    figures = _scene_figures(score)
    print(f'\n== {score.scene} ({score.resolution}, {score.frames} frames, pipeline median '
          f'{score.timing_ms_median:.2f} ms)')
    print(f'  {"piece":<28} {"kind":<6} {"area m2":>8} {"width m":>8} {"exp":>4} '
          f'{"match":>6} {"dh mm":>6}')
    for piece in score.pieces:
        if piece.area < 0.0005 and piece.name not in score.piece_matches:
            continue
        match = score.piece_matches.get(piece.name)
        print(f'  {piece.name:<28} {piece.surface.kind:<6} {piece.area:>8.4f} '
              f'{piece.width:>8.3f} {"yes" if piece.expected else "-":>4} '
              f'{("r" + str(match[0])) if match else "-":>6} '
              f'{(f"{match[1] * 1e3:.1f}") if match else "-":>6}')
    small = sum(1 for p in score.pieces if p.area < 0.0005 and p.name not in score.piece_matches)
    if small:
        print(f'  ({small} pieces under 5 cm^2 not listed)')
    print(f'  {"region":<7} {"height":>7} {"area":>7} {"points":>6} {"verdict":<9} {"IoU":>5} '
          f'{"surface / object":<30}')
    for r in score.regions:
        print(f'  {r.region_id:<7} {r.height:>7.3f} {r.area:>7.4f} {r.points:>6} {r.verdict:<9} '
              f'{r.iou:>5.2f} {r.piece or r.on_object:<30}')
    print(f'  recall {figures["matched"]}/{figures["expected"]}, precision '
          f'{figures["regions"] - figures["false"]}/{figures["regions"]}, uncovered '
          f'{score.uncovered_points}/{score.truth_points} opaque truth points '
          f'({score.uncovered_unmeasured} on pixels never measured; beyond 1/5/10/20 mm: '
          f'{list(score.uncovered_by_margin.values())}), transparent '
          f'{score.uncovered_transparent}/{score.transparent_points}')
    for name, check in score.checks.items():
        print(f'  check {name}: {"ok" if check["passed"] else "FAILED"} ({check["detail"]})')


def _print_table(summary: dict) -> None:
    print(f'\n{"scene":<14} {"res":>8} {"recall":>7} {"prec":>6} {"regions":>7} {"frag":>4} '
          f'{"false":>5} {"dh med":>6} {"dh max":>6} {"uncov":>9} {"transp":>11} {"ms":>6}')
    for name, s in summary['scenes'].items():
        def fmt(value, spec):
            return format(value, spec) if value is not None else '-'
        print(f'{name:<14} {s["resolution"]:>8} {fmt(s["recall"], ".2f"):>7} '
              f'{fmt(s["precision"], ".2f"):>6} {s["regions"]:>7} {s["fragment"]:>4} '
              f'{s["false"]:>5} {fmt(s["height_error_mm_median"], ".1f"):>6} '
              f'{fmt(s["height_error_mm_max"], ".1f"):>6} '
              f'{s["uncovered_points"]:>4}/{s["truth_points"]:<5} '
              f'{s["uncovered_transparent_points"]:>5}/{s["transparent_points"]:<5} '
              f'{s["pipeline_ms_median"]:>6.2f}')


def _real_config(config: PerceptionConfig, max_depth: float) -> PerceptionConfig:
    return replace(config,
                   volume=replace(config.volume, max_depth=max_depth, floor_tolerance=1.0),
                   obstacles=replace(config.obstacles, include_container=False))


def _real_regions(result) -> list:
    return [{'id': r.id, 'height': round(r.height, 4), 'area': round(r.area, 4),
             'points': len(r.point_indices), 'tilt': round(r.tilt, 4),
             'curvature': round(r.curvature, 4)}
            for r in sorted(result.scene.regions, key=lambda r: -len(r.point_indices))]


def evaluate_realdata(config: PerceptionConfig | None = None, root=None,
                      rng: np.random.Generator | None = None) -> dict:
    """
    Run the pipeline on the TUM desk frame and the PCL table cloud; return their regions.

    The cell's container is 20 m wide (nothing is cropped in x, y), depth up to the sensor's
    range, points kept down to 1 m below z = 0, no container boxes. TUM: the camera pose of
    the TUM ground truth, with config and again with dz_max >= 20 mm (HoPE's launch file; the
    Kinect's depth steps); the largest region above 0.3 m is reported as the desk, the largest
    below as the floor. PCL: realdata.level_pose (dominant plane = z = 0, normal = up).
    """
    config = config if config is not None else PerceptionConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    big = Container(inner_size=(20.0, 20.0))
    out = {}
    tum = load_tum_desk(root)
    cell = Cell(container=big, camera_pose=tum.world_T_optical)
    # the Kinect's depth steps at 2-3 m (disparity quantisation, ~2 cm) split the floor at
    # the default dz_max; HoPE's own launch file grows regions with 20 mm
    kinect = replace(config, hope=replace(config.hope, dz_max=max(config.hope.dz_max, 0.02)))
    for key, chosen in (('tum_fr1_desk', config), ('tum_fr1_desk_dz_max_20mm', kinect)):
        result = PerceptionPipeline(_real_config(chosen, 3.5), cell).process(tum.xyz, tum.valid)
        regions = _real_regions(result)
        desk = [r for r in regions if r['height'] > 0.3]
        floor = [r for r in regions if r['height'] <= 0.3]
        out[key] = {
            'dz_max': chosen.hope.dz_max, 'valid_fraction': tum.valid_fraction,
            'camera_height_m': float(tum.world_T_optical.position[2]),
            'points_in_volume': result.points_in_volume, 'ms': result.timings_ms['total'],
            'rejected': [(c.reason, c.points) for c in result.candidates if not c.accepted],
            'desk_height_m': desk[0]['height'] if desk else None,
            'floor_height_m': floor[0]['height'] if floor else None, 'regions': regions}
    pcl = load_pcl_table(root)
    pose, normal, share = level_pose(pcl.xyz, pcl.valid, rng)
    pcl_config = _real_config(config, 3.0)
    result = PerceptionPipeline(pcl_config, Cell(container=big, camera_pose=pose)).process(
        pcl.xyz, pcl.valid)
    out['pcl_table_scene_mug_stereo'] = {
        'valid_fraction': pcl.valid_fraction, 'up_in_camera_frame': normal.round(4).tolist(),
        'plane_inlier_share': share, 'camera_height_above_table_m': float(pose.position[2]),
        'points_in_volume': result.points_in_volume, 'ms': result.timings_ms['total'],
        'rejected': [(c.reason, c.points) for c in result.candidates if not c.accepted],
        'regions': _real_regions(result)}
    return out


def _print_realdata(data: dict) -> None:
    for key in ('tum_fr1_desk', 'tum_fr1_desk_dz_max_20mm', 'pcl_table_scene_mug_stereo'):
        item = data[key]
        if key.startswith('tum'):
            print(f'TUM fr1 desk, dz_max {item["dz_max"] * 1e3:g} mm: '
                  f'{item["valid_fraction"]:.1%} valid, {item["points_in_volume"]} points after '
                  f'decimation, {item["ms"]:.1f} ms; the pose puts the camera '
                  f'{item["camera_height_m"]:.3f} m above world z = 0; largest region above '
                  f'0.3 m (desk) at {item["desk_height_m"]} m, below (floor) at '
                  f'{item["floor_height_m"]} m')
        else:
            print(f'PCL table: {item["valid_fraction"]:.1%} valid, up = '
                  f'{item["up_in_camera_frame"]} (optical frame; '
                  f'{item["plane_inlier_share"]:.0%} RANSAC inliers), camera '
                  f'{item["camera_height_above_table_m"]:.3f} m above the table, '
                  f'{item["ms"]:.1f} ms')
        for region in item['regions']:
            print(f'  region {region["id"]}: height {region["height"]:.3f} m, area '
                  f'{region["area"]:.3f} m^2, {region["points"]} points, tilt '
                  f'{region["tilt"]:.3f} rad, curvature {region["curvature"]:.4f}')
        print(f'  rejected candidates (reason, points): {item["rejected"]}')


JSON_KEYS = ('test_recall', 'test_precision_strict', 'test_fragments_median', 'test_must_not',
             'test_uncovered_points', 'test_free_blocked', 'test2x_recall',
             'test2x_precision_strict', 'thesis_recall', 'thesis_precision_strict',
             'pcl_table_coverage', 'tum_desk_coverage')
RANDOM_RUNS = ((848, 480, (1.0, 2.0)), (1280, 720, (1.0,)))


def thesis_strict(scores, truths) -> dict:
    """Return pool_figures of the thesis scenes' last frames (scores, their scenes, truths)."""
    return pool_figures([strict_figures(score, scene, truth)
                         for score, (scene, truth) in zip(scores, truths)])


def _fmt(value, spec: str) -> str:
    return format(value, spec) if value is not None else '-'


def _print_side_by_side(rows: dict, real: dict) -> None:
    print(f'\n{"strict metrics":<18} {"scenes":>6} {"recall":>7} {"prec":>6} {"frag":>5} '
          f'{"must-not":>8} {"uncovered":>14} {"free blocked":>12}')
    for name, r in rows.items():
        print(f'{name:<18} {r["scenes"]:>6} {_fmt(r["recall"], ".3f"):>7} '
              f'{_fmt(r["precision_strict"], ".3f"):>6} {_fmt(r["fragments_median"], "g"):>5} '
              f'{r["must_not"]:>8} {r["uncovered_points"]:>6}/{r["truth_points"]:<7} '
              f'{_fmt(r["free_blocked"], ".1%"):>12}')
    for name, r in rows.items():
        if r['free_blocked'] is not None:
            open_floor = (r['free_blocked'] - r['free_blocked_beside_objects']
                          - r['free_blocked_beside_walls'])
            print(f'{name:<18} free floor blocked: {r["free_blocked_beside_objects"]:.1%} within '
                  f'{BESIDE * 100:g} cm of an object, {r["free_blocked_beside_walls"]:.1%} of a '
                  f'wall, {open_floor:.1%} farther from both')
    print(f'real: PCL table covered {real["pcl_table_coverage"]:.1%} by one region '
          f'({real["pcl_table_inliers"]} plane inliers), TUM desk top '
          f'{real["tum_desk_coverage"]:.1%} ({real["tum_desk_inliers"]}; its largest piece, '
          f'one desk of two: {real["tum_desk_piece_coverage"]:.1%} of '
          f'{real["tum_desk_piece_inliers"]})')
    print('recall: expected pieces (solid, >= 8 cm disk, >= 8 x 19 cm) matched at IoU >= 0.5 and '
          '|dh| <= 2 cm; prec: regions matching a piece of any truth surface (lids and soft tops '
          'included) at IoU >= 0.5, |dh| <= 2 cm; frag: median regions per found piece; '
          'must-not: regions on spheres, lying cylinders, tilted planks, balls, toy cars; free '
          'blocked: visible free floor under a cuboid taller than 2 cm')


def main(argv=None) -> int:
    """Run the evaluation; print the per-scene tables, the side-by-side table and the JSON."""
    parser = argparse.ArgumentParser(prog='python -m placing_eval.perception.evaluate',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('--bags', type=pathlib.Path, default=REPO_ROOT / 'bags',
                        help="folder of the bags and their truth (default: the repo's bags/)")
    parser.add_argument('--scenes', nargs='+', default=list(SCENES), metavar='SCENE')
    parser.add_argument('--frames', type=int, default=None,
                        help='use only the first N frames of each bag (default all)')
    parser.add_argument('--set', action='append', default=[], metavar='STAGE.FIELD=VALUE',
                        help='override a PerceptionConfig field, e.g. hope.dz_max=0.008')
    parser.add_argument('--realdata', action='store_true',
                        help='only the real captures of test/data/realdata, with their regions')
    parser.add_argument('--realdata-dir', type=pathlib.Path, default=None,
                        help='folder of the real captures (default: test/data/realdata)')
    parser.add_argument('--split', default='test', choices=('dev', 'test'),
                        help='randomized split to score (default test; tune on dev)')
    parser.add_argument('--count', type=int, default=50,
                        help='randomized scenes per run (default 50)')
    parser.add_argument('--random-frames', type=int, default=2,
                        help='frames rendered per randomized scene (default 2)')
    parser.add_argument('--jobs', type=int, default=2,
                        help='worker processes for the randomized scenes (default 2)')
    parser.add_argument('--no-random', action='store_true',
                        help='skip the randomized scenes (thesis and real captures only)')
    parser.add_argument('--quiet', action='store_true', help='only the summary tables and JSON')
    args = parser.parse_args(argv)
    try:
        config = apply_overrides(PerceptionConfig(), args.set)
    except (ConfigError, TypeError, ValueError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    if args.realdata:
        data = evaluate_realdata(config, args.realdata_dir)
        _print_realdata(data)
        data['coverage'] = realdata_coverage(config, args.realdata_dir)
        print(json.dumps({'realdata': data, 'settings': args.set}, default=float))
        return 0
    print(EXPECTED_TEXT)
    scores, truths = [], []
    began = time.perf_counter()
    for name in args.scenes:
        bag = args.bags / name
        if not (bag / 'metadata.yaml').is_file():
            print(f'error: no bag at {bag}', file=sys.stderr)
            return 2
        score, result = evaluate_bag(bag, config, frames=args.frames)
        scores.append(score)
        truths.append((result.scene, load(bag)))
        if not args.quiet:
            _print_scene(score)
    summary = summarise(scores)
    summary['settings'] = args.set
    summary['expected_definition'] = EXPECTED_TEXT
    _print_table(summary)
    print(f'thesis: recall {summary["recall"]:.3f}, precision {summary["precision"]:.3f} '
          f'(strict IoU-only {summary["precision_strict"]:.3f}), height error median '
          f'{summary["height_error_mm_median"]:.2f} mm (max {summary["height_error_mm_max"]:.2f}),'
          f' uncovered {summary["uncovered_points"]}/{summary["truth_points"]} opaque truth '
          f'points, checks {"all passed" if summary["checks_passed"] else "FAILED"}; '
          f'{time.perf_counter() - began:.0f} s')
    rows = {'thesis (7 bags)': thesis_strict(scores, truths)}
    runs = {}
    if not args.no_random:
        for width, height, scales in RANDOM_RUNS:
            tick = time.perf_counter()
            results = evaluate_random(config, args.split, args.count, width, height, scales,
                                      args.random_frames, jobs=args.jobs)
            for scale, (pooled, items) in results.items():
                name = f'{args.split} {width}x{height} {scale:g}x'
                runs[name] = items
                rows[name] = pooled
            print(f'{args.split} {width}x{height} at {", ".join(f"{s:g}x" for s in scales)}: '
                  f'{time.perf_counter() - tick:.0f} s', flush=True)
    real = realdata_coverage(config, args.realdata_dir)
    _print_side_by_side(rows, real)
    one = [item for name, items in runs.items() if name.endswith(' 1x') for item in items]
    two = [item for name, items in runs.items() if name.endswith(' 2x') for item in items]
    test1, test2 = pool_figures(one), pool_figures(two)
    summary['strict'] = rows
    summary['realdata_coverage'] = real
    summary['random_split'] = args.split
    print(json.dumps(summary, default=float))
    figures = {
        'test_recall': test1['recall'], 'test_precision_strict': test1['precision_strict'],
        'test_fragments_median': test1['fragments_median'], 'test_must_not': test1['must_not'],
        'test_uncovered_points': test1['uncovered_points'],
        'test_free_blocked': test1['free_blocked'], 'test2x_recall': test2['recall'],
        'test2x_precision_strict': test2['precision_strict'],
        'thesis_recall': rows['thesis (7 bags)']['recall'],
        'thesis_precision_strict': rows['thesis (7 bags)']['precision_strict'],
        'pcl_table_coverage': real['pcl_table_coverage'],
        'tum_desk_coverage': real['tum_desk_coverage']}
    last = {key: figures[key] for key in JSON_KEYS}
    last['tum_desk_piece_coverage'] = real['tum_desk_piece_coverage']
    print(json.dumps(last))
    return 0


FREE_HEIGHT = 0.02  # [m] a cuboid taller than this above the floor blocks the floor under it


def strict_figures(score: SceneScore, scene: Scene, truth, grid_cell: float = 0.002,
                   must_not: tuple = (), config: EvaluationConfig | None = None) -> dict:
    """
    Return the strict figures of one scored frame.

    expected, found: expected pieces and those some region matches (IoU >= 0.5, |dh| <= 2 cm);
    regions, strict: regions and those that match a piece of a truth surface (expected or not:
    can lids, soft tops) at IoU >= 0.5 and |dh| <= 2 cm; fragments: per found piece, the regions
    with at least half of their footprint on it at a compatible height; must_not: regions with
    at least 20 % of their points on an object named in must_not (or a ball, a toy car);
    uncovered: opaque truth points outside every cuboid; free_cells, blocked_cells: visible free
    floor cells (the container floor's visible exposed area) and those under a cuboid taller
    than FREE_HEIGHT.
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
    beside_object, beside_wall = _beside(probe[:, :2], hulls.values(), truth.container)
    verdicts = [r.verdict for r in score.regions]
    del by_name
    return {'expected': len(score.expected), 'found': len(score.matched),
            'regions': len(verdicts), 'strict': verdicts.count('match'),
            'fragments': fragments, 'must_not': on_bad, 'uncovered': score.uncovered_points,
            'truth_points': score.truth_points, 'free_cells': len(cells),
            'blocked_cells': blocked,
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
        'expected_pieces': expected, 'regions': regions}


def _random_scene_items(task) -> list:
    """Score one randomized scene at every noise scale: [(scale, figures), ...]."""
    config, split, index, width, height, scales, frames, seed = task
    scene = random_scene(split, index)
    camera = CameraModel(width, height)
    renderer = SceneRenderer(scene.model, camera, scene.camera_pose, calibrated_config(1.0))
    truth = compute_ground_truth(scene.model, renderer, scene_cell(scene),
                                 {'frames': frames, 'seed': seed,
                                  'resolution': f'{width}x{height}'})
    prepared, out = {}, []
    for scale in scales:
        simulator = D435Simulator(renderer, np.random.default_rng([int(seed), scene.seed]),
                                  calibrated_config(scale))
        pipeline = PerceptionPipeline(config, scene_cell(scene))
        measured, totals = None, []
        for _ in range(int(frames)):
            frame = simulator.next_frame()
            result = pipeline.process(frame.xyz, frame.valid)
            totals.append(result.timings_ms['total'])
            measured = frame.valid.copy() if measured is None else measured | frame.valid
        score = score_scene(truth, result.scene, None, config.volume, int(frames),
                            float(np.median(totals)), measured, prepared)
        item = strict_figures(score, result.scene, truth, must_not=scene.must_not)
        item['scene'] = scene.name
        item['pipeline_ms'] = float(np.median(totals))
        out.append((scale, item))
    return out


def evaluate_random(config: PerceptionConfig, split: str = 'test', count: int = 50,
                    width: int = 848, height: int = 480, scales=(1.0,), frames: int = 2,
                    seed: int = 0, jobs: int = 1) -> dict:
    """
    Render count scenes of a placing_eval.sim.random_scenes split at run time and score them.

    Each scene is ray-cast once; per noise scale (the calibrated D435 model's RMS times scale)
    frames frames go through a fresh pipeline and the last one is scored. jobs: worker
    processes. Return {scale: (pooled figures, per-scene figures)}.
    """
    tasks = [(config, split, index, width, height, tuple(scales), frames, seed)
             for index in range(int(count))]
    if jobs > 1:
        import multiprocessing

        with multiprocessing.get_context('spawn').Pool(int(jobs)) as pool:
            results = pool.map(_random_scene_items, tasks)
    else:
        results = [_random_scene_items(task) for task in tasks]
    out = {}
    for scale in scales:
        items = [item for result in results for s, item in result if s == scale]
        out[scale] = (pool_figures(items), items)
    return out


def _plane_inliers(result, low: float, high: float, seed: int = 1) -> np.ndarray:
    """Return the support-point rows of the RANSAC plane (1 cm) of world z in (low, high)."""
    points = result.scene.support_points.astype(np.float64)
    chosen = np.flatnonzero((points[:, 2] > low) & (points[:, 2] < high))
    if len(chosen) < 3:
        return np.zeros(0, np.int64)
    cloud = open3d.geometry.PointCloud(open3d.utility.Vector3dVector(points[chosen]))
    open3d.utility.random.seed(seed)
    _, inliers = cloud.segment_plane(0.01, 3, 1000)
    return chosen[np.asarray(inliers)]


def _best_share(result, rows: np.ndarray) -> float:
    """Return the largest share of rows (support-point indices) that one region holds."""
    if not len(rows):
        return 0.0
    return max((float(np.isin(rows, r.point_indices).mean()) for r in result.scene.regions),
               default=0.0)


def plane_coverage(result, low: float, high: float, seed: int = 1) -> tuple[float, int]:
    """
    Return the share of a plane's inliers that its best region holds, and the inlier count.

    The plane: Open3D RANSAC (1 cm) on the frame's points with world z in (low, high) [m].
    """
    inliers = _plane_inliers(result, low, high, seed)
    return _best_share(result, inliers), len(inliers)


def piece_coverage(result, low: float, high: float, gap: float = 0.02, seed: int = 1
                   ) -> tuple[float, int]:
    """
    Return plane_coverage of the largest connected piece of the plane's inliers, and its size.

    Pieces: Open3D DBSCAN of the inliers with gap [m] (10 points each at least); two surfaces
    of one height that do not touch, such as two desks, are two pieces.
    """
    inliers = _plane_inliers(result, low, high, seed)
    if not len(inliers):
        return 0.0, 0
    points = result.scene.support_points.astype(np.float64)[inliers]
    cloud = open3d.geometry.PointCloud(open3d.utility.Vector3dVector(points))
    labels = np.asarray(cloud.cluster_dbscan(gap, 10))
    if not np.any(labels >= 0):
        return 0.0, 0
    largest = np.bincount(labels[labels >= 0]).argmax()
    piece = inliers[labels == largest]
    return _best_share(result, piece), len(piece)


def realdata_coverage(config: PerceptionConfig | None = None, root=None) -> dict:
    """Return the PCL table's and the TUM desk top's coverage by one region (plane_coverage)."""
    config = config if config is not None else PerceptionConfig()
    big = Container(inner_size=(20.0, 20.0))
    tum = load_tum_desk(root)
    result = PerceptionPipeline(_real_config(config, 3.5),
                                Cell(container=big, camera_pose=tum.world_T_optical)).process(
        tum.xyz, tum.valid)
    tum_share, tum_count = plane_coverage(result, 0.5, 1.0)
    piece_share, piece_count = piece_coverage(result, 0.5, 1.0)
    pcl = load_pcl_table(root)
    pose, _, _ = level_pose(pcl.xyz, pcl.valid, np.random.default_rng(0))
    result = PerceptionPipeline(_real_config(config, 3.0), Cell(container=big, camera_pose=pose)
                                ).process(pcl.xyz, pcl.valid)
    pcl_share, pcl_count = plane_coverage(result, -0.05, 0.05)
    return {'pcl_table_coverage': pcl_share, 'pcl_table_inliers': pcl_count,
            'tum_desk_coverage': tum_share, 'tum_desk_inliers': tum_count,
            'tum_desk_piece_coverage': piece_share, 'tum_desk_piece_inliers': piece_count}


if __name__ == '__main__':
    raise SystemExit(main())
