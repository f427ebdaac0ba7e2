# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The thesis's chapter-4 experiments as a table, and the scenes they are planned on.

Each Experiment pairs a recorded scene (a synthetic D435 bag in bags/, with its ground truth)
with an object of config/objects.yaml and the outcome the thesis reports: 'found' or 'none'.

The single-surface experiments of 4.1 ("each supporting object stands on a layer of boxes and in
this phase we force the plane extraction module to ignore the boxes") are perceived with
RegionFilterConfig.min_height = top of the box layer (from the ground truth) + LAYER_CLEARANCE:
only the supporting object's regions remain, the layer stays an obstacle. The other scenes are
perceived with the perception defaults.

Importing this module is cheap (no bag, no ground truth, no ROS, no physics engine is loaded):
a live-graph test can reuse the table and the min_height rule; perceived_scene() reads a bag
through rosbags only when called.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math
import pathlib

from msg_adapters.bags import organized_clouds
import numpy as np
from placing_common.cell import load_cell
from placing_common.resources import bags_dir, config_file
from placing_eval.sim.ground_truth import load
from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline
from scipy.spatial import ConvexHull
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient
import yaml

__all__ = ['Experiment', 'EXPERIMENTS', 'FOUND', 'NONE', 'OUTCOMES', 'LAYER_CLEARANCE',
           'BAGS_DIR', 'experiment', 'select', 'bag_path', 'load_truth', 'layer_top', 'min_height',
           'perception_config', 'read_clouds', 'perceived_scene', 'experiment_scene',
           'box_footprint', 'polygon_overlap', 'stack_footprints', 'spans_stacks',
           'PROPOSED', 'proposed_perception', 'proposed_planner']

FOUND = 'found'
NONE = 'none'
OUTCOMES = (FOUND, NONE)
# Regions this far above the top of the layer of boxes survive in the 4.1 experiments [m].
LAYER_CLEARANCE = 0.01
BAGS_DIR = bags_dir()
# A footprint overlaps a stack when they share more than this area [m^2] (1 cm^2).
_OVERLAP_AREA = 1e-4


@dataclass(frozen=True)
class Experiment:
    """
    One chapter-4 experiment.

    section: the thesis section ('4.1.1'); scene: the bag's name under bags/; object_name: a
    catalog name (config/objects.yaml); expected: FOUND or NONE, the thesis's outcome;
    single_surface: a 4.1 experiment (the layer of boxes is ignored by plane extraction);
    in_thesis: False for a pair added here (the thesis shows no placement for it);
    note: what the thesis says.
    """

    section: str
    scene: str
    object_name: str
    expected: str
    single_surface: bool = False
    in_thesis: bool = True
    note: str = ''

    def __post_init__(self) -> None:
        """Validate the outcome."""
        if self.expected not in OUTCOMES:
            raise ValueError(f'expected must be one of {OUTCOMES}, got {self.expected!r}')

    @property
    def name(self) -> str:
        """Return '<scene>/<object>'."""
        return f'{self.scene}/{self.object_name}'

    @property
    def expect_found(self) -> bool:
        """Return True when the thesis found a placement."""
        return self.expected == FOUND


EXPERIMENTS = (
    Experiment('4.1.1', 'toolbox', 'small_box', FOUND, True,
               note='toolbox top 15 x 40 cm, sloped sides; small box 8 x 19 cm'),
    Experiment('4.1.2', 'cans', 'box_26x20', FOUND, True,
               note='24 cans in film, top about 38 x 29 cm, lids r = 2.5 cm'),
    Experiment('4.1.3', 'pet_food', 'box_26x20', NONE, True,
               note="the bag's curved sides give no support for a 26 x 20.5 cm footprint"),
    Experiment('4.1.3', 'pet_food', 'box_26x16', FOUND, True,
               note='the 26 x 16 cm box fits on the flat part of the bag'),
    Experiment('4.1.4', 'water_bottles', 'box_26x20', FOUND, True,
               note='found although the transparent film is barely seen'),
    Experiment('4.2.1', 'boxes', 'water_bottles', FOUND,
               note='two layers of boxes; the lowest layer is chosen'),
    Experiment('4.2.1', 'boxes', 'box_26x20', FOUND,
               note='two layers of boxes; the lowest layer is chosen'),
    Experiment('4.2.1', 'boxes', 'can_package', FOUND,
               note='two layers of boxes; the lowest layer is chosen'),
    Experiment('4.2.2', 'semi_filled', 'water_bottles', FOUND,
               note='two can stacks at different heights, the bag and a carton box'),
    Experiment('4.2.2', 'semi_filled', 'box_26x20', FOUND,
               note='never placed across the two stacks of cans'),
    Experiment('4.2.2', 'semi_filled', 'can_package', NONE,
               note='no placement is found for the cans'),
    Experiment('4.2.3', 'clutter', 'box_26x20', FOUND,
               note='"it is still possible to find a placement for the box" (Table 4.24); '
               'the box of 4.2 is the 26 x 20.5 cm one'),
    Experiment('4.2.3', 'clutter', 'box_26x16', FOUND, in_thesis=False,
               note='added: the thesis shows plane extraction and one box in this scene'),
)

# Parameter changes proposed by the chapter-4 evaluation (bench_chapter4 and physics, option
# --proposed): {'<perception|planner>.<section>.<field>': value}. Evidence: the cans' film
# (4.1.2) glints 5-8 mm above the lids the region is fitted to, and the obstacle boxes round
# heights up to the next 1 cm, so obstacle tops reach 1.3-1.8 cm above the region; with the
# default 1 cm contact slab every placement on the lids collided (0 of 5 runs found one).
PROPOSED = {
    'planner.placement.contact_tolerance': 0.02,
}


def proposed_perception(base=None):
    """Return base (PerceptionConfig; None = defaults) with the PROPOSED perception values."""
    config = base if base is not None else PerceptionConfig()
    for key, value in PROPOSED.items():
        owner, section, name = key.split('.')
        if owner == 'perception':
            config = replace(config, **{section: replace(getattr(config, section),
                                                         **{name: value})})
    return config


def proposed_planner(config):
    """Return a PlannerConfig with the PROPOSED planner values."""
    for key, value in PROPOSED.items():
        owner, section, name = key.split('.')
        if owner == 'planner':
            config = replace(config, **{section: replace(getattr(config, section),
                                                         **{name: value})})
    return config


def experiment(name: str) -> Experiment:
    """Return the experiment called '<scene>/<object>'; KeyError when there is none."""
    for entry in EXPERIMENTS:
        if entry.name == name:
            return entry
    raise KeyError(f'no experiment {name!r}; known: {[e.name for e in EXPERIMENTS]}')


def select(names: str = '') -> list:
    """Return the experiments named in a comma-separated '<scene>/<object>' list ('': all)."""
    chosen = [experiment(name.strip()) for name in names.split(',') if name.strip()]
    return chosen or list(EXPERIMENTS)


def bag_path(scene: str) -> pathlib.Path:
    """Return the bag folder of a scene (bags/<scene>)."""
    return BAGS_DIR / scene


def load_truth(scene: str):
    """Return the scene's placing_eval.sim.ground_truth.GroundTruth."""
    return load(bag_path(scene))


def layer_top(truth) -> float:
    """
    Return the top of the layer of boxes [m]: the highest point of the objects on the floor.

    The objects resting directly on the container form the layer (4.1: four carton boxes).
    """
    tops = [obj.z_range()[1] for obj in truth.objects
            if obj.kind != 'container' and obj.rests_on == 'container']
    if not tops:
        raise ValueError(f'scene {truth.scene}: nothing rests on the container floor')
    return float(max(tops))


def min_height(entry: Experiment, truth=None) -> float:
    """
    Return the RegionFilterConfig.min_height of an experiment [m].

    4.1: the layer's top + LAYER_CLEARANCE; otherwise -inf (no region dropped). truth: the
    scene's ground truth (loaded when None and needed).
    """
    if not entry.single_surface:
        return -math.inf
    truth = truth if truth is not None else load_truth(entry.scene)
    return layer_top(truth) + LAYER_CLEARANCE


def perception_config(entry: Experiment, base=None, truth=None):
    """Return base (PerceptionConfig; None = defaults) with the experiment's min_height."""
    base = base if base is not None else PerceptionConfig()
    return replace(base, regions=replace(base.regions, min_height=min_height(entry, truth)))


def read_clouds(bag: str | pathlib.Path, limit: int | None = None):
    """
    Yield the organized clouds of a bag's PointCloud2 topic, at most limit.

    Each is a msg_adapters.pointcloud.OrganizedCloud: xyz (H, W, 3) float32 in the optical
    frame [m], valid (H, W) bool, frame_id, stamp_ns.
    """
    yield from organized_clouds(bag, limit)


def perceived_scene(bag: str | pathlib.Path, config=None, cell=None):
    """
    Return the Scene of a bag's last frame, all frames fed through one pipeline.

    bag: a bag folder or a scene name under bags/; config: PerceptionConfig (None: defaults);
    cell: placing_common.cell.Cell (None: config/cell.yaml). The temporal filter is warm by the
    last frame. Raises ValueError when the bag holds no cloud.
    """
    path = pathlib.Path(bag)
    if not path.exists() and (BAGS_DIR / str(bag)).exists():
        path = BAGS_DIR / str(bag)
    pipeline = PerceptionPipeline(config, cell if cell is not None else load_cell())
    result = None
    for cloud in read_clouds(path):
        result = pipeline.process(cloud.xyz, cloud.valid, cloud.stamp_ns, cloud.frame_id)
    if result is None:
        raise ValueError(f'{path} holds no PointCloud2 message')
    return result.scene


def experiment_scene(entry: Experiment, base=None, cell=None, truth=None):
    """Return the perceived Scene of an experiment (its min_height rule applied to base)."""
    return perceived_scene(bag_path(entry.scene), perception_config(entry, base, truth), cell)


def box_footprint(size, world_T_object: np.ndarray) -> np.ndarray:
    """
    Return the (4, 2) counter-clockwise world xy corners of a box's bottom face [m].

    size: (3,) box edges [m] in the object frame (centre of the box); world_T_object: (4, 4)
    with the object upright (its z axis up).
    """
    half = np.asarray(size, dtype=np.float64) / 2
    corners = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1]]) * half
    world = corners @ np.asarray(world_T_object)[:3, :3].T + np.asarray(world_T_object)[:3, 3]
    return _counter_clockwise(world[:, :2])


def _counter_clockwise(polygon: np.ndarray) -> np.ndarray:
    ring = orient(Polygon(polygon), sign=1.0).exterior.coords
    return np.asarray(ring, dtype=np.float64)[:-1]


def polygon_overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Return the area [m^2] shared by two polygons (K, 2) [m]."""
    return float(Polygon(np.asarray(a, np.float64)).intersection(
        Polygon(np.asarray(b, np.float64))).area)


def stack_footprints(truth, kind: str = 'can_package') -> dict[str, np.ndarray]:
    """
    Return {base object name: (K, 2) convex xy hull [m]} of each stack of kind objects.

    A stack is an object of that kind on the container with everything resting on it.
    """
    by_name = {obj.name: obj for obj in truth.objects}

    def base_of(obj):
        while obj.rests_on in by_name and by_name[obj.rests_on].kind == kind:
            obj = by_name[obj.rests_on]
        return obj.name

    points: dict[str, list] = {}
    for obj in truth.objects:
        if obj.kind == kind:
            points.setdefault(base_of(obj), []).append(
                obj.all_world_vertices(solid_only=True)[:, :2])
    out = {}
    for name, chunks in points.items():
        xy = np.vstack(chunks)
        out[name] = xy[ConvexHull(xy).vertices]
    return out


def spans_stacks(footprint: np.ndarray, stacks: dict, min_area: float = _OVERLAP_AREA) -> bool:
    """Return True when a footprint (K, 2) overlaps two or more stack footprints."""
    touched = sum(polygon_overlap(footprint, hull) > min_area for hull in stacks.values())
    return touched >= 2


def rollout_planner_file(path: pathlib.Path, rollouts: int,
                         source: pathlib.Path | None = None) -> pathlib.Path:
    """
    Write a copy of a planner file in rollout mode (rollout_budget = rollouts) to path.

    source: the planner file to copy (None: the package's config/planner.yaml). The search
    then checks that many placements whatever the machine's load, so the same seed, scene and
    request give the same placements (demo, end-to-end test). Returns path.
    """
    with open(source or config_file('planner.yaml'), encoding='utf-8') as stream:
        settings = yaml.safe_load(stream)
    settings['planner']['rollout_budget'] = int(rollouts)
    path = pathlib.Path(path)
    path.write_text(yaml.safe_dump(settings, sort_keys=False), encoding='utf-8')
    return path


def add_experiment_arguments(parser) -> None:
    """Add --pairs, --proposed, --cell-file and --planner-file to an argparse parser."""
    parser.add_argument('--pairs', default='', help="comma-separated '<scene>/<object>'")
    parser.add_argument('--proposed', action='store_true',
                        help='apply the proposed parameter changes (experiments.PROPOSED)')
    parser.add_argument('--cell-file', default=None,
                        help='cell file (default: config/cell.yaml; config/cell_panda.yaml '
                        'with --planner-file config/planner_panda.yaml for the Panda cell)')
    parser.add_argument('--planner-file', default=None,
                        help='planner file of the cell (default: config/planner.yaml)')
