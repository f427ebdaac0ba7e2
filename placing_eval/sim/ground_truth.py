# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Ground truth of a synthetic recording, saved beside its bag and loaded back.

A scene's truth is `<name>.truth.json` (cell, camera, support surfaces, objects with poses and
exact primitives) and `<name>.truth.npz` (every part's triangle mesh in its object's frame).
`load(path)` takes either file, the bag folder or the path without suffix.
"""

from __future__ import annotations

from dataclasses import dataclass
import io
import json
import pathlib
import zipfile

import numpy as np
from placing_common.cell import Container
from placing_common.geometry import Pose
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.errors import GroundTruthError
from placing_eval.sim.model import Part, SceneObject, SURFACE_KINDS
from placing_eval.sim.noise import D435NoiseConfig


__all__ = ['SupportSurface', 'GroundTruth', 'save', 'load', 'truth_paths', 'FORMAT_VERSION',
           'inside_convex']

FORMAT_VERSION = 1


def inside_convex(polygon: np.ndarray, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """
    Return (N,) bool: which (N, 2) points lie inside a convex polygon.

    polygon: (K, 2) counter-clockwise; a point counts if it is at least margin [m] inside the
    border (a negative margin grows the polygon).
    """
    polygon = np.asarray(polygon, dtype=np.float64)
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    edges = np.roll(polygon, -1, axis=0) - polygon
    lengths = np.linalg.norm(edges, axis=1)
    keep = lengths > 1e-12
    edges, start, lengths = edges[keep], polygon[keep], lengths[keep]
    # Signed distance to the left of each edge.
    rel = xy[:, None, :] - start[None, :, :]
    left = (edges[None, :, 0] * rel[..., 1] - edges[None, :, 1] * rel[..., 0]) / lengths
    return np.all(left >= margin, axis=1)


@dataclass(frozen=True, eq=False)
class SupportSurface:
    """
    A horizontal surface an object could rest on, in the world frame.

    name: '<owner>/<part>'; owner: the object's name; height: world z [m] (for 'soft' the mean
    over the outline); outline: (K, 2) convex polygon, counter-clockwise, world xy [m]; holes:
    (M_i, 2) convex footprints of the objects above it, which hide it from a camera looking down;
    area: outline minus holes [m^2]; kind: 'solid', 'film' (an object would rest on the film, the
    camera mostly sees through it) or 'soft'; tolerance: largest |z - height| of the real surface
    over the exposed outline [m]; visible_fraction: share of the exposed area that the camera
    sees, without noise or dropouts (perspective occlusion and the field of view only).
    """

    name: str
    owner: str
    height: float
    outline: np.ndarray
    holes: tuple
    area: float
    kind: str
    tolerance: float
    visible_fraction: float

    def __post_init__(self) -> None:
        if self.kind not in SURFACE_KINDS:
            raise GroundTruthError(f'surface {self.name}: unknown kind {self.kind!r}')
        object.__setattr__(self, 'outline', np.asarray(self.outline, dtype=np.float64))
        object.__setattr__(self, 'holes', tuple(np.asarray(h, dtype=np.float64)
                                                for h in self.holes))
        for name in ('height', 'area', 'tolerance', 'visible_fraction'):
            object.__setattr__(self, name, float(getattr(self, name)))

    def exposed(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """
        Return (N,) bool: which (N, 2) world xy points [m] lie on the exposed surface.

        A point counts if it is at least margin [m] inside the outline and outside every hole.
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        out = inside_convex(self.outline, xy, margin)
        for hole in self.holes:
            out &= ~inside_convex(hole, xy, -margin)
        return out

    def to_dict(self) -> dict:
        """Return plain JSON-able values."""
        return {'name': self.name, 'owner': self.owner, 'height': self.height,
                'outline': self.outline.tolist(), 'holes': [h.tolist() for h in self.holes],
                'area': self.area, 'kind': self.kind, 'tolerance': self.tolerance,
                'visible_fraction': self.visible_fraction}

    @classmethod
    def from_dict(cls, data: dict) -> SupportSurface:
        """Build from to_dict's values."""
        return cls(data['name'], data['owner'], data['height'], data['outline'],
                   tuple(data['holes']), data['area'], data['kind'], data['tolerance'],
                   data['visible_fraction'])


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """
    Everything known about a synthetic recording.

    scene, description: which chapter-4 scene; world_frame, camera_frame: frame names;
    camera: intrinsics; camera_pose: world_T_optical (camera_depth_optical_frame in the world);
    container: the known roller container; objects: the container and every object (parts in
    the object frame, pose in the world); surfaces: every horizontal support surface;
    noise: the sensor model; materials: {name: parameters} of the materials used; recording:
    {'topic', 'frames', 'start_ns', 'period_ns', 'seed', 'resolution'}.
    """

    scene: str
    description: str
    world_frame: str
    camera_frame: str
    camera: CameraModel
    camera_pose: Pose
    container: Container
    objects: tuple
    surfaces: tuple
    noise: D435NoiseConfig
    materials: dict
    recording: dict

    def surface(self, name: str) -> SupportSurface:
        """Return the surface called name."""
        for surface in self.surfaces:
            if surface.name == name:
                return surface
        raise KeyError(name)

    def object_named(self, name: str) -> SceneObject:
        """Return the object called name."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(name)

    def optical_to_world(self, points: np.ndarray) -> np.ndarray:
        """Return (..., 3) optical-frame points [m] in the world frame."""
        matrix = self.camera_pose.matrix()
        points = np.asarray(points, dtype=np.float64)
        return points @ matrix[:3, :3].T + matrix[:3, 3]


def truth_paths(path: str | pathlib.Path) -> tuple[pathlib.Path, pathlib.Path]:
    """Return the (json, npz) paths for a bag folder, either truth file or the common stem."""
    path = pathlib.Path(path)
    name = path.name
    for suffix in ('.truth.json', '.truth.npz'):
        if name.endswith(suffix):
            name = name[:-len(suffix)]
    stem = path.with_name(name)
    return stem.with_name(name + '.truth.json'), stem.with_name(name + '.truth.npz')


def _pose_dict(pose: Pose) -> dict:
    return {'position': pose.position.tolist(), 'orientation': pose.orientation.tolist()}


def _write_npz(path: pathlib.Path, arrays: dict) -> None:
    """Write arrays as an .npz with fixed zip timestamps, so that equal data gives equal bytes."""
    with zipfile.ZipFile(path, 'w', compression=zipfile.ZIP_DEFLATED) as archive:
        for key in sorted(arrays):
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.ascontiguousarray(arrays[key]),
                                      allow_pickle=False)
            info = zipfile.ZipInfo(key + '.npy', date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, buffer.getvalue())


def save(truth: GroundTruth, stem: str | pathlib.Path) -> tuple[pathlib.Path, pathlib.Path]:
    """Write `<stem>.truth.json` and `<stem>.truth.npz`; return both paths."""
    json_path, npz_path = truth_paths(stem)
    arrays, objects = {}, []
    for obj in truth.objects:
        parts = []
        for part in obj.parts:
            key = f'{obj.name}/{part.name}'
            arrays[key + '/vertices'] = part.vertices
            arrays[key + '/triangles'] = part.triangles
            parts.append({'name': part.name, 'material': part.material, 'solid': part.solid,
                          'primitive': part.primitive, 'mesh': key})
        objects.append({'name': obj.name, 'kind': obj.kind, 'rests_on': obj.rests_on,
                        'pose': _pose_dict(obj.pose), 'parts': parts})
    container = truth.container
    document = {
        'format': 'placing_eval.sim ground truth', 'format_version': FORMAT_VERSION,
        'scene': truth.scene, 'description': truth.description,
        'world_frame': truth.world_frame, 'camera_frame': truth.camera_frame,
        'camera': truth.camera.as_dict(), 'camera_pose': _pose_dict(truth.camera_pose),
        'container': {'inner_size': list(container.inner_size),
                      'wall_height': container.wall_height,
                      'wall_thickness': container.wall_thickness,
                      'floor_thickness': container.floor_thickness},
        'objects': objects, 'surfaces': [s.to_dict() for s in truth.surfaces],
        'noise': truth.noise.as_dict(), 'materials': truth.materials,
        'recording': truth.recording,
    }
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps(document, indent=1, sort_keys=False) + '\n', 'utf-8')
    _write_npz(npz_path, arrays)
    return json_path, npz_path


def load(path: str | pathlib.Path) -> GroundTruth:
    """Read a ground truth written by save (path: either file, the bag folder or the stem)."""
    json_path, npz_path = truth_paths(path)
    try:
        document = json.loads(json_path.read_text('utf-8'))
        meshes = np.load(npz_path, allow_pickle=False)
    except (OSError, ValueError) as err:
        raise GroundTruthError(f'cannot read the ground truth at {json_path}: {err}') from err
    if document.get('format_version') != FORMAT_VERSION:
        raise GroundTruthError(f'{json_path}: format_version {document.get("format_version")}'
                               f', this reader knows {FORMAT_VERSION}')
    try:
        with meshes:
            objects = tuple(SceneObject(
                o['name'], o['kind'], Pose(**o['pose']),
                tuple(Part(p['name'], p['material'], meshes[p['mesh'] + '/vertices'],
                           meshes[p['mesh'] + '/triangles'], p['primitive'], p['solid'])
                      for p in o['parts']), o['rests_on']) for o in document['objects'])
        camera = document['camera']
        truth = GroundTruth(
            scene=document['scene'], description=document['description'],
            world_frame=document['world_frame'], camera_frame=document['camera_frame'],
            camera=CameraModel(camera['width'], camera['height'], camera['hfov_deg']),
            camera_pose=Pose(**document['camera_pose']),
            container=Container(**document['container']), objects=objects,
            surfaces=tuple(SupportSurface.from_dict(s) for s in document['surfaces']),
            noise=D435NoiseConfig(**document['noise']), materials=document['materials'],
            recording=document['recording'])
    except (KeyError, TypeError, ValueError) as err:
        raise GroundTruthError(f'{json_path}: malformed ground truth ({err})') from err
    return truth
