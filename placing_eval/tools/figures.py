# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Pictures of a placement run (matplotlib, no screen needed).

scene_figure: top view of the obstacle cuboids, the regions and the candidate footprints;
placement_figure: the chosen placement in top and side view (as the thesis's tables 4.3-4.24);
arm_path_figure: the tool's path along the trajectory, from forward kinematics.
"""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use('Agg')

from matplotlib import pyplot  # noqa: E402
from matplotlib.patches import Polygon, Rectangle  # noqa: E402
from msg_adapters.markers import region_colour  # noqa: E402
import numpy as np  # noqa: E402
from placing_common.cell import Cell  # noqa: E402
from placing_common.place import PlaceResult  # noqa: E402
from placing_common.scene import Scene  # noqa: E402
from placing_planner.planner import load_planner_config  # noqa: E402
from placing_planner.robot import RobotConfig, RobotModel  # noqa: E402

__all__ = ['footprint', 'scene_figure', 'placement_figure', 'arm_path_figure', 'write_all']


def footprint(pose_matrix: np.ndarray, size) -> np.ndarray:
    """Return the (4, 3) bottom-face corners [m, world] of a box of size (3,) at a pose (4, 4)."""
    half = np.asarray(size, dtype=np.float64) / 2
    corners = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1]]) * half
    return corners @ pose_matrix[:3, :3].T + pose_matrix[:3, 3]


def _top_view(axes, scene: Scene, cell: Cell) -> None:
    heights = scene.obstacle_centers[:, 2] + scene.obstacle_sizes[:, 2] / 2
    top = max(float(heights.max()) if len(heights) else 0.0, 1e-3)
    colour_map = matplotlib.colormaps['Greys']
    for center, size, height in zip(scene.obstacle_centers, scene.obstacle_sizes, heights):
        axes.add_patch(Rectangle((center[1] - size[1] / 2, center[0] - size[0] / 2), size[1],
                                 size[0], facecolor=colour_map(0.15 + 0.6 * height / top),
                                 edgecolor='none', alpha=0.6))
    for region in scene.regions:
        outline = region.outline[:, ::-1]
        axes.add_patch(Polygon(outline, closed=True, fill=False, lw=1.5,
                               edgecolor=region_colour(region.id)))
        axes.text(region.centroid[1], region.centroid[0], f'{region.id}\n{region.height:.3f}',
                  fontsize=6, ha='center', va='center', color=region_colour(region.id))
    sx, sy = cell.container.inner_size
    axes.add_patch(Rectangle((-sy / 2, -sx / 2), sy, sx, fill=False, lw=2, edgecolor='k'))
    axes.set_xlim(-sy / 2 - 0.05, sy / 2 + 0.05)
    axes.set_ylim(sx / 2 + 0.05, -sx / 2 - 0.05)
    axes.set_aspect('equal')
    axes.set_xlabel('world y [m]')
    axes.set_ylabel('world x [m]')


def scene_figure(scene: Scene, result: PlaceResult, size, cell: Cell, title: str):
    """Return a figure: obstacles (grey by height), regions (coloured) and candidates."""
    figure, axes = pyplot.subplots(figsize=(7, 5.5))
    _top_view(axes, scene, cell)
    for rank, candidate in enumerate(result.candidates):
        face = footprint(candidate.pose.matrix(), size)
        axes.add_patch(Polygon(face[:, [1, 0]], closed=True, fill=rank == 0, alpha=0.5,
                               lw=2 if rank == 0 else 1,
                               edgecolor='tab:green' if rank == 0 else 'tab:orange',
                               facecolor='tab:green'))
        axes.text(face[:, 1].mean(), face[:, 0].mean(), f'#{rank + 1}', fontsize=8,
                  ha='center', va='center')
    axes.set_title(f'{title}\n{len(scene.obstacle_centers)} obstacle boxes, '
                   f'{len(scene.regions)} regions, {len(result.candidates)} candidates',
                   fontsize=9)
    figure.tight_layout()
    return figure


def placement_figure(scene: Scene, result: PlaceResult, size, cell: Cell, title: str):
    """Return a figure of the chosen placement: top view and a side view (world x-z)."""
    figure, (top, side) = pyplot.subplots(1, 2, figsize=(11, 4.5))
    _top_view(top, scene, cell)
    points = scene.support_points
    side.scatter(points[:, 1], points[:, 2], s=0.3, c='0.6')
    if result.candidates:
        pose = result.candidates[0].pose.matrix()
        face = footprint(pose, size)
        top.add_patch(Polygon(face[:, [1, 0]], closed=True, alpha=0.6, facecolor='tab:green'))
        bottom, height = face[:, 2].mean(), float(size[2])
        ys = face[:, 1]
        side.add_patch(Rectangle((ys.min(), bottom), ys.max() - ys.min(), height,
                                 facecolor='tab:green', alpha=0.6))
        side.axhline(bottom, color='tab:green', lw=0.8, ls='--')
        title += f': bottom at z = {bottom:.3f} m on region {result.candidates[0].region_id}'
    else:
        title += f': {result.status.name}'
    side.set_xlabel('world y [m]')
    side.set_ylabel('world z [m]')
    side.set_aspect('equal')
    side.set_ylim(-0.02, cell.container.wall_height + 0.1)
    figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    return figure


def arm_path_figure(result: PlaceResult, cell: Cell, title: str,
                    robot_config: RobotConfig | None = None):
    """
    Return a figure of the tool's path (world x-y and y-z), or None without a trajectory.

    robot_config: the robot that planned it (None: the one of the package's planner file).
    """
    trajectory = result.trajectory
    if len(trajectory.time_from_start) < 2:
        return None
    if robot_config is None:
        robot_config = load_planner_config().robot
    robot = RobotModel(robot_config, cell.robot_base)
    names = list(trajectory.joint_names)
    dense = np.linspace(0.0, trajectory.duration, 120)
    joints = np.stack([np.interp(dense, trajectory.time_from_start, trajectory.positions[:, j])
                       for j in range(len(names))], axis=1)
    tool = np.array([robot.tool_pose(q)[:3, 3] for q in joints])
    figure, (top, side) = pyplot.subplots(1, 2, figsize=(11, 4.5))
    for axes, (a, b), labels in ((top, (1, 0), ('world y [m]', 'world x [m]')),
                                 (side, (1, 2), ('world y [m]', 'world z [m]'))):
        axes.plot(tool[:, a], tool[:, b], '-', color='tab:blue')
        axes.plot(tool[0, a], tool[0, b], 'o', color='tab:blue', label='pre-place')
        axes.plot(tool[-1, a], tool[-1, b], 's', color='tab:green', label='placement')
        axes.set_xlabel(labels[0])
        axes.set_ylabel(labels[1])
        axes.set_aspect('equal')
    sx, sy = cell.container.inner_size
    top.add_patch(Rectangle((-sy / 2, -sx / 2), sy, sx, fill=False, lw=2, edgecolor='k'))
    top.invert_yaxis()
    side.add_patch(Rectangle((-sy / 2, 0.0), sy, cell.container.wall_height, fill=False,
                             lw=1, edgecolor='k'))
    side.legend(fontsize=8)
    figure.suptitle(f'{title}: tool path, {trajectory.duration:.2f} s', fontsize=10)
    figure.tight_layout()
    return figure


def write_all(folder: pathlib.Path, scene: Scene, result: PlaceResult, size, cell: Cell,
              title: str) -> list[pathlib.Path]:
    """Write scene.png, placement.png and arm_path.png into folder; return the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, figure in (('scene.png', scene_figure(scene, result, size, cell, title)),
                         ('placement.png', placement_figure(scene, result, size, cell, title)),
                         ('arm_path.png', arm_path_figure(result, cell, title))):
        if figure is None:
            continue
        path = folder / name
        figure.savefig(path, dpi=110)
        pyplot.close(figure)
        written.append(path)
    return written
