# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The thesis's perception figures from a bag, and the normal-tilt calibration (figure 3.10).

    python -m placing_eval.perception.figures --bag bags/semi_filled --frame 9 --out out/figures
    python -m placing_eval.perception.figures --calibration --out out/figures

From a bag: frames 0..frame go through one pipeline (the temporal filter warms up) and the
last one is drawn from above: <scene>_frame<N>_extraction.png, the four panels of the
chapter-4 tables (cloud coloured by height; normals, those HoPE rejects in red; HoPE's clusters
in colours; the regions that pass the post-filter with their outlines), and
<scene>_frame<N>_obstacles.png (the obstacle cuboids over the cloud, oblique and from above;
the known container in grey).

--calibration: a flat, textured floor (placing_eval.sim scene, the D435 noise model of
placing_eval.sim.noise, rendered by placing_eval.sim.render) seen from straight above at each
working depth; frames go through the pipeline's decimation, temporal filter and normals, and
the tilt of every normal from +z is collected after one frame and after --calibration-frames
frames.
Writes calibration_<W>x<H>.png (per depth: the tilt histogram with its 90th, 95th and 99th
percentiles, and the normals' x, y components with the percentile circles) and prints the
percentiles; the last line is one JSON object. The 99th percentile is the thesis's theta_max.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
import math
import pathlib

import matplotlib

matplotlib.use('Agg')

from matplotlib.colors import ListedColormap, LogNorm  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
import numpy as np  # noqa: E402
from placing_common.cell import Cell, Container  # noqa: E402
from placing_common.geometry import Pose  # noqa: E402
from placing_eval.perception.evaluate import bag_clouds, truth_cell  # noqa: E402
from placing_eval.sim.camera import CameraModel, parse_resolution  # noqa: E402
from placing_eval.sim.ground_truth import load  # noqa: E402
from placing_eval.sim.meshes import box_mesh  # noqa: E402
from placing_eval.sim.model import Part, SceneModel, SceneObject  # noqa: E402
from placing_eval.sim.noise import (  # noqa: E402
    CALIBRATED, calibrated_config, D435NoiseConfig, depth_rms, detrended_residual,
    MEASURED_D435, MEASURED_LAGS, row_correlation)
from placing_eval.sim.objects import carton_box  # noqa: E402
from placing_eval.sim.render import D435Simulator, SceneRenderer  # noqa: E402
from placing_perception.decimation import decimate_to_planes  # noqa: E402
from placing_perception.hope import grow_regions, HopeResult  # noqa: E402
from placing_perception.normals import estimate_noise, estimate_normals, NormalField  # noqa: E402,E501
from placing_perception.obstacles import estimate_obstacles, ObstacleMap, region_caps  # noqa: E402,E501
from placing_perception.pipeline import PerceptionConfig, PerceptionPipeline  # noqa: E402
from placing_perception.regions import describe_regions, refine_labels  # noqa: E402
from placing_perception.transform import to_world, WorkingVolumeConfig, WorldCloud  # noqa: E402

__all__ = ['StageArrays', 'run_stages', 'plot_extraction', 'plot_obstacles',
           'CalibrationResult', 'tilt_calibration', 'plot_calibration', 'NoiseComparison',
           'noise_comparison', 'plot_noise', 'main']

_PERCENTILES = (90.0, 95.0, 99.0)


@dataclass(frozen=True, eq=False)
class StageArrays:
    """
    What the pipeline's stages produced for one frame (grid = the cropped window).

    cloud: the WorldCloud; obstacles: the ObstacleMap; normals: the NormalField; hope: the
    HopeResult; regions, candidates: describe_regions' output; support: (P, 3) the support
    cloud the regions index; theta_max [rad]; container: the cell's Container.
    """

    cloud: WorldCloud
    obstacles: ObstacleMap
    normals: NormalField
    hope: HopeResult
    regions: tuple
    candidates: tuple
    support: np.ndarray
    theta_max: float
    container: Container


def run_stages(pipeline: PerceptionPipeline, xyz, valid) -> StageArrays:
    """
    Run one frame through the stages of pipeline and keep every intermediate result.

    The same calls as PerceptionPipeline.process (including its temporal filter's state), so
    the regions are those process() would give for this frame.
    """
    config, cell = pipeline.config, pipeline.cell
    planes, small_valid = decimate_to_planes(xyz, valid, config.decimation)
    planes, small_valid = pipeline.temporal.apply_planes(planes, small_valid)
    cloud = to_world(planes, small_valid, cell.camera_pose, cell.container, config.volume)
    rows, cols = cloud.bounding_window()
    cloud = cloud.window(rows, cols)
    noise = None
    if config.hope.noise_adaptive:
        noise = estimate_noise(cloud.planes, cloud.depth, cloud.mask)
    normals = estimate_normals(cloud.planes, cloud.mask, cloud.depth, cloud.viewpoint,
                               config.normals, noise)
    hope = grow_regions(cloud.planes, normals, config.hope, noise, cloud.depth, cloud.mask)
    labels = hope.labels
    if noise is not None:
        labels = refine_labels(cloud.planes, labels, cloud.depth, noise, config.regions,
                               config.hope.min_points)
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        hope = HopeResult(labels, sizes, hope.horizontal)
    mask_flat = cloud.mask.ravel()
    point_index = (np.cumsum(mask_flat) - 1).reshape(cloud.mask.shape)
    support = np.stack([cloud.planes[i].ravel()[mask_flat] for i in range(3)], axis=1)
    regions, candidates = describe_regions(cloud.planes, labels, point_index,
                                           config.regions, noise, cloud.depth)
    cap = None
    if noise is not None and regions:
        cap = region_caps(cloud.planes, cloud.mask, regions, point_index, cloud.depth, noise,
                          config.obstacles)
    obstacles = estimate_obstacles(cloud.planes, cloud.mask, cell.container, config.obstacles,
                                   cap, cloud.depth, noise)
    return StageArrays(cloud, obstacles, normals, hope, regions, candidates, support,
                       config.hope.theta_max, cell.container)


def _pyplot():
    return plt


def _frame_panel(ax, container: Container, title: str) -> None:
    half = np.array(container.inner_size) / 2
    ax.plot([-half[0], half[0], half[0], -half[0], -half[0]],
            [-half[1], -half[1], half[1], half[1], -half[1]], color='0.5', lw=0.8)
    ax.set_aspect('equal')
    ax.set_xlim(-half[0] - 0.03, half[0] + 0.03)
    ax.set_ylim(-half[1] - 0.03, half[1] + 0.03)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel('x [m]', fontsize=8)
    ax.set_ylabel('y [m]', fontsize=8)
    ax.tick_params(labelsize=7)


def plot_extraction(stages: StageArrays, path: str | pathlib.Path, title: str = '') -> None:
    """Write the four-panel plane-extraction figure (chapter-4 tables) as a PNG."""
    plt = _pyplot()

    cloud, normals, hope = stages.cloud, stages.normals, stages.hope
    mask = cloud.mask
    x, y, z = (cloud.planes[i][mask] for i in range(3))
    fig, axes = plt.subplots(2, 2, figsize=(11, 13), dpi=110)
    size = float(np.clip(50000.0 / max(len(x), 1), 1.2, 10.0))
    order = np.argsort(z)
    ax = axes[0, 0]
    shown = ax.scatter(x[order], y[order], c=z[order], s=size, cmap='viridis', linewidths=0)
    fig.colorbar(shown, ax=ax, shrink=0.7, label='z [m]')
    _frame_panel(ax, stages.container, f'(a) cloud: {len(x)} points after decimation and crop')

    ax = axes[0, 1]
    has = normals.valid[mask]
    horizontal = hope.horizontal[mask]
    colours = np.where(horizontal[:, None], [0.1, 0.6, 0.2], [0.85, 0.1, 0.1])
    colours = np.where(has[:, None], colours, [0.75, 0.75, 0.75])
    ax.scatter(x, y, c=colours, s=size, linewidths=0)
    step = max(1, int(round(math.sqrt(len(x) / 1500.0))))
    grid = np.zeros_like(mask)
    grid[::step, ::step] = True
    pick = (grid & normals.valid & mask)
    n = normals.normals[:, pick]
    ax.quiver(cloud.planes[0][pick], cloud.planes[1][pick], n[0], n[1], angles='xy',
              scale_units='xy', scale=20.0, width=0.0015, color='k', alpha=0.5)
    _frame_panel(ax, stages.container,
                 f'(b) normals: green within {stages.theta_max:.3f} rad of +z, red rejected '
                 f'({np.count_nonzero(has & ~horizontal)}),\ngrey none; arrows: horizontal '
                 'part x 1/20 m')

    ax = axes[1, 0]
    labels = hope.labels[mask]
    palette = plt.get_cmap('tab20')(np.arange(20))
    shuffled = palette[np.random.default_rng(3).permutation(20)]
    ax.scatter(x[labels == 0], y[labels == 0], c=[[0.85, 0.85, 0.85]], s=size, linewidths=0)
    clustered = labels > 0
    ax.scatter(x[clustered], y[clustered], c=labels[clustered] % 20, s=size, linewidths=0,
               cmap=ListedColormap(shuffled), vmin=-0.5, vmax=19.5)
    _frame_panel(ax, stages.container, f'(c) HoPE clusters: {hope.count} (grey: none)')

    ax = axes[1, 1]
    ax.scatter(x, y, c=[[0.88, 0.88, 0.88]], s=size, linewidths=0)
    accepted = {c.label for c in stages.candidates if c.accepted}
    rejected = [c for c in stages.candidates if not c.accepted]
    for candidate in rejected:
        own = labels == candidate.label
        ax.scatter(x[own], y[own], c=[[0.35, 0.35, 0.35]], s=size, linewidths=0)
    for index, region in enumerate(stages.regions):
        own = stages.support[region.point_indices]
        ax.scatter(own[:, 0], own[:, 1], c=[shuffled[index % 20]], s=size, linewidths=0)
        ring = np.vstack([region.outline, region.outline[:1]])
        ax.plot(ring[:, 0], ring[:, 1], color='k', lw=0.8)
        ax.text(region.centroid[0], region.centroid[1], f'{region.height:.3f} m',
                fontsize=7, ha='center', va='center')
    reasons = {}
    for candidate in rejected:
        reasons[candidate.reason] = reasons.get(candidate.reason, 0) + 1
    _frame_panel(ax, stages.container,
                 f'(d) accepted planes: {len(stages.regions)} of {len(accepted) + len(rejected)}'
                 f' (dark grey rejected: {reasons})')
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _box_faces(center: np.ndarray, size: np.ndarray) -> list:
    low, high = center - size / 2, center + size / 2
    x0, y0, z0 = low
    x1, y1, z1 = high
    corners = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                        [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]])
    faces = ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (0, 3, 7, 4))
    return [corners[list(face)] for face in faces]


def plot_obstacles(stages: StageArrays, path: str | pathlib.Path, title: str = '') -> None:
    """Write the obstacle figure (cuboids over the cloud; container in grey) as a PNG."""
    plt = _pyplot()

    cloud, obstacles = stages.cloud, stages.obstacles
    x, y, z = (cloud.planes[i][cloud.mask] for i in range(3))
    known = len(obstacles.centers) - obstacles.merged_count
    measured = slice(0, obstacles.merged_count)
    fig = plt.figure(figsize=(15, 7.5), dpi=110)
    ax = fig.add_subplot(1, 2, 1, projection='3d')
    centers, sizes = obstacles.centers[measured], obstacles.sizes[measured]
    tops = centers[:, 2] + sizes[:, 2] / 2
    top_max = max(float(tops.max()) if len(tops) else 1.0, 1e-3)
    cmap = plt.get_cmap('Reds')
    faces = [f for c, s in zip(centers, sizes) for f in _box_faces(c, s)]
    shades = np.repeat(cmap(0.3 + 0.7 * tops / top_max), 6, axis=0)
    shades[:, 3] = 0.45
    ax.add_collection3d(Poly3DCollection(faces, facecolors=shades,
                                         edgecolor=(0.4, 0.05, 0.05, 0.35), linewidths=0.15))
    walls = [f for c, s in zip(obstacles.centers[obstacles.merged_count:],
                               obstacles.sizes[obstacles.merged_count:])
             for f in _box_faces(c, s)]
    ax.add_collection3d(Poly3DCollection(walls, facecolor=(0.5, 0.5, 0.5, 0.08),
                                         edgecolor=(0.4, 0.4, 0.4, 0.3), linewidths=0.3))
    step = max(1, len(x) // 6000)
    ax.scatter(x[::step], y[::step], z[::step], c='k', s=0.3, depthshade=False)
    half = np.array(stages.container.inner_size) / 2 + stages.container.wall_thickness
    ax.set_xlim(-half[0], half[0])
    ax.set_ylim(-half[1], half[1])
    ax.set_zlim(-stages.container.floor_thickness, stages.container.wall_height)
    ax.set_box_aspect((2 * half[0], 2 * half[1], stages.container.wall_height))
    ax.view_init(elev=35, azim=-60)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_zlabel('z [m]')
    ax.set_title(f'{obstacles.merged_count} obstacle boxes (red) from {obstacles.block_count} '
                 f'block cuboids, {known} known container boxes (grey)', fontsize=9)
    ax = fig.add_subplot(1, 2, 2)
    order = np.argsort(tops)
    for index in order:
        center, size = centers[index], sizes[index]
        ax.add_patch(Rectangle(center[:2] - size[:2] / 2, size[0], size[1],
                               facecolor=cmap(0.25 + 0.75 * tops[index] / top_max),
                               edgecolor=(0.4, 0, 0, 0.6), lw=0.2))
    ax.scatter(x[::step], y[::step], c='k', s=0.2, linewidths=0)
    _frame_panel(ax, stages.container, f'boxes from above, colour = top (max {top_max:.3f} m)')
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def figures_from_bag(bag: str | pathlib.Path, frame: int, out: str | pathlib.Path,
                     config: PerceptionConfig | None = None) -> tuple[pathlib.Path, ...]:
    """Draw frame number frame of a bag (frames before it warm the temporal filter)."""
    bag = pathlib.Path(bag)
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    truth = load(bag)
    pipeline = PerceptionPipeline(config, truth_cell(truth))
    stages, index = None, -1
    for index, cloud in enumerate(bag_clouds(bag, frame + 1)):
        if index < frame:
            pipeline.process(cloud.xyz, cloud.valid, cloud.stamp_ns, cloud.frame_id)
        else:
            stages = run_stages(pipeline, cloud.xyz, cloud.valid)
    if stages is None:
        raise ValueError(f'{bag} has {index + 1} frames, frame {frame} asked for')
    name = f'{truth.scene}_frame{frame}'
    resolution = f'{truth.camera.width}x{truth.camera.height}'
    title = f'{truth.scene}, frame {frame}, {resolution}, decimation ' \
            f'{pipeline.config.decimation.factor}'
    paths = (out / f'{name}_extraction.png', out / f'{name}_obstacles.png')
    plot_extraction(stages, paths[0], title)
    plot_obstacles(stages, paths[1], title)
    return paths


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """
    Normal tilts on a flat floor at one depth.

    depth [m]; resolution 'WxH'; frames: frames filtered; rms_mm: the model's depth RMS there;
    single, filtered: (N,) tilts [rad] after one frame and after frames frames; components:
    (N, 2) the filtered normals' x, y; percentiles: {'single' | 'filtered': {p: rad}}.
    """

    depth: float
    resolution: str
    frames: int
    rms_mm: float
    single: np.ndarray
    filtered: np.ndarray
    components: np.ndarray
    percentiles: dict


def tilt_calibration(depth: float, width: int = 1280, height: int = 720, frames: int = 10,
                     config: PerceptionConfig | None = None,
                     rng: np.random.Generator | None = None,
                     material: str = 'cardboard') -> CalibrationResult:
    """
    Simulate a D435 (placing_eval.sim) above a flat floor at depth [m] and measure normal tilts.

    The floor is a 6 x 6 m plate of material with its top at z = 0; the camera looks straight
    down from z = depth. Each frame goes through the pipeline's decimation, temporal filter,
    transform and normals (config: PerceptionConfig, defaults if None).
    """
    config = config if config is not None else PerceptionConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    vertices, triangles = box_mesh((6.0, 6.0, 0.05))
    floor = SceneObject('floor', 'container', Pose([0.0, 0.0, -0.05]),
                        (Part('plate', material, vertices, triangles,
                              {'type': 'box', 'center': [0.0, 0.0, 0.025],
                               'size': [6.0, 6.0, 0.05]}),))
    model = SceneModel('flat_floor', 'a flat floor for the normal-tilt calibration', (floor,), ())
    camera = CameraModel(width, height)
    looking_down = Pose([0.0, 0.0, depth], [1.0, 0.0, 0.0, 0.0])  # optical z = world -z
    noise = D435NoiseConfig()
    simulator = D435Simulator(SceneRenderer(model, camera, looking_down, noise), rng)
    cell = Cell(container=Container(inner_size=(5.0, 5.0)), camera_pose=looking_down)
    volume = WorkingVolumeConfig(max_depth=max(depth * 2, 1.0), floor_tolerance=0.2)
    pipeline = PerceptionPipeline(config, cell)
    single = filtered = None
    for index in range(frames):
        frame = simulator.next_frame()
        planes, valid = decimate_to_planes(frame.xyz, frame.valid, config.decimation)
        planes, valid = pipeline.temporal.apply_planes(planes, valid)
        cloud = to_world(planes, valid, looking_down, cell.container, volume)
        normals = estimate_normals(cloud.planes, cloud.mask, cloud.depth, cloud.viewpoint,
                                   config.normals)
        picked = normals.normals[:, normals.valid].astype(np.float64)
        tilts = np.arccos(np.clip(picked[2], -1.0, 1.0))
        if index == 0:
            single = tilts
        filtered, components = tilts, picked[:2].T
    percentiles = {
        'single': dict(zip(_PERCENTILES, np.percentile(single, _PERCENTILES).tolist())),
        'filtered': dict(zip(_PERCENTILES, np.percentile(filtered, _PERCENTILES).tolist()))}
    rms = float(depth_rms(depth, camera.fx, noise)) * 1e3
    return CalibrationResult(depth, f'{width}x{height}', frames, rms, single, filtered,
                             components, percentiles)


def plot_calibration(results, path: str | pathlib.Path, theta_max: float) -> None:
    """Write figure 3.10 (tilt histogram and x, y components per depth) as a PNG."""
    plt = _pyplot()

    fig, axes = plt.subplots(len(results), 2, figsize=(12, 4.8 * len(results)), dpi=110,
                             squeeze=False)
    colours = {90.0: 'tab:green', 95.0: 'tab:orange', 99.0: 'tab:red'}
    for row, result in zip(axes, results):
        ax = row[0]
        top = max(float(np.percentile(result.single, 99.9)), theta_max) * 1.1
        bins = np.linspace(0.0, top, 80)
        ax.hist(result.single, bins=bins, density=True, histtype='step', color='0.5',
                label='one frame')
        ax.hist(result.filtered, bins=bins, density=True, alpha=0.6, color='tab:blue',
                label=f'after {result.frames} frames of the temporal filter')
        for p, value in result.percentiles['filtered'].items():
            ax.axvline(value, color=colours[p], lw=1.2,
                       label=f'{p:g}th percentile {value:.3f} rad')
        ax.axvline(theta_max, color='k', ls='--', lw=1, label=f'theta_max {theta_max:.3f} rad')
        ax.set_xlabel('tilt of the normal from +z [rad]')
        ax.set_ylabel('density')
        ax.set_title(f'(a) {result.resolution}, flat floor at {result.depth:.2f} m '
                     f'(depth RMS {result.rms_mm:.1f} mm)', fontsize=9)
        ax.legend(fontsize=7)
        ax = row[1]
        limit = math.sin(top)
        ax.hist2d(result.components[:, 0], result.components[:, 1], bins=120,
                  range=[[-limit, limit], [-limit, limit]], cmap='Blues', norm=LogNorm())
        circle = np.linspace(0.0, 2 * math.pi, 200)
        for p, value in result.percentiles['filtered'].items():
            radius = math.sin(value)
            ax.plot(radius * np.cos(circle), radius * np.sin(circle), color=colours[p], lw=1,
                    label=f'{p:g}th')
        ax.set_aspect('equal')
        ax.set_xlabel('normal x')
        ax.set_ylabel('normal y')
        ax.set_title('(b) x and y components of the normals (filtered; log colour scale)',
                     fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _calibration(args) -> int:

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    config = PerceptionConfig()
    rng = np.random.default_rng(args.seed)
    summary = []
    print(f'normal tilt on a flat floor, decimation {config.decimation.factor}, placing_eval.sim '
          f'D435 model; theta_max in use {config.hope.theta_max:.3f} rad')
    print(f'{"resolution":>10} {"depth m":>7} {"RMS mm":>6} {"frames":>6} '
          f'{"p90 rad":>8} {"p95 rad":>8} {"p99 rad":>8} {"p99 deg":>7} {"normals":>7}')
    for text in args.resolutions:
        width, height = parse_resolution(text)
        results = []
        for depth in args.depths:
            result = tilt_calibration(depth, width, height, args.calibration_frames, config,
                                      rng)
            results.append(result)
            for kind, frames in (('single', 1), ('filtered', result.frames)):
                p = result.percentiles[kind]
                print(f'{result.resolution:>10} {depth:>7.2f} {result.rms_mm:>6.2f} '
                      f'{frames:>6} {p[90.0]:>8.4f} {p[95.0]:>8.4f} {p[99.0]:>8.4f} '
                      f'{math.degrees(p[99.0]):>7.2f} '
                      f'{len(getattr(result, kind)):>7}')
                summary.append({'resolution': result.resolution, 'depth_m': depth,
                                'frames': frames, 'rms_mm': result.rms_mm,
                                'percentiles_rad': {f'p{k:g}': v for k, v in p.items()}})
        path = out / f'calibration_{width}x{height}.png'
        plot_calibration(results, path, config.hope.theta_max)
        print(f'wrote {path}')
    print(json.dumps({'calibration': summary}))
    return 0


@dataclass(frozen=True)
class NoiseComparison:
    """
    The calibrated D435 model measured like one real capture.

    surface, f_px [px], depth [m]: the capture; measured_rms [m], measured_correlation (5,):
    its figures; model_rms [m], model_correlation (5,): a rendered flat floor at that depth and
    focal length, 1280 x 720, through placing_eval.sim.noise.detrended_residual; intel_rms [m]:
    Intel's formula with subpixel 0.08.
    """

    surface: str
    f_px: float
    depth: float
    measured_rms: float
    measured_correlation: tuple
    model_rms: float
    model_correlation: tuple
    intel_rms: float


def noise_comparison(seed: int = 0, noise_scale: float = 1.0) -> list:
    """Render a flat floor per real capture with the calibrated model; return NoiseComparisons."""
    rng = np.random.default_rng(seed)
    down = Pose([0.0, 0.0, 0.0], [0.7071067811865476, 0.7071067811865476, 0.0, 0.0])
    plate = carton_box((8.0, 8.0, 0.05)).parts[0]
    part = Part('plate', 'cardboard', plate.vertices, plate.triangles, plate.primitive)
    # the bin captures are aligned to the colour camera (f = 927 px): the depth imager's Min-Z
    # at that focal length would hide 0.37 m, so the disparity range is not limited here
    config = calibrated_config(noise_scale, stereo_shadow=False, max_disparity=512)
    out = []
    for surface, f_px, depth, rms, correlation in MEASURED_D435:
        hfov = math.degrees(2.0 * math.atan(640.0 / f_px))
        camera = CameraModel(1280, 720, hfov)
        floor = SceneModel('floor', 'a plain floor', [SceneObject(
            'floor', 'carton_box', Pose([0.0, 0.0, -depth - 0.05]), (part,))], ())
        frame = D435Simulator(SceneRenderer(floor, camera, down, config), rng).next_frame()
        error = np.where(frame.valid, frame.xyz[..., 2] - depth, np.nan)
        residual = detrended_residual(error, frame.valid)
        out.append(NoiseComparison(
            surface, f_px, depth, rms, tuple(correlation),
            float(np.sqrt(np.nanmean(residual ** 2))),
            tuple(float(c) for c in row_correlation(residual, MEASURED_LAGS)),
            float(depth_rms(depth, f_px, D435NoiseConfig()))))
    return out


def plot_noise(comparisons, path: str | pathlib.Path) -> None:
    """Draw model against measurement: RMS over depth and row correlation over lag."""
    plt = _pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    depths = np.linspace(0.3, 1.2, 50)
    for f_px, colour in ((631.55, 'tab:blue'), (927.17, 'tab:orange')):
        left.plot(depths, depth_rms(depths, f_px, CALIBRATED) * 1e3, color=colour,
                  label=f'calibrated model (before the detrend), f = {f_px:.0f} px')
        left.plot(depths, depths ** 2 * 0.08 / (f_px * 0.05) * 1e3, color=colour, ls=':',
                  label=f'Intel formula (subpixel 0.08), f = {f_px:.0f} px')
    for item in comparisons:
        colour = 'tab:blue' if item.f_px < 800 else 'tab:orange'
        left.plot(item.depth, item.measured_rms * 1e3, 'o', color=colour)
        left.plot(item.depth, item.model_rms * 1e3, 'x', color=colour, ms=9)
    left.plot([], [], 'ok', label='measured (41 px detrend)')
    left.plot([], [], 'xk', label='model rendered, same method')
    left.set_xlabel('depth [m]')
    left.set_ylabel('depth RMS [mm]')
    left.set_title('amplitude (1280 x 720)')
    left.legend(fontsize=7)
    lags = np.array(MEASURED_LAGS)
    for index, item in enumerate(comparisons):
        colour = f'C{index}'
        right.plot(lags, item.measured_correlation, 'o-', color=colour,
                   label=f'{item.surface} {item.depth:.2f} m, measured')
        right.plot(lags, item.model_correlation, 'x--', color=colour, label='model')
    right.axhline(0.0, color='0.6', lw=0.8)
    right.set_xscale('log', base=2)
    right.set_xlabel('lag along a row [px, 1280 x 720]')
    right.set_ylabel('correlation of the residual')
    right.set_title('spatial correlation')
    right.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _noise(args) -> int:
    comparisons = noise_comparison(args.seed)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / 'd435_noise_model.png'
    plot_noise(comparisons, path)
    for item in comparisons:
        print(f'{item.surface:16s} {item.depth:.3f} m f {item.f_px:.0f} px: RMS measured '
              f'{item.measured_rms * 1e3:.2f} mm, model {item.model_rms * 1e3:.2f} mm, Intel '
              f'{item.intel_rms * 1e3:.2f} mm; correlation measured '
              f'{[round(c, 2) for c in item.measured_correlation]}, model '
              f'{[round(c, 2) for c in item.model_correlation]}')
    print(f'wrote {path}')
    print(json.dumps({'noise': [item.__dict__ for item in comparisons]}))
    return 0


def main(argv=None) -> int:
    """Run the command line."""
    parser = argparse.ArgumentParser(prog='python -m placing_eval.perception.figures',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('--bag', type=pathlib.Path, help='a bag folder with its ground truth')
    parser.add_argument('--frame', type=int, default=9, help='frame to draw (default 9)')
    parser.add_argument('--out', type=pathlib.Path, default=pathlib.Path('out/figures'))
    parser.add_argument('--calibration', action='store_true',
                        help='the normal-tilt calibration (thesis figure 3.10) instead')
    parser.add_argument('--depths', type=float, nargs='+', default=[0.85, 1.5])
    parser.add_argument('--resolutions', nargs='+', default=['1280x720', '848x480'])
    parser.add_argument('--calibration-frames', type=int, default=10)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--noise', action='store_true',
                        help='the calibrated D435 noise model against the real captures')
    args = parser.parse_args(argv)
    if args.calibration:
        return _calibration(args)
    if args.noise:
        return _noise(args)
    if args.bag is None:
        parser.error('give --bag, --calibration or --noise')
    for path in figures_from_bag(args.bag, args.frame, args.out):
        print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
