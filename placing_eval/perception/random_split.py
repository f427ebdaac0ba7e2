# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The randomized scenes of placing_eval.sim.random_scenes, rendered and scored at run time."""

from __future__ import annotations

import numpy as np
from placing_eval.perception.scoring import pool_figures, score_scene, strict_figures
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.noise import calibrated_config
from placing_eval.sim.random_scenes import random_scene, scene_cell
from placing_eval.sim.render import D435Simulator, SceneRenderer
from placing_eval.sim.truth_builder import compute_ground_truth
from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline

__all__ = ['evaluate_random', 'render_setup', 'run_frames']


def render_setup(split: str, index: int, width: int, height: int, frames: int, seed: int
                 ) -> tuple:
    """
    Return (scene, renderer, truth) of one randomized scene at width x height.

    The renderer ray-casts the scene once (noise-free camera model: the calibrated D435's at
    1x); the truth records frames and seed as its recording's.
    """
    scene = random_scene(split, index)
    camera = CameraModel(width, height)
    renderer = SceneRenderer(scene.model, camera, scene.camera_pose, calibrated_config(1.0))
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
    simulator = D435Simulator(renderer, np.random.default_rng([int(seed), scene.seed]),
                              calibrated_config(scale))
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
    config, split, index, width, height, scales, frames, seed = task
    scene, renderer, truth = render_setup(split, index, width, height, frames, seed)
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
