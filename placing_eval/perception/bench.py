# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Benchmark: the pipeline against the Open3D baseline on the same frames of the chapter-4 bags.

    python -m placing_eval.perception.bench [--frames 3] [--scenes toolbox ...] [--repeat 2]
        [--resolutions 1280x720 848x480] [--generated bags/generated] [--no-baseline]
        [--compare-reference] [--set decimation.factor=8 ...]

848 x 480 frames come from the committed bags (bags/); 1280 x 720 frames from bags/generated, made
on the fly with placing_eval.sim.generate when a scene is missing there, has another resolution or
too few frames (the output says so; about 25 s per scene). Frames are decoded first (not timed);
then, per repeat and scene, a fresh pipeline and the baseline process the same frames one after the
other, frame by frame, so that machine noise hits both. One warm-up frame per resolution is not
counted.

The baseline runs on the same decimated input as the pipeline (`speedup`: the methods compared
like with like) and on the full cloud (`speedup_full_input`), and the share of the pipeline's
large regions that the baseline finds too is reported (`same_surfaces`: covered by the
baseline's regions at their height, however it cuts them; placing_eval.perception.agreement),
the share of the baseline's found by the pipeline (`same_surfaces_reverse`) and the one-to-one
IoU matches (`same_segments`), so that the ratio compares methods that see the same surfaces.
Prints per resolution the per-stage medians and 90th percentiles of both, the median totals, the
stride-4 message read and the first frame of a new pipeline after start (building the pipeline,
which warms its compiled kernels up, is startup_ms); --compare-reference adds each compiled
stage's time beside its numpy reference's, side by side on the same input. Then one JSON object
per resolution, and last one JSON line with median_ms, read_ms_median, speedup,
speedup_full_input, same_surfaces, same_surfaces_reverse (per resolution), first_frame_ms and
startup_ms.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

from msg_adapters.bags import POINTCLOUD2, raw_clouds
from msg_adapters.pointcloud import pointcloud2_to_organized, warm_up_reader
import numpy as np
from placing_eval.perception import numpy_reference as reference
from placing_eval.perception.agreement import surface_agreement
from placing_eval.perception.baseline_open3d import BASELINE_STAGES, BaselineOpen3D
from placing_eval.perception.evaluate import apply_overrides, REPO_ROOT, SCENES, truth_cell
from placing_eval.sim.camera import CameraModel, parse_resolution
from placing_eval.sim.generate import generate_scene, GeneratorOptions
from placing_eval.sim.ground_truth import load
from placing_perception.decimation import decimate_to_planes
from placing_perception.hope import grow_regions as kernel_grow
from placing_perception.normals import estimate_noise as kernel_noise
from placing_perception.normals import estimate_normals as kernel_normals
from placing_perception.obstacles import estimate_obstacles, region_caps_and_noise
from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline, STAGES
from placing_perception.regions import describe_regions, refine_labels
from placing_perception.temporal_filter import TemporalFilter
from placing_perception.transform import to_world_window
from rosbags.typesys import get_typestore, Stores

__all__ = ['TARGET_MS', 'TARGET_SPEEDUP', 'ensure_bags', 'load_frames', 'run_resolution',
           'main']

TARGET_MS = 5.0  # [ms] median per 1280 x 720 frame on a 2-core machine
TARGET_SPEEDUP = 30.0  # [1] baseline median / pipeline median


def _bag_state(bag: pathlib.Path) -> tuple[str, int] | None:
    """Return (resolution, frames) of a bag's ground truth, None when there is none."""
    if not (bag / 'metadata.yaml').is_file():
        return None
    try:
        recording = load(bag).recording
    except ValueError:
        return None
    return str(recording.get('resolution')), int(recording.get('frames', 0))


def ensure_bags(folder: pathlib.Path, scenes, resolution: str, frames: int,
                log=print) -> list[str]:
    """
    Make sure folder holds every scene at resolution with at least frames frames.

    Missing or unsuitable bags are generated (placing_eval.sim.generate, seed 0, no picture);
    return the scenes generated.
    """
    made = []
    width, height = parse_resolution(resolution)
    for scene in scenes:
        state = _bag_state(folder / scene)
        if state is not None and state[0] == resolution and state[1] >= frames:
            continue
        why = 'missing' if state is None else f'has {state[1]} frames at {state[0]}'
        log(f'generating {folder / scene} ({why}): {frames} frames at {resolution} ...')
        began = time.perf_counter()
        generate_scene(scene, folder, GeneratorOptions(frames=frames,
                                                       camera=CameraModel(width, height),
                                                       png=False), force=True)
        log(f'  done in {time.perf_counter() - began:.0f} s')
        made.append(scene)
    return made


def load_frames(bag: pathlib.Path, count: int) -> tuple[list, dict]:
    """
    Decode the first count frames of a bag into contiguous (xyz, valid) arrays.

    Also time the message adapter (msg_adapters.pointcloud.pointcloud2_to_organized, full
    resolution and with stride 4) on the frames; return (frames, {'adapter': [ms], ...}).
    """
    frames, adapter = [], {'adapter': [], 'adapter_stride4': []}
    store = get_typestore(Stores.ROS2_JAZZY)
    warm_up_reader()  # as perception_node does at start
    for raw, _ in raw_clouds(bag, limit=count):
        msg = store.deserialize_cdr(raw, POINTCLOUD2)
        tick = time.perf_counter_ns()
        cloud = pointcloud2_to_organized(msg, with_rgb=False)
        adapter['adapter'].append((time.perf_counter_ns() - tick) / 1e6)
        tick = time.perf_counter_ns()
        pointcloud2_to_organized(msg, with_rgb=False, stride=4)
        adapter['adapter_stride4'].append((time.perf_counter_ns() - tick) / 1e6)
        frames.append((np.ascontiguousarray(cloud.xyz), cloud.valid.copy()))
    return frames, adapter


def _stats(values) -> tuple[float, float]:
    values = np.asarray(values, float)
    return float(np.median(values)), float(np.percentile(values, 90))


def run_resolution(folder: pathlib.Path, scenes, frames: int, repeat: int, baseline: bool,
                   config: PerceptionConfig | None = None, log=print) -> dict:
    """
    Time the pipeline and the baseline on frames of every scene in folder; see main().

    The baseline runs twice per frame: on the pipeline's decimated input (the comparison of
    the methods: `speedup`) and on the full cloud (`speedup_full_input`, the thesis's set-up).
    """
    config = config if config is not None else PerceptionConfig()
    factor = config.decimation.factor
    data = []
    adapter = {'adapter': [], 'adapter_stride4': []}
    resolution = None
    for scene in scenes:
        truth = load(folder / scene)
        resolution = f'{truth.camera.width}x{truth.camera.height}'
        loaded, times = load_frames(folder / scene, frames)
        for key in adapter:
            adapter[key] += times[key]
        data.append((scene, truth_cell(truth), loaded))
    scene, cell, loaded = data[0]
    tick = time.perf_counter_ns()
    first = PerceptionPipeline(config, cell)
    startup_ms = (time.perf_counter_ns() - tick) / 1e6
    tick = time.perf_counter_ns()
    first.process(*loaded[0])
    first_frame_ms = (time.perf_counter_ns() - tick) / 1e6
    if baseline:  # one warm-up frame (imports, caches, Open3D's thread pool)
        BaselineOpen3D(cell=cell, rng=np.random.default_rng(0)).process(*loaded[0])
    pipe_rows, base_rows, full_rows, points, matched = [], [], [], [], []
    for run in range(repeat):
        for scene, cell, loaded in data:
            pipeline = PerceptionPipeline(config, cell)
            small = full = None
            if baseline:
                small = BaselineOpen3D(cell=cell, rng=np.random.default_rng(run))
                full = BaselineOpen3D(cell=cell, rng=np.random.default_rng(run))
            for xyz, valid in loaded:
                result = pipeline.process(xyz, valid)
                pipe_rows.append([result.timings_ms[s] for s in STAGES + ('total',)])
                points.append(result.points_in_volume)
                if small is None:
                    continue
                other = small.process(xyz[::factor, ::factor], valid[::factor, ::factor])
                base_rows.append([other.timings_ms[s] for s in BASELINE_STAGES + ('total',)])
                full_rows.append(full.process(xyz, valid).timings_ms['total'])
                if run == 0:
                    matched.append(surface_agreement(result.scene, other.scene))
    pipe = np.array(pipe_rows)
    out = {'resolution': resolution, 'frames': len(pipe_rows), 'scenes': list(scenes),
           'repeat': repeat, 'points_in_volume_median': float(np.median(points))}
    out['median_ms'], out['p90_ms'] = _stats(pipe[:, -1])
    out['first_frame_ms'] = first_frame_ms
    out['startup_ms'] = startup_ms
    out['stages'] = {s: float(np.median(pipe[:, i])) for i, s in enumerate(STAGES)}
    out['stages_p90'] = {s: float(np.percentile(pipe[:, i], 90)) for i, s in enumerate(STAGES)}
    out['adapter_ms_median'] = float(np.median(adapter['adapter']))
    out['adapter_stride4_ms_median'] = float(np.median(adapter['adapter_stride4']))
    out['baseline_median_ms'] = out['baseline_p90_ms'] = out['speedup'] = None
    out['baseline_full_input_median_ms'] = out['speedup_full_input'] = None
    out['baseline_stages'] = {}
    if base_rows:
        table = np.array(base_rows)
        out['baseline_median_ms'], out['baseline_p90_ms'] = _stats(table[:, -1])
        out['baseline_stages'] = {s: float(np.median(table[:, i]))
                                  for i, s in enumerate(BASELINE_STAGES)}
        out['speedup'] = out['baseline_median_ms'] / out['median_ms']
        out['speedup_per_frame_median'] = float(np.median(table[:, -1] / pipe[:, -1]))
        out['baseline_full_input_median_ms'] = float(np.median(full_rows))
        out['speedup_full_input'] = out['baseline_full_input_median_ms'] / out['median_ms']
        out['same_surfaces'] = float(np.mean([m.found_by_other for m in matched]))
        out['same_surfaces_reverse'] = float(np.mean([m.found_in_first for m in matched]))
        out['same_segments'] = float(np.mean([m.one_to_one for m in matched]))
    return out


def compare_reference(folder: pathlib.Path, scenes, frames: int, repeat: int,
                      config: PerceptionConfig | None = None) -> dict:
    """
    Time each compiled stage against its numpy reference on the same input, side by side.

    Per frame and stage, the kernel and the reference (placing_eval.perception.numpy_reference)
    run one after the other (taking turns at going first) on the reference's output of the
    stage before; return per stage
    the median ms of both and their ratio. 'noise' and 'normals' together are the pipeline's
    normals stage; the pipeline's hope stage adds regions.refine_labels to 'grow_regions';
    'obstacles' (region caps and boxes, the pipeline's obstacles stage) runs on the regions
    the pipeline describes from the reference's HoPE labels.
    """
    config = config if config is not None else PerceptionConfig()
    times: dict = {}

    def timed(stage, kernel, numpy_reference):
        sides = [('kernel', kernel), ('numpy', numpy_reference)]
        runs = times.setdefault(stage, {'kernel': [], 'numpy': []})
        if len(runs['kernel']) % 2:  # who runs first (reading the input from memory) alternates
            sides.reverse()
        results = {}
        for side, function in sides:
            tick = time.perf_counter_ns()
            results[side] = function()
            runs[side].append((time.perf_counter_ns() - tick) / 1e6)
        return results['numpy']

    for scene in scenes:
        cell = truth_cell(load(folder / scene))
        loaded, _ = load_frames(folder / scene, frames)
        pose, box = cell.camera_pose, cell.container
        for _ in range(repeat):
            ours, theirs = (TemporalFilter(config.temporal),
                            reference.TemporalFilter(config.temporal))
            for xyz, valid in loaded:
                small = timed('decimate',
                              lambda: decimate_to_planes(xyz, valid, config.decimation),
                              lambda: reference.decimate_to_planes(xyz, valid,
                                                                   config.decimation))
                filtered = timed('temporal', lambda: ours.apply_planes(*small),
                                 lambda: theirs.apply_planes(*small))
                cloud = timed('transform',
                              lambda: to_world_window(*filtered, pose, box, config.volume),
                              lambda: _reference_window(filtered, pose, box, config))
                if cloud.count == 0:
                    continue
                args = (cloud.planes, cloud.depth, cloud.mask)
                noise = timed('noise', lambda: kernel_noise(*args),
                              lambda: reference.estimate_noise(*args))
                args = (cloud.planes, cloud.mask, cloud.depth, cloud.viewpoint, config.normals,
                        noise)
                field = timed('normals', lambda: kernel_normals(*args),
                              lambda: reference.estimate_normals(*args))
                args = (cloud.planes, field, config.hope, noise, cloud.depth, cloud.mask)
                labels = timed('grow_regions', lambda: kernel_grow(*args),
                               lambda: reference.grow_regions(*args)).labels
                found = _described_regions(cloud, labels, noise, box, config)
                timed('obstacles', lambda: _obstacle_stage(cloud, found, noise, box, config,
                                                           region_caps_and_noise,
                                                           estimate_obstacles),
                      lambda: _obstacle_stage(cloud, found, noise, box, config,
                                              reference.region_caps_and_noise,
                                              reference.estimate_obstacles))
    out = {}
    for stage, sides in times.items():
        kernel_ms, numpy_ms = float(np.median(sides['kernel'])), float(np.median(sides['numpy']))
        out[stage] = {'kernel_ms': kernel_ms, 'numpy_ms': numpy_ms,
                      'ratio': numpy_ms / kernel_ms if kernel_ms > 0 else None}
    return out


def _described_regions(cloud, labels, noise, container, config: PerceptionConfig) -> list:
    """Return the pipeline's regions (refine_labels, describe_regions) of HoPE's labels."""
    labels = refine_labels(cloud.planes, labels, cloud.depth, noise, config.regions,
                           config.hope.min_points, cloud.mask)
    point_index = (np.cumsum(cloud.mask.ravel()) - 1).reshape(cloud.mask.shape)
    inner = np.asarray(container.inner_size, np.float64) / 2
    return describe_regions(cloud.planes, labels, point_index, config.regions, noise,
                            cloud.depth, inner)[0]


def _obstacle_stage(cloud, found, noise, container, config: PerceptionConfig, caps, boxes):
    """Run the pipeline's obstacles stage with the given region caps and boxes functions."""
    cap, ratio, plane = None, 1.0, None
    if found:
        cap, ratio, plane = caps(cloud.planes, cloud.mask, found, cloud.depth, noise,
                                 config.obstacles)
    return boxes(cloud.planes, cloud.mask, container, config.obstacles, cap, cloud.depth, noise,
                 ratio, plane)


def _reference_window(filtered, pose, container, config: PerceptionConfig):
    cloud = reference.to_world(*filtered, pose, container, config.volume)
    return cloud.window(*reference.bounding_window(cloud))


def _print_result(result: dict) -> None:
    print(f'\n== {result["resolution"]}: {result["frames"]} frames ({len(result["scenes"])} '
          f'scenes x {result["frames"] // max(len(result["scenes"]) * result["repeat"], 1)} '
          f'x {result["repeat"]} repeats), median {result["points_in_volume_median"]:.0f} '
          'points in the volume after decimation')
    total = result['median_ms']
    print(f'  {"pipeline stage":<16} {"median ms":>9} {"p90 ms":>8} {"share":>6}')
    for stage, value in result['stages'].items():
        print(f'  {stage:<16} {value:>9.3f} {result["stages_p90"][stage]:>8.3f} '
              f'{value / total:>6.0%}')
    print(f'  {"total":<16} {total:>9.3f} {result["p90_ms"]:>8.3f}')
    print(f'  (message adapter before it, not in the total: {result["adapter_ms_median"]:.3f} ms'
          f' full resolution, {result["adapter_stride4_ms_median"]:.3f} ms with stride 4)')
    if result['baseline_median_ms'] is not None:
        print(f'  {"baseline stage":<16} {"median ms":>9}')
        for stage, value in result['baseline_stages'].items():
            print(f'  {stage:<16} {value:>9.2f}')
        print(f'  {"total":<16} {result["baseline_median_ms"]:>9.2f} (p90 '
              f'{result["baseline_p90_ms"]:.2f})')
        print(f'  speed-up {result["speedup"]:.1f} x on the same decimated input (median of '
              f'per-frame ratios {result["speedup_per_frame_median"]:.1f} x); '
              f'{result["speedup_full_input"]:.1f} x against the baseline on the full cloud '
              f'({result["baseline_full_input_median_ms"]:.1f} ms)')
        print(f'  regions of >= 100 cm^2 that the baseline also finds: '
              f'{result["same_surfaces"]:.0%} (its regions the pipeline finds: '
              f'{result["same_surfaces_reverse"]:.0%}; one to one by IoU >= 0.5: '
              f'{result["same_segments"]:.0%})')
    for stage, row in result.get('kernels_vs_numpy', {}).items():
        print(f'  kernel {stage:<14} {row["kernel_ms"]:>7.3f} ms, numpy reference '
              f'{row["numpy_ms"]:>7.3f} ms: {row["ratio"]:.1f} x')
    print(f'  first frame of a new pipeline after start: {result["first_frame_ms"]:.1f} ms '
          f'(building it, with the kernels\' warm-up: {result["startup_ms"]:.0f} ms)')


def main(argv=None) -> int:
    """Run the benchmark; the last lines are one JSON object per resolution."""
    parser = argparse.ArgumentParser(prog='python -m placing_eval.perception.bench',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('--frames', type=int, default=3, help='frames per scene (default 3)')
    parser.add_argument('--scenes', nargs='+', default=list(SCENES), metavar='SCENE')
    parser.add_argument('--repeat', type=int, default=2,
                        help='passes over all frames (default 2)')
    parser.add_argument('--resolutions', nargs='+', default=['1280x720', '848x480'])
    parser.add_argument('--bags', type=pathlib.Path, default=REPO_ROOT / 'bags',
                        help='committed 848 x 480 bags')
    parser.add_argument('--generated', type=pathlib.Path,
                        default=REPO_ROOT / 'bags' / 'generated',
                        help='where 1280 x 720 bags are found or generated')
    parser.add_argument('--no-baseline', action='store_true', help='time the pipeline only')
    parser.add_argument('--compare-reference', action='store_true',
                        help='also time every compiled stage against its numpy reference')
    parser.add_argument('--set', action='append', default=[], metavar='STAGE.FIELD=VALUE',
                        help='override a PerceptionConfig field, e.g. decimation.factor=8')
    args = parser.parse_args(argv)
    if args.frames < 1 or args.repeat < 1:
        parser.error('--frames and --repeat must be at least 1')
    try:
        config = apply_overrides(PerceptionConfig(), args.set)
    except (TypeError, ValueError) as err:
        parser.error(str(err))
    load = os.getloadavg() if hasattr(os, 'getloadavg') else (float('nan'),) * 3
    print(f'{os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; '
          f'targets: <= {TARGET_MS:g} ms median per 1280x720 frame, >= {TARGET_SPEEDUP:g} x '
          'faster than the baseline')
    results = []
    for resolution in args.resolutions:
        folder = args.bags
        state = _bag_state(folder / args.scenes[0])
        if state is None or state[0] != resolution:
            folder = args.generated
            ensure_bags(folder, args.scenes, resolution, args.frames)
        else:
            for scene in args.scenes:
                state = _bag_state(folder / scene)
                if state is None or state[0] != resolution or state[1] < args.frames:
                    print(f'error: {folder / scene} is not a {resolution} bag with '
                          f'{args.frames} frames', file=sys.stderr)
                    return 2
        result = run_resolution(folder, args.scenes, args.frames, args.repeat,
                                not args.no_baseline, config)
        if args.compare_reference:
            result['kernels_vs_numpy'] = compare_reference(folder, args.scenes, args.frames,
                                                           args.repeat, config)
        result['settings'] = args.set
        result['targets'] = {'median_ms': TARGET_MS, 'speedup': TARGET_SPEEDUP}
        result['machine'] = {'cpus': os.cpu_count(), 'load_average': list(load)}
        results.append(result)
        _print_result(result)
    print()
    for result in results:
        print(json.dumps(result))
    print(json.dumps(summary(results)))
    return 0


def summary(results: list) -> dict:
    """Return the last JSON line: the figures per resolution, keyed by name."""
    def per(key):
        return {r['resolution']: r.get(key) for r in results}
    return {'median_ms': per('median_ms'), 'read_ms_median': per('adapter_stride4_ms_median'),
            'speedup': per('speedup'), 'speedup_full_input': per('speedup_full_input'),
            'same_surfaces': per('same_surfaces'),
            'same_surfaces_reverse': per('same_surfaces_reverse'),
            'first_frame_ms': max(r['first_frame_ms'] for r in results),
            'startup_ms': max(r['startup_ms'] for r in results)}


if __name__ == '__main__':
    raise SystemExit(main())
