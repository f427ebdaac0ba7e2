# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Hand-built scenes: axis-aligned boxes in the container, as a top-view camera would see them.

For tests and benchmarks of the planner without perception: every box becomes an obstacle
cuboid; the support cloud samples the visible top surfaces on a grid (a box top, or the container
floor where no box covers it); each visible top surface becomes one Region.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_common.cell import Container
from placing_common.scene import Region, Scene
from placing_planner.errors import InputError
from scipy.spatial import ConvexHull

__all__ = ['SceneBox', 'box_scene', 'two_box_scene', 'platform_scene', 'four_box_scene',
           'clutter_scene']


@dataclass(frozen=True)
class SceneBox:
    """An axis-aligned box: centre x, y and bottom z in the world [m], edge lengths [m]."""

    x: float
    y: float
    size: tuple
    bottom: float = 0.0


def _region(region_id: int, points: np.ndarray, ids: np.ndarray, spacing: float) -> Region:
    xyz = points[ids].astype(np.float64)
    centroid = xyz.mean(axis=0)
    xy = xyz[:, :2] - centroid[:2]
    values, vectors = np.linalg.eigh(xy.T @ xy / max(len(xy), 1))
    major = np.array([*vectors[:, 1], 0.0])
    minor = np.array([-major[1], major[0], 0.0])
    try:
        hull = ConvexHull(xyz[:, :2])
        outline = xyz[hull.vertices, :2]
    except Exception:  # noqa: BLE001 - degenerate (a line of points): no outline
        outline = np.zeros((0, 2))
    return Region(id=region_id, height=float(centroid[2]), centroid=centroid, major_axis=major,
                  minor_axis=minor, area=len(ids) * spacing ** 2, tilt=0.0, curvature=0.0,
                  outline=outline, point_indices=ids)


def box_scene(boxes, container: Container = Container(), spacing: float = 0.006,
              noise: float = 0.0, rng: np.random.Generator | None = None,
              min_region_points: int = 10) -> Scene:
    """
    Return the Scene of boxes (SceneBox sequence) standing in the container.

    spacing: grid spacing of the support cloud [m]; noise: standard deviation of Gaussian z
    noise [m] (rng required when > 0); visible surfaces with fewer than min_region_points
    points get no region (their points stay in the support cloud).
    """
    boxes = tuple(boxes)
    if noise > 0 and rng is None:
        raise InputError('noise needs an np.random.Generator')
    half = np.array(container.inner_size) / 2
    nx, ny = (np.floor(2 * half / spacing)).astype(int)
    gx = -half[0] + spacing * (np.arange(nx) + 0.5)
    gy = -half[1] + spacing * (np.arange(ny) + 0.5)
    grid = np.stack(np.meshgrid(gx, gy, indexing='ij'), axis=-1).reshape(-1, 2)
    # Which surface each grid point sees from above: the highest box top over it, else floor.
    tops = np.zeros(len(grid))
    owner = np.full(len(grid), -1)
    for index, box in enumerate(boxes):
        size = np.asarray(box.size, dtype=np.float64)
        if size.shape != (3,) or np.any(size <= 0):
            raise InputError(f'box {index} needs three positive edge lengths, got {box.size}')
        inside = np.all(np.abs(grid - [box.x, box.y]) <= size[:2] / 2, axis=1)
        top = box.bottom + size[2]
        covers = inside & (top > tops)
        tops[covers] = top
        owner[covers] = index
    z = tops + (rng.normal(0.0, noise, len(tops)) if noise > 0 else 0.0)
    points = np.column_stack([grid, z]).astype(np.float32)
    regions = []
    for index in range(-1, len(boxes)):
        ids = np.flatnonzero(owner == index).astype(np.uint32)
        if len(ids) >= min_region_points:
            regions.append(_region(len(regions), points, ids, spacing))
    centres = np.array([[b.x, b.y, b.bottom + b.size[2] / 2] for b in boxes]).reshape(-1, 3)
    sizes = np.array([b.size for b in boxes], dtype=np.float64).reshape(-1, 3)
    return Scene(frame_id='world', obstacle_centers=centres, obstacle_sizes=sizes,
                 regions=tuple(regions), support_points=points)


def two_box_scene(container: Container = Container(), **kwargs) -> Scene:
    """
    Return the benchmark scene: the container floor, a 0.20 m and a 0.10 m high box.

    Box A covers x in [-0.30, 0.00], y in [-0.40, 0.10] m; box B x in [0.00, 0.30], y in
    [-0.40, 0.00] m; the floor is free beyond them (an L of 0.30 and 0.40 m wide strips).
    """
    boxes = (SceneBox(-0.15, -0.15, (0.30, 0.50, 0.20)),
             SceneBox(0.15, -0.20, (0.30, 0.40, 0.10)))
    return box_scene(boxes, container, **kwargs)


def platform_scene(heights=(0.30, 0.18, 0.24), container: Container = Container(),
                   **kwargs) -> Scene:
    """Platforms of the given heights side by side along y, covering the whole floor."""
    heights = tuple(float(h) for h in heights)
    sx, sy = container.inner_size
    width = sy / len(heights)
    boxes = tuple(SceneBox(0.0, -sy / 2 + width * (i + 0.5), (sx, width, h))
                  for i, h in enumerate(heights))
    return box_scene(boxes, container, **kwargs)


def four_box_scene(container: Container = Container(), **kwargs) -> Scene:
    """
    Return four boxes covering the floor (quadrants), 0.30, 0.25, 0.20 and 0.12 m high.

    The lowest lies on the far side from the robot, where the arm reaches only its near part.
    """
    sx, sy = container.inner_size
    qx, qy = sx / 2, sy / 2
    boxes = (SceneBox(-qx / 2, -qy / 2, (qx, qy, 0.30)), SceneBox(qx / 2, -qy / 2, (qx, qy, 0.25)),
             SceneBox(-qx / 2, qy / 2, (qx, qy, 0.20)), SceneBox(qx / 2, qy / 2, (qx, qy, 0.12)))
    return box_scene(boxes, container, **kwargs)


def clutter_scene(rng: np.random.Generator, columns: int = 4, rows: int = 5,
                  heights=(0.08, 0.12, 0.16, 0.20, 0.24, 0.28), gap: float = 0.005,
                  container: Container = Container(), **kwargs) -> Scene:
    """
    Return a grid of columns x rows boxes of random heights (drawn from heights [m]).

    Neighbouring boxes stand gap [m] apart, so each top is a region of its own; an object
    larger than one box needs two neighbours of equal height. Feasible placements are rare.
    """
    sx, sy = container.inner_size
    xs = np.linspace(-sx / 2, sx / 2, columns + 1)
    ys = np.linspace(-sy / 2, sy / 2, rows + 1)
    boxes = []
    for i in range(columns):
        for j in range(rows):
            size = (xs[i + 1] - xs[i] - gap, ys[j + 1] - ys[j] - gap, float(rng.choice(heights)))
            boxes.append(SceneBox((xs[i] + xs[i + 1]) / 2, (ys[j] + ys[j + 1]) / 2, size))
    return box_scene(boxes, container, **kwargs)
