# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Reachability maps of the container floor for the shipped robot cells, as PNG figures.

    python -m placing_eval.planner.reach_figure --out out/figures
    python -m placing_eval.planner.reach_figure --choose-base     # the default cell's base search

For each cell (a cell file and a planner file) the floor grid is coloured by whether a top-down
tool at the height of the catalog's tallest object reaches it free of collision
(placing_planner.reachability); the share of the counted cells is printed, one JSON line per
cell. --choose-base scans base poses behind the container's -x wall for the first cell and
prints the shares of each, at the tallest object's height and, to break ties, the lowest's.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import itertools
import json
import pathlib
import time
import warnings

import matplotlib

matplotlib.use('Agg')

from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from placing_common.cell import DEFAULT_CELL_FILE, load_cell  # noqa: E402
from placing_common.geometry import Pose  # noqa: E402
from placing_planner.catalog import DEFAULT_CATALOG_FILE, load_catalog  # noqa: E402
from placing_planner.collision import ArmShapes  # noqa: E402
from placing_planner.planner import DEFAULT_PLANNER_FILE, load_planner_config  # noqa: E402
from placing_planner.reachability import (  # noqa: E402
    choose_base, object_margin, reach_map, ReachConfig, tool_height)
from placing_planner.robot import RobotModel  # noqa: E402

__all__ = ['shipped_cells', 'cell_map', 'draw', 'main']


def shipped_cells() -> list:
    """Return [(name, cell file, planner file)] of the shipped cells, the default first."""
    config = DEFAULT_PLANNER_FILE.parent
    return [('ur10', DEFAULT_CELL_FILE, DEFAULT_PLANNER_FILE),
            ('panda', DEFAULT_CELL_FILE.parent / 'cell_panda.yaml',
             config / 'planner_panda.yaml')]


def _setting(cell_file, planner_file, grid_step: float):
    cell = load_cell(cell_file)
    config = load_planner_config(planner_file)
    catalog = load_catalog(config.catalog or DEFAULT_CATALOG_FILE, config.support.com_margin)
    height = tool_height(catalog, config.placement.release_clearance)
    direct = replace(config.ik, time_limit=1.0)    # iteration-bound: independent of the load
    reach = ReachConfig(grid_step=grid_step, wall_margin=object_margin(catalog),
                        direct_ik=direct)
    return cell, config, height, reach


def cell_map(cell_file, planner_file, grid_step: float, rng: np.random.Generator):
    """Return (robot, ReachMap) of one cell's container floor."""
    cell, config, height, reach = _setting(cell_file, planner_file, grid_step)
    robot = RobotModel(config.robot, cell.robot_base)
    return robot, reach_map(robot, ArmShapes(robot), cell.container, height, rng, reach,
                            config.collision)


def draw(path: pathlib.Path, name: str, robot: RobotModel, found, container) -> None:
    """Write the map of found (ReachMap) as a PNG at path; the base is marked."""
    codes = np.where(found.reachable, 2, np.where(found.counted, 1, 0))
    step = float(found.xs[1] - found.xs[0]) if len(found.xs) > 1 else 0.02
    extent = (found.xs[0] - step / 2, found.xs[-1] + step / 2,
              found.ys[0] - step / 2, found.ys[-1] + step / 2)
    base = robot.world_T_base[:3, 3]
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    colours = ListedColormap(['#c8c8c8', '#d62728', '#2ca02c'])
    ax.imshow(codes.T, origin='lower', extent=(extent[2], extent[3], extent[0], extent[1]),
              cmap=colours, vmin=0, vmax=2, interpolation='nearest')
    sx, sy = container.inner_size
    ax.add_patch(Rectangle((-sy / 2, -sx / 2), sy, sx, fill=False, lw=2, color='k'))
    ax.plot([base[1]], [base[0]], marker='s', ms=10, color='#1f77b4')
    ax.annotate(f'base z = {base[2]:.2f} m', (base[1], base[0]), textcoords='offset points',
                xytext=(10, -4), fontsize=8)
    ax.set_xlim(-sy / 2 - 0.1, sy / 2 + 0.1)
    ax.set_ylim(min(base[0], -sx / 2) - 0.1, sx / 2 + 0.1)
    ax.set_xlabel('world y [m]')
    ax.set_ylabel('world x [m] (away from the robot)')
    ax.set_aspect('equal')
    direct = (f"; the planner's IK alone: {100 * found.direct_share:.0f} % of yaws"
              if found.direct is not None else '')
    ax.set_title(f'{name}: {100 * found.share:.1f} % of the floor reachable top-down\n'
                 f'tool at {found.height:.3f} m, grid {100 * step:g} cm{direct}', fontsize=10)
    fig.legend(handles=[Patch(color='#2ca02c', label='reachable'),
                        Patch(color='#d62728', label='not reachable'),
                        Patch(color='#c8c8c8', label='no object fits (next to a wall)')],
               loc='lower center', ncol=3, fontsize=8)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _choose(cell_file, planner_file, grid_step: float, rng: np.random.Generator) -> dict:
    cell, config, height, reach = _setting(cell_file, planner_file, grid_step)
    catalog = load_catalog(config.catalog or DEFAULT_CATALOG_FILE, config.support.com_margin)
    lowest = min(float(model.size[2]) for model in catalog.values())
    heights = (height, lowest + config.placement.release_clearance)
    candidates = [Pose([x, 0.0, z]) for z, x in itertools.product(
        (0.3, 0.4, 0.5, 0.6, 0.7), (-0.6, -0.65, -0.7, -0.75, -0.8, -0.85, -0.9))]
    chosen = choose_base(config.robot, cell.container, candidates, heights, rng, reach,
                         config.collision)
    for pose, figures in chosen.tried:
        print(f'base {pose.position.tolist()}: ' + ', '.join(
            f'tool at {h:.3f} m {100 * share:.1f} % (planner IK {100 * (direct or 0.0):.1f} %)'
            for h, (share, direct) in zip(heights, figures)), flush=True)
    return {'chosen_base': chosen.base.position.tolist(), 'heights_m': heights,
            'share': round(chosen.reach.share, 4),
            'direct_share': round(chosen.reach.direct_share, 4), 'grid_step_m': grid_step}


def main(argv=None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(prog='python -m placing_eval.planner.reach_figure',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('--out', type=pathlib.Path, default=pathlib.Path('out/figures'))
    parser.add_argument('--grid', type=float, default=0.02, help='floor grid step [m]')
    parser.add_argument('--seed', type=int, default=0, help='of the IK restarts')
    parser.add_argument('--choose-base', action='store_true',
                        help='scan base poses for the default cell (coarse grid: --grid 0.04)')
    args = parser.parse_args(argv)
    warnings.filterwarnings('ignore', category=DeprecationWarning)
    rng = np.random.default_rng(args.seed)
    if args.choose_base:
        name, cell_file, planner_file = shipped_cells()[0]
        print(json.dumps({'cell': name, **_choose(cell_file, planner_file, args.grid, rng)}))
        return 0
    for name, cell_file, planner_file in shipped_cells():
        began = time.perf_counter()
        robot, found = cell_map(cell_file, planner_file, args.grid, rng)
        path = args.out / f'reach_{name}.png'
        draw(path, name, robot, found, load_cell(cell_file).container)
        print(json.dumps({'cell': name, 'share': round(found.share, 4),
                          'direct_share': round(found.direct_share, 4),
                          'share_whole_floor': round(found.share_all, 4),
                          'farthest_x_m': found.farthest_x(), 'tool_height_m': found.height,
                          'grid_step_m': args.grid, 'figure': str(path),
                          'seconds': round(time.perf_counter() - began, 1)}), flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
