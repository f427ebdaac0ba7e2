# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
theta_max from the sensor model: normal tilt on a flat, noisy surface (thesis figure 3.10).

A D435 (placing_eval.sim.synthetic) looks straight at a plane at the working depth; each frame
gets the stereo noise RMS(z) = z^2 * subpixel / (f_px * baseline), spatially correlated, rounded
to 1 mm; frames go through the same decimation, temporal filter and normal estimation as the
pipeline; the tilt of every valid normal from the plane's normal is collected. The thesis took
the 99th percentile of that distribution as HoPE's theta_max (0.531 rad for its set-up).

Run: python -m placing_eval.perception.calibration [--depth 0.85] [--frames 10] [--seed 0]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field

import numpy as np
from placing_common.geometry import Pose
from placing_eval.sim.synthetic import add_depth_noise, CameraModel, render, SyntheticScene
from placing_perception.decimation import decimate_xyz, DecimationConfig
from placing_perception.normals import estimate_normals, NormalConfig
from placing_perception.temporal_filter import TemporalFilter, TemporalFilterConfig
from placing_perception.validation import check_int, check_number

__all__ = ['TiltCalibrationConfig', 'TiltDistribution', 'normal_tilt_distribution', 'main']


@dataclass(frozen=True)
class TiltCalibrationConfig:
    """
    Simulation settings.

    depth: distance of the plane [m]; frames: frames through the temporal filter before the
    normals are taken (1 = a single raw frame); correlation_px: noise correlation length
    [full-resolution pixels]; percentiles: reported percentiles [%]; and the stages' configs.
    """

    depth: float = 0.85
    frames: int = 1
    correlation_px: float = 2.0
    percentiles: tuple = (90.0, 95.0, 99.0)
    camera: CameraModel = field(default_factory=CameraModel)
    decimation: DecimationConfig = field(default_factory=DecimationConfig)
    temporal: TemporalFilterConfig = field(default_factory=TemporalFilterConfig)
    normals: NormalConfig = field(default_factory=NormalConfig)

    def __post_init__(self) -> None:
        object.__setattr__(self, 'depth',
                           check_number('depth', self.depth, 0.05, 20.0))
        object.__setattr__(self, 'frames', check_int('frames', self.frames, 1, 1000))
        object.__setattr__(self, 'correlation_px',
                           check_number('correlation_px', self.correlation_px, 0.0, 100.0))
        object.__setattr__(self, 'percentiles',
                           tuple(check_number('percentile', p, 0.0, 100.0)
                                 for p in self.percentiles))


@dataclass(frozen=True, eq=False)
class TiltDistribution:
    """
    Tilt of the normals on the simulated plane.

    tilts: (N,) normal tilts [rad]; components: (N, 2) normal x, y components [1];
    percentiles: {percentile [%]: tilt [rad]}; valid_fraction: pixels with a normal.
    """

    tilts: np.ndarray
    components: np.ndarray
    percentiles: dict
    valid_fraction: float

    @property
    def theta_max(self) -> float:
        """Return the highest computed percentile [rad] (the 99th by default)."""
        return self.percentiles[max(self.percentiles)]


def normal_tilt_distribution(config: TiltCalibrationConfig | None = None,
                             rng: np.random.Generator | None = None) -> TiltDistribution:
    """Simulate config.frames noisy frames of a plane and measure the normals' tilt."""
    config = config if config is not None else TiltCalibrationConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    # camera at the world origin looking along +z at the plane z = depth
    looking_up = Pose([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])
    scene = SyntheticScene(floor_height=config.depth)
    clean = render(config.camera, looking_up, scene, max_depth=10 * config.depth)
    temporal = TemporalFilter(config.temporal)
    planes = valid = None
    for _ in range(config.frames):
        noisy = add_depth_noise(clean, config.camera, rng, config.correlation_px)
        small, small_valid = decimate_xyz(noisy, noisy[..., 2] > 0, config.decimation)
        planes, valid = temporal.apply_planes(np.ascontiguousarray(small.transpose(2, 0, 1)),
                                              small_valid)
    depth = np.where(valid, planes[2], np.float32(0))
    normals = estimate_normals(planes, valid, depth, np.zeros(3), config.normals)
    picked = normals.normals[:, normals.valid].astype(np.float64)
    tilts = np.arctan2(np.hypot(picked[0], picked[1]), -picked[2])
    values = np.percentile(tilts, config.percentiles) if len(tilts) else \
        np.full(len(config.percentiles), np.nan)
    return TiltDistribution(tilts, picked[:2].T, dict(zip(config.percentiles, values.tolist())),
                            float(normals.valid.mean()))


def main(argv=None) -> int:
    """Print the tilt percentiles for a depth and a number of filtered frames."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--depth', type=float, default=0.85, help='plane distance [m]')
    parser.add_argument('--frames', type=int, default=1, help='temporally filtered frames')
    parser.add_argument('--width', type=int, default=1280)
    parser.add_argument('--height', type=int, default=720)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)
    config = TiltCalibrationConfig(depth=args.depth, frames=args.frames,
                                   camera=CameraModel(width=args.width, height=args.height))
    result = normal_tilt_distribution(config, np.random.default_rng(args.seed))
    rms = float(config.camera.depth_rms(args.depth))
    print(f'plane at {args.depth} m, {args.width} x {args.height}, decimation '
          f'{config.decimation.factor}, {args.frames} frame(s), depth noise {rms * 1e3:.2f} mm '
          f'RMS, {result.valid_fraction:.1%} of pixels with a normal')
    for percentile, value in result.percentiles.items():
        print(f'  {percentile:g}th percentile tilt: {value:.4f} rad ({np.degrees(value):.2f} deg)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
