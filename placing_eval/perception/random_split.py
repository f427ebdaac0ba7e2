# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The randomized scenes of placing_eval.sim.random_scenes, rendered and scored at run time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_eval.perception.scoring import pool_figures, score_scene, strict_figures
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.errors import SimConfigError
from placing_eval.sim.noise import CALIBRATED, calibrated_config, min_depth
from placing_eval.sim.random_scenes import (CAMERA_HEIGHTS, check_camera_heights, random_scene,
                                            scene_cell)
from placing_eval.sim.render import D435Simulator, SceneRenderer
from placing_eval.sim.truth_builder import compute_ground_truth
from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline

__all__ = ['SceneGeometry', 'DEPTH_HFOV', 'COLOUR_HFOV', 'evaluate_random', 'render_setup',
           'run_frames']

DEPTH_HFOV = 87.0  # [deg] the D435's depth imagers (datasheet 87 +- 3)
COLOUR_HFOV = 69.0  # [deg] its colour camera (datasheet 69 +- 1): a depth stream aligned to it


@dataclass(frozen=True)
class SceneGeometry:
    """
    How the randomized scenes are seen.

    camera_heights: (low, high) range of the camera's height above the floor [m] (default the
    split's 0.5-1.2; at least 0.35); hfov_deg: the depth image's horizontal field of view
    [deg]: DEPTH_HFOV for the depth imagers' own stream, COLOUR_HFOV for a stream aligned to
    the colour camera (its focal length is the colour camera's, 1.4x the depth imagers'; the
    Min-Z stays the depth imagers').
    """

    camera_heights: tuple = CAMERA_HEIGHTS
    hfov_deg: float = DEPTH_HFOV

    def __post_init__(self) -> None:
        object.__setattr__(self, 'camera_heights', check_camera_heights(self.camera_heights))
        if not 30.0 <= float(self.hfov_deg) <= 120.0:
            raise SimConfigError(f'hfov_deg must be in [30, 120] deg, got {self.hfov_deg!r}')
        object.__setattr__(self, 'hfov_deg', float(self.hfov_deg))

    @property
    def default(self) -> bool:
        """Say whether this is the split's own geometry (the figures the README reports)."""
        return self == SceneGeometry()

    def label(self) -> str:
        """Return '' for the default, else e.g. 'camera 0.40-0.56 m, 69 deg'."""
        if self.default:
            return ''
        low, high = self.camera_heights
        return f'camera {low:.2f}-{high:.2f} m, {self.hfov_deg:g} deg'

    def noise(self, width: int, height: int, scale: float):
        """Return the calibrated noise at scale with the depth imagers' Min-Z at this width."""
        if self.hfov_deg == DEPTH_HFOV:
            return calibrated_config(scale)
        imagers = CameraModel(width, height, DEPTH_HFOV)
        return calibrated_config(scale, min_z=min_depth(imagers.fx, CALIBRATED))


def render_setup(split: str, index: int, width: int, height: int, frames: int, seed: int,
                 geometry: SceneGeometry | None = None) -> tuple:
    """
    Return (scene, renderer, truth) of one randomized scene at width x height.

    The renderer ray-casts the scene once (noise-free camera model: the calibrated D435's at
    1x); the truth records frames and seed as its recording's. geometry: camera heights and
    field of view (None: the split's own).
    """
    geometry = geometry if geometry is not None else SceneGeometry()
    scene = random_scene(split, index, geometry.camera_heights)
    camera = CameraModel(width, height, geometry.hfov_deg)
    renderer = SceneRenderer(scene.model, camera, scene.camera_pose,
                             geometry.noise(width, height, 1.0))
    truth = compute_ground_truth(scene.model, renderer, scene_cell(scene),
                                 {'frames': frames, 'seed': seed,
                                  'resolution': f'{width}x{height}'})
    return scene, renderer, truth


def run_frames(config: PerceptionConfig, scene, renderer, scale: float, frames: int,
               seed: int) -> tuple:
    """
    Run frames noisy frames (the calibrated D435 model's RMS times scale) through a fresh pipeline.

    Return (the last PerceptionResult, per-frame total times [ms], (H, W) bool pixels valid
    in some frame).
    """
    noise = calibrated_config(scale, min_z=renderer.config.min_z)
    simulator = D435Simulator(renderer, np.random.default_rng([int(seed), scene.seed]), noise)
    pipeline = PerceptionPipeline(config, scene_cell(scene))
    result, measured, totals = None, None, []
    for _ in range(int(frames)):
        frame = simulator.next_frame()
        result = pipeline.process(frame.xyz, frame.valid)
        totals.append(result.timings_ms['total'])
        measured = frame.valid.copy() if measured is None else measured | frame.valid
    return result, totals, measured


def _random_scene_items(task) -> list:
    """Score one randomized scene at every noise scale: [(scale, figures), ...]."""
    config, split, index, width, height, scales, frames, seed, geometry = task
    scene, renderer, truth = render_setup(split, index, width, height, frames, seed, geometry)
    prepared, out = {}, []
    for scale in scales:
        result, totals, measured = run_frames(config, scene, renderer, scale, frames, seed)
        score = score_scene(truth, result.scene, None, config.volume, int(frames),
                            float(np.median(totals)), measured, prepared)
        item = strict_figures(score, result.scene, truth, must_not=scene.must_not,
                              prepared=prepared)
        item['scene'] = scene.name
        item['pipeline_ms'] = float(np.median(totals))
        out.append((scale, item))
    return out


def evaluate_random(config: PerceptionConfig, split: str = 'test', count: int = 50,
                    width: int = 848, height: int = 480, scales=(1.0,), frames: int = 2,
                    seed: int = 0, jobs: int = 1, geometry: SceneGeometry | None = None
                    ) -> dict:
    """
    Render count scenes of a placing_eval.sim.random_scenes split at run time and score them.

    Each scene is ray-cast once; per noise scale (the calibrated D435 model's RMS times scale)
    frames frames go through a fresh pipeline and the last one is scored. jobs: worker
    processes; geometry: camera heights and field of view (None: the split's own). Return
    {scale: (pooled figures, per-scene figures)}.
    """
    tasks = [(config, split, index, width, height, tuple(scales), frames, seed, geometry)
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
