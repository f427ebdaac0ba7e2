# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Randomized scenes, distinct from the thesis's seven: a second source to tune and test on.

    python -m placing_eval.sim.random_scenes [--split dev|test] [--count 5]   (prints the scenes)

A scene is drawn from one seed: a roller container (inner 0.45-0.75 x 0.55-0.85 m, walls above
everything) or an open table (0.6-1.0 x 0.5-0.8 m with a 5 mm rim: the pipeline crops to the
rim's footprint), 3-7 objects placed without overlap by rejection sampling: carton boxes
(4-25 cm tall), boxes stacked on a box (inside its top) or partly covering it (offset over its
edge), standing cylinders (cans, lids: a flat circular top), lying cylinders (curved),
spheres, planks tilted 8-16 degrees (one edge on the floor) and soft bags with bumpy tops.
The camera looks down from 0.5-1.2 m above the floor (CAMERA_HEIGHTS; another range can be
asked for) and at least 0.3 m above the highest object, with tilts of up to 8 degrees and a
random yaw.

Truth: the scene's SurfaceSpecs (box tops and can tops 'solid', bag tops 'soft', the floor),
MUST_NOT_KINDS name the objects whose surfaces must never become regions (spheres, lying
cylinders, tilted planks); placing_eval.sim.truth_builder and placing_eval.perception.evaluate
derive the visible, unoccluded part of every surface and the visible free floor from the
camera's rays.

Splits: seed = SPLIT_SEEDS[split] + index; dev starts at 100000, test at 900000, so the two
never share a scene. Tune on dev; report on test. Frames are rendered at run time
(render_sequence), never stored.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import math

import numpy as np
from placing_common.cell import Cell, Container
from placing_common.geometry import Pose
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.errors import SceneBuildError
from placing_eval.sim.meshes import box_mesh, cylinder_mesh
from placing_eval.sim.model import Part, SceneModel, SceneObject, SurfaceSpec
from placing_eval.sim.noise import D435NoiseConfig
from placing_eval.sim.objects import (ball, carton_box, circle, container_parts, LocalSurface,
                                      ObjectDesign, pet_food_bag, rectangle)
from placing_eval.sim.render import D435Simulator, SceneRenderer
from placing_eval.sim.scenes import convex_overlap, footprint
from placing_eval.sim.truth_builder import compute_ground_truth
from scipy.spatial.transform import Rotation

__all__ = ['RandomScene', 'SPLIT_SEEDS', 'SPLIT_SIZE', 'MUST_NOT_KINDS', 'CAMERA_HEIGHTS',
           'check_camera_heights', 'random_scene', 'split_scenes', 'render_sequence', 'scene_cell']

SPLIT_SEEDS = {'dev': 100_000, 'test': 900_000}
SPLIT_SIZE = 50
MUST_NOT_KINDS = ('ball', 'lying_cylinder', 'plank')
CAMERA_HEIGHTS = (0.5, 1.2)  # [m] the camera's height above the floor, drawn uniformly
_CLEARANCE = 0.3  # [m] the camera stays this far above every object
_LOWEST_CAMERA = 0.35  # [m] below it no object fits under the clearance
_TOLERANCE = 1e-4  # [m] slack for touching objects and walls
_BASE_ORIENTATION = (0.7071067811865476, 0.7071067811865476, 0.0, 0.0)  # optical z = -world z


@dataclass(frozen=True, eq=False)
class RandomScene:
    """
    One randomized scene.

    name: '<split>_<index>'; seed: its seed; kind: 'container' or 'table'; model: the
    SceneModel (objects and designed surfaces); container: the container or table (its floor
    top at z = 0); camera_pose: world_T_optical; must_not: names of the objects whose surfaces
    must not become regions.
    """

    name: str
    seed: int
    kind: str
    model: SceneModel
    container: Container
    camera_pose: Pose
    must_not: tuple


class _Assembler:
    """Places objects with arbitrary poses inside the footprint, without overlaps."""

    def __init__(self, name: str, container: Container, open_top: bool) -> None:
        self.name, self.container, self.open_top = name, container, open_top
        self.objects = [SceneObject('container', 'container', Pose(),
                                    container_parts(container))]
        self.surfaces = [SurfaceSpec('container/floor', 'container', 0.0,
                                     rectangle(*container.inner_size))]

    def top(self, name: str) -> float:
        obj = next(o for o in self.objects if o.name == name)
        return obj.z_range()[1]

    def place(self, name: str, design: ObjectDesign, pose: Pose, on: str = 'container',
              max_top: float = math.inf) -> SceneObject:
        obj = SceneObject(name, design.kind, pose, design.parts, rests_on=on)
        hull = footprint(obj)
        if not np.all(self.container.contains_xy(hull, margin=-_TOLERANCE)):
            raise SceneBuildError(f'{name} does not fit inside')
        low, high = obj.z_range()
        if high > max_top or (not self.open_top and high > self.container.wall_height):
            raise SceneBuildError(f'{name} is too tall')
        for other in self.objects[1:]:
            other_low, other_high = other.z_range()
            if other_high <= low + _TOLERANCE or other_low >= high - _TOLERANCE:
                continue
            if convex_overlap(hull, footprint(other)):
                raise SceneBuildError(f'{name} overlaps {other.name}')
        self.objects.append(obj)
        matrix = pose.matrix()
        for surface in design.surfaces:
            outline = surface.outline @ matrix[:2, :2].T + matrix[:2, 3]
            self.surfaces.append(SurfaceSpec(f'{name}/{surface.suffix}', name,
                                             pose.position[2] + surface.height, outline,
                                             surface.kind))
        return obj


def _standing_cylinder(radius: float, height: float) -> ObjectDesign:
    vertices, triangles = cylinder_mesh(radius, height, 'z', 28)
    vertices = vertices + [0.0, 0.0, height / 2]
    part = Part('can', 'aluminium', vertices, triangles,
                {'type': 'cylinder', 'center': [0.0, 0.0, height / 2], 'radius': radius,
                 'length': height, 'axis': 'z'})
    # the outline stays inside the meshed 28-gon
    top = LocalSurface('top', height, circle(radius * 0.99, sides=20))
    return ObjectDesign('cylinder', (part,), (top,))


def _lying_cylinder(radius: float, length: float) -> ObjectDesign:
    vertices, triangles = cylinder_mesh(radius, length, 'x', 28)
    vertices = vertices + [0.0, 0.0, radius]
    part = Part('can', 'aluminium', vertices, triangles,
                {'type': 'cylinder', 'center': [0.0, 0.0, radius], 'radius': radius,
                 'length': length, 'axis': 'x'})
    return ObjectDesign('lying_cylinder', (part,))


def _plank(size: tuple) -> ObjectDesign:
    vertices, triangles = box_mesh(tuple(size))
    part = Part('plank', 'cardboard_dark', vertices, triangles,
                {'type': 'box', 'center': [0.0, 0.0, size[2] / 2],
                 'size': [float(s) for s in size]})
    return ObjectDesign('plank', (part,))


def _tilted_pose(x: float, y: float, yaw: float, pitch: float, length: float) -> Pose:
    """Pose of a plank of length [m] pitched by pitch [rad] with its low edge on z = 0."""
    rotation = Rotation.from_euler('z', yaw) * Rotation.from_euler('y', pitch)
    return Pose([x, y, length / 2 * math.sin(pitch)], rotation.as_quat())


def _camera_pose(rng: np.random.Generator, height: float) -> Pose:
    tilt = Rotation.from_euler('xy', np.clip(rng.normal(0.0, 0.06, 2), -0.14, 0.14))
    yaw = Rotation.from_euler('z', rng.uniform(-math.pi, math.pi))
    base = Rotation.from_quat(_BASE_ORIENTATION)
    offset = rng.uniform(-0.05, 0.05, 2)
    return Pose([offset[0], offset[1], height], (yaw * tilt * base).as_quat())


def _draw_object(rng, scene: _Assembler, name: str, max_top: float) -> None:
    sx, sy = scene.container.inner_size
    kind = rng.choice(['box', 'box', 'stacked', 'covering', 'cylinder', 'lying', 'sphere',
                       'plank', 'bag'])
    x, y = rng.uniform(-sx / 2, sx / 2), rng.uniform(-sy / 2, sy / 2)
    yaw = rng.uniform(-math.pi, math.pi)
    boxes = [o for o in scene.objects if o.kind == 'carton_box' and o.rests_on == 'container']
    if kind in ('stacked', 'covering') and boxes:
        base = boxes[int(rng.integers(len(boxes)))]
        size = np.array(base.parts[0].primitive['size'])
        if kind == 'stacked':
            top = (rng.uniform(0.4, 0.8) * size[0], rng.uniform(0.4, 0.8) * size[1],
                   rng.uniform(0.03, 0.12))
            shift = (size[:2] - top[:2]) / 2 * rng.uniform(-0.9, 0.9, 2)
        else:
            top = (rng.uniform(0.6, 1.0) * size[0], rng.uniform(0.3, 0.6) * size[1],
                   rng.uniform(0.03, 0.12))
            shift = np.array([0.0, rng.choice([-1.0, 1.0]) * size[1] * rng.uniform(0.3, 0.5)])
        matrix = base.pose.matrix()
        centre = matrix[:2, 3] + matrix[:2, :2] @ shift
        base_yaw = math.atan2(matrix[1, 0], matrix[0, 0])
        z = scene.top(base.name)
        scene.place(name, carton_box(top, str(rng.choice(['cardboard', 'cardboard_dark']))),
                    Pose.from_xyz_yaw([centre[0], centre[1], z], base_yaw), on=base.name,
                    max_top=max_top)
        return
    if kind in ('box', 'stacked', 'covering'):
        size = (rng.uniform(0.10, 0.32), rng.uniform(0.10, 0.32), rng.uniform(0.04, 0.25))
        design = carton_box(size, str(rng.choice(['cardboard', 'cardboard_dark'])))
    elif kind == 'cylinder':
        design = _standing_cylinder(rng.uniform(0.03, 0.06), rng.uniform(0.05, 0.16))
    elif kind == 'lying':
        design = _lying_cylinder(rng.uniform(0.03, 0.05), rng.uniform(0.10, 0.22))
    elif kind == 'sphere':
        design = ball(rng.uniform(0.03, 0.08))
    elif kind == 'plank':
        length = rng.uniform(0.22, 0.40)
        design = _plank((length, rng.uniform(0.08, 0.15), rng.uniform(0.012, 0.02)))
        pitch = math.radians(rng.uniform(8.0, 16.0))
        scene.place(name, design, _tilted_pose(x, y, yaw, pitch, length), max_top=max_top)
        return
    else:
        width = rng.uniform(0.20, 0.30)
        length = rng.uniform(width + 0.02, 0.44)
        design = pet_food_bag(rng, (length, width), rng.uniform(0.06, 0.10),
                              (length - 0.08, width - 0.09), rng.uniform(0.002, 0.004))
    scene.place(name, design, Pose.from_xyz_yaw([x, y, 0.0], yaw), max_top=max_top)


def check_camera_heights(camera_heights) -> tuple[float, float]:
    """Return (low, high) [m] of a camera height range, or raise SceneBuildError."""
    try:
        low, high = (float(v) for v in camera_heights)
    except (TypeError, ValueError):
        raise SceneBuildError('camera_heights must be two numbers (low, high) in metres, got '
                              f'{camera_heights!r}') from None
    if not _LOWEST_CAMERA <= low <= high <= 3.0:
        raise SceneBuildError(f'camera_heights must satisfy {_LOWEST_CAMERA} <= low <= high '
                              f'<= 3.0 m, got ({low:g}, {high:g})')
    return low, high


def random_scene(split: str, index: int, camera_heights=CAMERA_HEIGHTS) -> RandomScene:
    """
    Return scene number index (0 ..) of split ('dev' or 'test').

    camera_heights: (low, high) range of the camera's height above the floor [m]. The seed
    fixes the container and the sequence of draws; an object whose top would come within 0.3 m
    of the camera is drawn again, so a lower range gives lower objects.
    """
    if split not in SPLIT_SEEDS:
        raise SceneBuildError(f'unknown split {split!r}; known: {", ".join(SPLIT_SEEDS)}')
    if int(index) < 0:
        raise SceneBuildError(f'index must be >= 0, got {index}')
    low, high = check_camera_heights(camera_heights)
    seed = SPLIT_SEEDS[split] + int(index)
    rng = np.random.default_rng(seed)
    kind = 'table' if rng.random() < 0.35 else 'container'
    if kind == 'table':
        container = Container(inner_size=(rng.uniform(0.6, 1.0), rng.uniform(0.5, 0.8)),
                              wall_height=0.005, wall_thickness=0.02, floor_thickness=0.03)
    else:
        container = Container(inner_size=(rng.uniform(0.45, 0.75), rng.uniform(0.55, 0.85)),
                              wall_height=rng.uniform(0.30, 0.45))
    height = rng.uniform(low, high)
    max_top = min(height - _CLEARANCE, 0.40)
    scene = _Assembler(f'{split}_{index}', container, open_top=kind == 'table')
    wanted = int(rng.integers(3, 8))
    placed = 0
    for attempt in range(60):
        if placed >= wanted:
            break
        try:
            _draw_object(rng, scene, f'obj{placed}', max_top)
            placed += 1
        except SceneBuildError:
            continue
    model = SceneModel(scene.name, f'randomized {kind} scene, seed {seed}', tuple(scene.objects),
                       tuple(scene.surfaces))
    must_not = tuple(o.name for o in scene.objects if o.kind in MUST_NOT_KINDS)
    return RandomScene(scene.name, seed, kind, model, container, _camera_pose(rng, height),
                       must_not)


def split_scenes(split: str, count: int = SPLIT_SIZE, camera_heights=CAMERA_HEIGHTS) -> list:
    """Return the first count scenes of a split (camera_heights: as random_scene's)."""
    return [random_scene(split, index, camera_heights) for index in range(int(count))]


def scene_cell(scene: RandomScene) -> Cell:
    """Return the Cell of a randomized scene (its container and camera pose)."""
    return Cell(container=scene.container, camera_pose=scene.camera_pose)


def render_sequence(scene: RandomScene, camera: CameraModel, noise: D435NoiseConfig,
                    frames: int, seed: int = 0):
    """
    Render frames of a scene at run time; return (GroundTruth, [Frame, ...]).

    seed draws the sensor noise (with the scene's seed), frames: how many.
    """
    renderer = SceneRenderer(scene.model, camera, scene.camera_pose, noise)
    simulator = D435Simulator(renderer, np.random.default_rng([int(seed), scene.seed]))
    out = [simulator.next_frame() for _ in range(int(frames))]
    recording = {'frames': int(frames), 'seed': int(seed),
                 'resolution': f'{camera.width}x{camera.height}', 'split_seed': scene.seed}
    truth = compute_ground_truth(scene.model, renderer, scene_cell(scene), recording)
    return truth, out


def main(argv=None) -> int:
    """Print a split's scenes (objects, camera height)."""
    parser = argparse.ArgumentParser(prog='python -m placing_eval.sim.random_scenes')
    parser.add_argument('--split', default='dev', choices=sorted(SPLIT_SEEDS))
    parser.add_argument('--count', type=int, default=5)
    parser.add_argument('--camera-heights', type=float, nargs=2, default=CAMERA_HEIGHTS,
                        metavar=('LOW', 'HIGH'),
                        help='range of the camera height above the floor [m] (default 0.5 1.2)')
    args = parser.parse_args(argv)
    try:
        scenes = split_scenes(args.split, args.count, args.camera_heights)
    except SceneBuildError as err:
        parser.error(str(err))
    for scene in scenes:
        kinds = [o.kind for o in scene.model.objects[1:]]
        print(f'{scene.name:10s} seed {scene.seed} {scene.kind:9s} camera '
              f'{scene.camera_pose.position[2]:.2f} m  {", ".join(kinds)}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
