# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The grasped object: its convex hull, centre of mass and the faces it can stand on.

Object frame: the centre of the object's bounding box (as in PlacementCandidate.msg), axes along
the box edges for a box object, the mesh's own axes for a mesh.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import pathlib

import numpy as np
import open3d
from placing_common.geometry import Pose
from placing_planner.errors import InputError
from scipy.spatial import ConvexHull, QhullError

__all__ = ['SupportFace', 'ObjectModel', 'box_object', 'mesh_object', 'mesh_object_from_file',
           'top_grasp', 'MAX_OBJECT_EDGE']

# Largest bounding-box edge a request may ask for [m]: the container is 0.6 x 0.8 x 0.45 m.
MAX_OBJECT_EDGE = 2.0
# Normals of hull facets closer than this belong to one face [rad].
_COPLANAR_ANGLE = 1e-3


@dataclass(frozen=True, eq=False)
class SupportFace:
    """
    A planar face of the object's convex hull, in the object frame.

    normal: (3,) outward unit normal; vertices: (K, 3) polygon, counter-clockwise seen from
    outside the object [m]; com_distance: distance of the centre of mass's projection to the
    polygon's boundary [m] (positive inside).
    """

    normal: np.ndarray
    vertices: np.ndarray
    com_distance: float


@dataclass(frozen=True, eq=False)
class ObjectModel:
    """
    A rigid object to place.

    name: catalog name or 'box'; size: (3,) bounding-box edges [m]; mass [kg];
    com: (3,) centre of mass in the object frame [m]; hull: (V, 3) convex hull vertices [m];
    faces: the hull faces the object can stand on (its centre of mass projects inside them by
    at least the margin it was built with).
    """

    name: str
    size: np.ndarray
    mass: float
    com: np.ndarray
    hull: np.ndarray
    faces: tuple

    def resting_face(self, world_R_object: np.ndarray) -> tuple[SupportFace | None, float]:
        """
        Return (face, tilt [rad]) of the face pointing most nearly down.

        world_R_object: (3, 3) orientation; (None, pi) when no face is stable.
        """
        if not self.faces:
            return None, math.pi
        normals = np.array([face.normal for face in self.faces]) @ np.asarray(world_R_object).T
        best = int(np.argmin(normals[:, 2]))
        tilt = math.acos(float(np.clip(-normals[best, 2], -1.0, 1.0)))
        return self.faces[best], tilt


def _polygon_distance(polygon: np.ndarray, point: np.ndarray) -> float:
    """Signed distance of point (2,) to a convex counter-clockwise polygon (K, 2), + inside."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    lengths = np.linalg.norm(edges, axis=1)
    keep = lengths > 1e-12
    inward = np.stack([-edges[keep, 1], edges[keep, 0]], axis=1) / lengths[keep, None]
    return float(np.min(np.einsum('ij,ij->i', point - polygon[keep], inward)))


def _faces(hull_points: np.ndarray, com: np.ndarray, com_margin: float) -> tuple:
    """Group the hull's facets into planar faces; keep those the com projects into."""
    try:
        hull = ConvexHull(hull_points)
    except (QhullError, ValueError) as err:
        raise InputError(f'the object has no volume: {err}') from err
    normals = hull.equations[:, :3]
    unused = np.ones(len(normals), dtype=bool)
    faces = []
    for index in range(len(normals)):
        if not unused[index]:
            continue
        same = unused & (normals @ normals[index] > math.cos(_COPLANAR_ANGLE))
        unused &= ~same
        normal = normals[index] / np.linalg.norm(normals[index])
        corner_ids = np.unique(hull.simplices[same])
        corners = hull.points[corner_ids]
        # A right-handed frame (u, v, normal) on the face: counter-clockwise seen from outside.
        u = np.cross(normal, [0.0, 0.0, 1.0] if abs(normal[2]) < 0.9 else [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(normal, u)
        flat = np.stack([corners @ u, corners @ v], axis=1)
        if len(flat) > 3:
            try:
                order = ConvexHull(flat).vertices
            except QhullError:
                continue
        else:
            centre = flat.mean(axis=0)
            order = np.argsort(np.arctan2(flat[:, 1] - centre[1], flat[:, 0] - centre[0]))
        polygon = flat[order]
        distance = _polygon_distance(polygon, np.array([com @ u, com @ v]))
        if distance >= com_margin:
            faces.append(SupportFace(normal, corners[order], distance))
    return tuple(faces)


def _check_size(size) -> np.ndarray:
    size = np.asarray(size, dtype=np.float64).reshape(-1)
    if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
        raise InputError(f'an object size is three positive finite lengths [m], got {size}')
    if np.any(size > MAX_OBJECT_EDGE):
        raise InputError(f'object edges above {MAX_OBJECT_EDGE} m are not plausible: {size}')
    return size


def _check_mass_com(mass, com, size) -> tuple[float, np.ndarray]:
    mass = float(mass)
    if not math.isfinite(mass) or mass <= 0:
        raise InputError(f'object mass must be positive [kg], got {mass}')
    com = np.zeros(3) if com is None else np.asarray(com, dtype=np.float64).reshape(-1)
    if com.shape != (3,) or not np.all(np.isfinite(com)) or np.any(np.abs(com) > size / 2):
        raise InputError(f'centre of mass must lie inside the bounding box {size}, got {com}')
    return mass, com


def box_object(size, mass: float = 1.0, com=None, name: str = 'box',
               com_margin: float = 0.01) -> ObjectModel:
    """
    Return a box of edges size (3,) [m] centred on its frame; com (3,) defaults to the centre.

    com_margin: a face counts only if the centre of mass projects this far inside it [m]
    (Haustein et al.: 1 cm).
    """
    size = _check_size(size)
    mass, com = _check_mass_com(mass, com, size)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)],
                       dtype=np.float64) * size / 2
    return ObjectModel(str(name), size, mass, com, corners, _faces(corners, com, com_margin))


def mesh_object(vertices, mass: float = 1.0, com=None, name: str = 'mesh',
                com_margin: float = 0.01) -> ObjectModel:
    """
    Return an object from mesh vertices (V, 3) [m]; only their convex hull is used.

    The vertices are shifted so that the object frame is the centre of their bounding box;
    com (3,) is in that frame and defaults to the centroid of the hull's volume.
    """
    points = np.asarray(vertices, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 4:
        raise InputError(f'a mesh needs (V, 3) vertices with V >= 4, got {points.shape}')
    if not np.all(np.isfinite(points)):
        raise InputError('mesh vertices must be finite')
    low, high = points.min(axis=0), points.max(axis=0)
    points = points - (low + high) / 2
    size = _check_size(high - low)
    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError) as err:
        raise InputError(f'the mesh has no volume: {err}') from err
    if com is None:
        centre = points[hull.vertices].mean(axis=0)
        tetra = points[hull.simplices] - centre
        volumes = np.abs(np.einsum('ij,ij->i', tetra[:, 0],
                                   np.cross(tetra[:, 1], tetra[:, 2]))) / 6
        com = centre + (volumes[:, None] * (tetra.sum(axis=1) / 4)).sum(axis=0) / volumes.sum()
    mass, com = _check_mass_com(mass, com, size)
    corners = points[hull.vertices]
    return ObjectModel(str(name), size, mass, com, corners, _faces(corners, com, com_margin))


def mesh_object_from_file(path: str | pathlib.Path, mass: float = 1.0, com=None,
                          name: str = '', com_margin: float = 0.01,
                          scale: float = 1.0) -> ObjectModel:
    """
    Read a triangle mesh (.stl, .obj, .ply, ...) with open3d; see mesh_object.

    scale: multiplies the file's coordinates (e.g. 0.001 for millimetres).
    """
    path = pathlib.Path(path)
    mesh = open3d.io.read_triangle_mesh(str(path))
    vertices = np.asarray(mesh.vertices, dtype=np.float64) * float(scale)
    if len(vertices) < 4:
        raise InputError(f'{path} holds no usable mesh ({len(vertices)} vertices)')
    return mesh_object(vertices, mass, com, name or path.stem, com_margin)


def top_grasp(model: ObjectModel, depth: float = 0.0) -> Pose:
    """
    Return tool_T_object for a top-down grasp: object upright when the tool points down.

    The tool origin sits on the centre of the bounding box's top face, depth [m] below it
    (fingers reaching down the object's sides).
    """
    if not 0.0 <= depth < float(model.size[2]):
        raise InputError(f'grasp depth must be in [0, {model.size[2]}) m, got {depth}')
    # Rotation by pi about x: the object's +z is the tool's -z.
    return Pose([0.0, 0.0, float(model.size[2]) / 2 - depth], [1.0, 0.0, 0.0, 0.0])
