# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The truth side of the perception score.

The raster grid and its masks, the visible pieces of every truth surface, region footprints and
the noise-free truth points on the objects (see placing_eval.perception.evaluate for the rules).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
import math

from matplotlib.path import Path as PolygonPath
import numpy as np
import open3d
from placing_eval.sim.materials import MATERIALS
from placing_eval.sim.noise import D435NoiseConfig
from placing_perception.errors import ConfigError
from placing_perception.transform import WorkingVolumeConfig
from placing_perception.validation import check_number
from scipy import ndimage
from scipy.spatial import cKDTree, ConvexHull

__all__ = ['EvaluationConfig', 'Grid', 'polygon_mask', 'footprint_mask', 'mask_iou', 'polygon_iou',
           'SurfacePiece', 'surface_pieces', 'region_footprint', 'TruthPoints',
           'truth_obstacle_points', 'STEREO_BASELINE', 'unobservable']

STEREO_BASELINE = D435NoiseConfig.baseline  # [m] along +x of the optical frame (the right imager)
_STEREO_SLACK = 0.002  # [m] a ray that stops this short of its surface point still sees it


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


def unobservable(truth, probes: np.ndarray, scenes=None,
                 baseline: float = STEREO_BASELINE) -> np.ndarray:
    """
    Return (N,) bool: no stereo camera at the truth's pose can show the probe to be free.

    probes: (N, 3) world points [m]; scenes: _truth_scenes(truth). A probe is shown free when
    the depth camera's ray through it meets an opaque surface beyond it and the right imager
    (baseline along the optical x axis) sees that surface point too; otherwise it lies behind
    an object or in a stereo shadow, where any conservative obstacle map must block it.
    """
    scenes = scenes if scenes is not None else _truth_scenes(truth)
    probes = np.asarray(probes, np.float64).reshape(-1, 3)
    if len(probes) == 0:
        return np.zeros(0, bool)
    matrix = truth.camera_pose.matrix()
    left = matrix[:3, 3]
    right = left + matrix[:3, 0] * float(baseline)
    toward = probes - left
    length = np.linalg.norm(toward, axis=1)
    unit = toward / length[:, None]
    t_left, _ = _cast(scenes.opaque, left, unit)
    seen = np.isfinite(t_left) & (t_left > length)
    behind = left + unit * np.where(seen, t_left, length)[:, None]
    back = behind - right
    span = np.linalg.norm(back, axis=1)
    t_right, _ = _cast(scenes.opaque, right, back / span[:, None])
    return ~(seen & (t_right >= span - _STEREO_SLACK))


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
