# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Stage timings of the perception pipeline on a synthetic 1280 x 720 frame.

Run: python -m placing_perception.bench_quick [--frames N] [--seed S] [--baseline]
Prints the median and the 90th percentile per stage over N frames (after two warm-up frames),
and what the last frame found; --baseline times the Open3D baseline instead.
"""

from __future__ import annotations

import argparse

import numpy as np
from placing_common.cell import Cell
from placing_perception.pipeline import PerceptionPipeline, STAGES
from placing_perception.synthetic import add_depth_noise, CameraModel, cluttered_scene, render

__all__ = ['main', 'synthetic_frames']


def synthetic_frames(count: int, rng: np.random.Generator, camera: CameraModel | None = None,
                     cell: Cell | None = None) -> list[np.ndarray]:
    """Return count noisy (H, W, 3) float32 frames of cluttered_scene() in the optical frame."""
    camera = camera if camera is not None else CameraModel()
    cell = cell if cell is not None else Cell()
    clean = render(camera, cell.camera_pose, cluttered_scene())
    return [add_depth_noise(clean, camera, rng) for _ in range(count)]


def main(argv=None) -> int:
    """Run the benchmark and print a table."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--frames', type=int, default=30)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--baseline', action='store_true', help='time the Open3D baseline')
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    frames = synthetic_frames(min(args.frames, 8), rng)
    stages = STAGES
    if args.baseline:
        from placing_perception.baseline_open3d import BASELINE_STAGES, BaselineOpen3D
        pipeline = BaselineOpen3D(rng=np.random.default_rng(args.seed))
        stages = BASELINE_STAGES
    else:
        pipeline = PerceptionPipeline()
    for frame in frames[:2]:
        pipeline.process(frame)
    rows = []
    result = None
    for index in range(args.frames):
        frame = frames[index % len(frames)]
        result = pipeline.process(frame)
        rows.append([result.timings_ms[name] for name in stages + ('total',)])
    table = np.array(rows)
    kind = 'Open3D baseline' if args.baseline else \
        f'decimation {pipeline.config.decimation.factor}'
    print(f'{args.frames} frames of {frames[0].shape[1]} x {frames[0].shape[0]}, {kind}')
    print(f'{"stage":<10} {"median ms":>10} {"p90 ms":>8}')
    for column, name in enumerate(stages + ('total',)):
        print(f'{name:<10} {np.median(table[:, column]):>10.3f} '
              f'{np.percentile(table[:, column], 90):>8.3f}')
    scene = result.scene
    print(f'points in volume {result.points_in_volume}, obstacle boxes '
          f'{len(scene.obstacle_centers)}, candidates {len(result.candidates)}, '
          f'regions {len(scene.regions)}')
    for region in scene.regions:
        print(f'  region {region.id}: height {region.height:.3f} m, area {region.area:.4f} m^2,'
              f' tilt {region.tilt:.3f} rad, curvature {region.curvature:.4f}, '
              f'{len(region.point_indices)} points')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
