# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Closed triangle meshes of simple shapes, as plain arrays.

Every builder returns (vertices (V, 3) float64 [m], triangles (T, 3) int32) in the shape's own
frame, triangles wound counter-clockwise seen from outside (outward normals).
"""

from __future__ import annotations

import numpy as np

from placing_eval.sim.errors import SceneBuildError

__all__ = ['box_mesh', 'frustum_mesh', 'lathe_mesh', 'ellipsoid_mesh', 'heightfield_mesh',
           'cylinder_mesh', 'transform_vertices', 'merge_meshes']

_BOX_FACES = np.array([
    [0, 2, 1], [0, 3, 2],  # bottom (z-)
    [4, 5, 6], [4, 6, 7],  # top (z+)
    [0, 1, 5], [0, 5, 4],  # y-
    [1, 2, 6], [1, 6, 5],  # x+
    [2, 3, 7], [2, 7, 6],  # y+
    [3, 0, 4], [3, 4, 7],  # x-
], dtype=np.int32)


def _check_positive(name: str, *values: float) -> None:
    if not all(float(v) > 0 for v in values):
        raise SceneBuildError(f'{name} needs positive sizes, got {values}')


def frustum_mesh(bottom: tuple, top: tuple, height: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return a box with a (sx, sy) bottom at z = 0 and a (sx, sy) top at z = height [m].

    Centred on the z axis; with top smaller than bottom the sides slope inwards.
    """
    _check_positive('frustum_mesh', *bottom, *top, height)
    bx, by = bottom[0] / 2, bottom[1] / 2
    tx, ty = top[0] / 2, top[1] / 2
    vertices = np.array([
        [-bx, -by, 0.0], [bx, -by, 0.0], [bx, by, 0.0], [-bx, by, 0.0],
        [-tx, -ty, height], [tx, -ty, height], [tx, ty, height], [-tx, ty, height],
    ])
    return vertices, _BOX_FACES.copy()


def box_mesh(size: tuple, open_bottom: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """
    Return an axis-aligned box of (sx, sy, sz) [m] with its bottom at z = 0, centred in xy.

    open_bottom leaves out the two bottom triangles (a film wrapped over a pack).
    """
    vertices, triangles = frustum_mesh(size[:2], size[:2], size[2])
    return vertices, triangles[2:] if open_bottom else triangles


def lathe_mesh(radii, heights, segments: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """
    Revolve a profile about the z axis.

    radii, heights: (K,) profile from bottom to top [m]; the first and last radius must be 0 so
    that the solid is closed. segments: number of sides of the polygon that approximates a circle.
    """
    radii = np.asarray(radii, dtype=np.float64)
    heights = np.asarray(heights, dtype=np.float64)
    if radii.shape != heights.shape or radii.size < 3 or radii[0] != 0 or radii[-1] != 0:
        raise SceneBuildError('a lathe profile needs K >= 3 points, first and last on the axis')
    inner = np.arange(1, radii.size - 1)
    angle = np.arange(segments) * 2 * np.pi / segments
    ring = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    rings = np.concatenate([
        radii[inner, None, None] * ring[None, :, :],
        np.broadcast_to(heights[inner, None, None], (inner.size, segments, 1)),
    ], axis=2).reshape(-1, 3)
    bottom, top = len(rings), len(rings) + 1
    vertices = np.vstack([rings, [[0.0, 0.0, heights[0]], [0.0, 0.0, heights[-1]]]])
    j = np.arange(segments)
    k = (j + 1) % segments
    faces = [np.stack([np.full(segments, bottom), k, j], axis=1)]
    for level in range(inner.size - 1):
        a, b = level * segments + j, level * segments + k
        c, d = a + segments, b + segments
        faces += [np.stack([a, b, d], axis=1), np.stack([a, d, c], axis=1)]
    last = (inner.size - 1) * segments
    faces.append(np.stack([np.full(segments, top), last + j, last + k], axis=1))
    return vertices, np.vstack(faces).astype(np.int32)


def ellipsoid_mesh(semi_axes: tuple, rings: int = 16, segments: int = 32
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Return an ellipsoid with semi-axes (a, b, c) [m] centred on the origin."""
    _check_positive('ellipsoid_mesh', *semi_axes)
    polar = np.linspace(np.pi, 0.0, rings + 1)
    radii = np.sin(polar)
    radii[0] = radii[-1] = 0.0
    vertices, triangles = lathe_mesh(radii, np.cos(polar), segments)
    return vertices * np.asarray(semi_axes, dtype=np.float64), triangles


def cylinder_mesh(radius: float, length: float, axis: str = 'z', segments: int = 24
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Return a cylinder of radius and length [m] along axis 'x', 'y' or 'z', centred on 0."""
    _check_positive('cylinder_mesh', radius, length)
    vertices, triangles = lathe_mesh([0.0, radius, radius, 0.0],
                                     [-length / 2, -length / 2, length / 2, length / 2], segments)
    # Cyclic permutations of the axes are proper rotations: the winding stays outward.
    order = {'z': [0, 1, 2], 'x': [2, 0, 1], 'y': [1, 2, 0]}
    if axis not in order:
        raise SceneBuildError(f"cylinder axis must be 'x', 'y' or 'z', got {axis!r}")
    return vertices[:, order[axis]], triangles


def heightfield_mesh(xs: np.ndarray, ys: np.ndarray, top: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return a closed solid over a grid: flat bottom at z = 0, top z = top[j, i] > 0.

    xs: (Nx,) and ys: (Ny,) increasing grid coordinates [m]; top: (Ny, Nx) heights [m].
    Side walls join the top's border to the bottom's.
    """
    xs, ys, top = (np.asarray(a, dtype=np.float64) for a in (xs, ys, top))
    ny, nx = top.shape
    if xs.shape != (nx,) or ys.shape != (ny,) or nx < 2 or ny < 2 or top.min() <= 0:
        raise SceneBuildError('heightfield_mesh needs an (Ny, Nx) grid of positive heights')
    gx, gy = np.meshgrid(xs, ys)
    upper = np.stack([gx, gy, top], axis=-1).reshape(-1, 3)
    lower = np.stack([gx, gy, np.zeros_like(top)], axis=-1).reshape(-1, 3)
    index = np.arange(ny * nx).reshape(ny, nx)
    a, b = index[:-1, :-1].ravel(), index[:-1, 1:].ravel()
    c, d = index[1:, :-1].ravel(), index[1:, 1:].ravel()
    offset = ny * nx
    faces = [np.stack([a, b, d], 1), np.stack([a, d, c], 1),  # top, normal +z
             np.stack([a, d, b], 1) + offset, np.stack([a, c, d], 1) + offset]  # bottom
    # Border loop, counter-clockwise seen from above.
    loop = np.concatenate([index[0, :], index[1:, -1], index[-1, -2::-1], index[-2:0:-1, 0]])
    nxt = np.roll(loop, -1)
    faces += [np.stack([loop, nxt + offset, nxt], 1),
              np.stack([loop, loop + offset, nxt + offset], 1)]
    return np.vstack([upper, lower]), np.vstack(faces).astype(np.int32)


def transform_vertices(vertices: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """Return (V, 3) vertices moved by a (4, 4) homogeneous transform."""
    vertices = np.asarray(vertices, dtype=np.float64)
    return vertices @ matrix[:3, :3].T + matrix[:3, 3]


def merge_meshes(meshes) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate (vertices, triangles) pairs into one mesh."""
    vertices, triangles, offset = [], [], 0
    for v, t in meshes:
        vertices.append(v)
        triangles.append(t + offset)
        offset += len(v)
    return np.vstack(vertices), np.vstack(triangles).astype(np.int32)
