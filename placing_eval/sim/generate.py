# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Generate the synthetic D435 recordings: one rosbag2, ground truth and picture per scene.

    python -m placing_eval.sim.generate --out bags/ [--scenes toolbox cans ...] [--frames 10]
        [--resolution 848x480|1280x720] [--seed 0] [--zstd-level 19] [--force]

Writes <out>/<scene>/ (the bag: metadata.yaml and an .mcap), <out>/<scene>.truth.json and
.truth.npz (placing_eval.sim.ground_truth.load) and <out>/<scene>.png. The seed draws the sensor
noise; the scenes' geometry (the bag's bumps) is fixed. The same arguments give byte-identical
files.
Longer or 1280 x 720 recordings belong outside git, e.g. in bags/generated/ (git-ignored).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import pathlib
import shutil
import sys
import time
import zlib

from msg_adapters.factories import RosbagsFactory
from msg_adapters.pointcloud import organized_to_pointcloud2
import numpy as np
from placing_common.cell import Cell, load_cell
from placing_eval.sim.bag_io import MSGTYPE, TOPIC, typestore, write_bag
from placing_eval.sim.camera import CameraModel, parse_resolution
from placing_eval.sim.errors import SimConfigError
from placing_eval.sim.ground_truth import save
from placing_eval.sim.noise import D435NoiseConfig
from placing_eval.sim.plot import plot_scene
from placing_eval.sim.render import D435Simulator, SceneRenderer
from placing_eval.sim.scenes import build_scene, SCENE_NAMES
from placing_eval.sim.truth_builder import compute_ground_truth


__all__ = ['GeneratorOptions', 'SceneResult', 'generate_scene', 'main', 'START_NS',
           'FRAME_RATE', 'stamp_ns']

START_NS = 1_591_012_800 * 1_000_000_000  # 2020-06-01 12:00:00 UTC, the thesis's year
FRAME_RATE = 30  # [Hz] D435 default depth profile
_GEOMETRY_ENTROPY = 20200601  # fixes the scenes' random details (the bag's bumps)


def stamp_ns(frame: int) -> int:
    """Return the header stamp [ns] of frame number frame, at exactly 30 Hz."""
    return START_NS + (int(frame) * 1_000_000_000) // FRAME_RATE


@dataclass(frozen=True)
class GeneratorOptions:
    """
    What to generate.

    frames: frames per bag (>= 1; the committed bags have 10); camera: resolution and field of
    view; seed: draws the sensor noise; zstd_level: MCAP chunk compression 0..22 (0 = none);
    noise: the D435 model; png: also draw the picture.
    """

    frames: int = 10
    camera: CameraModel = CameraModel()
    seed: int = 0
    zstd_level: int = 19
    noise: D435NoiseConfig = D435NoiseConfig()
    png: bool = True

    def __post_init__(self) -> None:
        if int(self.frames) < 1:
            raise SimConfigError(f'frames must be at least 1, got {self.frames}')
        if int(self.seed) < 0:
            raise SimConfigError(f'seed must be non-negative, got {self.seed}')


@dataclass(frozen=True)
class SceneResult:
    """Where a scene went, how big it is [bytes] and how long it took [s]."""

    scene: str
    bag: pathlib.Path
    truth: pathlib.Path
    png: pathlib.Path | None
    bag_bytes: int
    seconds: float


def _scene_key(name: str) -> int:
    return zlib.crc32(name.encode('utf-8'))


def _folder_bytes(path: pathlib.Path) -> int:
    return sum(p.stat().st_size for p in path.rglob('*') if p.is_file())


def generate_scene(name: str, out: str | pathlib.Path,
                   options: GeneratorOptions = GeneratorOptions(), cell: Cell | None = None,
                   force: bool = False) -> SceneResult:
    """Render one scene and write its bag, ground truth and picture into out."""
    began = time.perf_counter()
    cell = cell or load_cell()
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bag = out / name
    if bag.exists():
        if not force:
            raise SimConfigError(f'{bag} exists; pass --force to replace it')
        if not (bag / 'metadata.yaml').exists() and any(bag.iterdir()):
            raise SimConfigError(f'{bag} is not a bag folder; not removing it')
        shutil.rmtree(bag)
    key = _scene_key(name)
    geometry = np.random.default_rng(np.random.SeedSequence([_GEOMETRY_ENTROPY, key]))
    noise_rng = np.random.default_rng(np.random.SeedSequence([int(options.seed), key]))
    model = build_scene(name, cell.container, geometry)
    renderer = SceneRenderer(model, options.camera, cell.camera_pose, options.noise)
    simulator = D435Simulator(renderer, noise_rng)
    store = typestore()
    factory = RosbagsFactory(store)
    first_depth = []

    def messages():
        for index in range(int(options.frames)):
            frame = simulator.next_frame()
            if index == 0:
                first_depth.append(frame.xyz[..., 2].copy())
            msg = organized_to_pointcloud2(frame.xyz, frame.rgb, frame_id=cell.camera_frame,
                                           stamp_ns=stamp_ns(index), valid=frame.valid,
                                           factory=factory)
            yield stamp_ns(index), bytes(store.serialize_cdr(msg, MSGTYPE))

    write_bag(bag, messages(), zstd_level=options.zstd_level,
              custom_data={'generator': 'placing_eval.sim', 'scene': name,
                           'seed': str(int(options.seed))})
    recording = {'topic': TOPIC, 'msgtype': MSGTYPE, 'frames': int(options.frames),
                 'start_ns': START_NS, 'period_ns': 1_000_000_000 // FRAME_RATE,
                 'frame_rate': FRAME_RATE, 'seed': int(options.seed),
                 'resolution': f'{options.camera.width}x{options.camera.height}',
                 'bag': name, 'zstd_level': int(options.zstd_level)}
    truth = compute_ground_truth(model, renderer, cell, recording)
    truth_json, _ = save(truth, out / name)
    png = None
    if options.png:
        png = out / f'{name}.png'
        plot_scene(truth, first_depth[0], png)
    return SceneResult(name, bag, truth_json, png, _folder_bytes(bag),
                       time.perf_counter() - began)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='python -m placing_eval.sim.generate',
        description='Synthetic RealSense D435 recordings of the thesis chapter-4 scenes.')
    parser.add_argument('--out', required=True, type=pathlib.Path, help='output folder')
    parser.add_argument('--scenes', nargs='+', default=list(SCENE_NAMES),
                        choices=list(SCENE_NAMES), metavar='SCENE',
                        help=f'scenes to make (default all: {" ".join(SCENE_NAMES)})')
    parser.add_argument('--frames', type=int, default=10, help='frames per bag (default 10)')
    parser.add_argument('--resolution', default='848x480',
                        help='depth resolution WIDTHxHEIGHT: 848x480 (default) or 1280x720')
    parser.add_argument('--seed', type=int, default=0, help='seed of the sensor noise')
    parser.add_argument('--zstd-level', type=int, default=19,
                        help='zstd level of the MCAP chunks, 0 = none (default 19)')
    parser.add_argument('--no-png', action='store_true', help='skip the pictures')
    parser.add_argument('--force', action='store_true', help='replace existing bags')
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    args = _parser().parse_args(argv)
    try:
        width, height = parse_resolution(args.resolution)
        options = GeneratorOptions(frames=args.frames, camera=CameraModel(width, height),
                                   seed=args.seed, zstd_level=args.zstd_level,
                                   png=not args.no_png)
        cell = load_cell()
        total = 0
        for name in args.scenes:
            result = generate_scene(name, args.out, options, cell, force=args.force)
            total += result.bag_bytes
            print(f'{name:14s} {options.frames} frames {width}x{height}  '
                  f'{result.bag_bytes / 1e6:6.2f} MB  {result.seconds:5.1f} s', flush=True)
        print(f'total {total / 1e6:.2f} MB in {args.out}')
    except SimConfigError as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
