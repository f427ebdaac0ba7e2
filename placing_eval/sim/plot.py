# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""A picture per scene: the depth image beside the ground-truth support surfaces."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use('Agg')

from matplotlib import pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon, Rectangle  # noqa: E402
import numpy as np  # noqa: E402

from placing_eval.sim.ground_truth import GroundTruth  # noqa: E402

__all__ = ['plot_scene']


def plot_scene(truth: GroundTruth, depth_m: np.ndarray, path: str | pathlib.Path) -> None:
    """
    Save a PNG: (H, W) depth [m] (0 = invalid) and the surfaces seen from above.

    The right panel is drawn in the image's orientation: world +y to the right, world +x down
    (the camera's image x and y, see config/cell.yaml), so both panels line up.
    """
    depth = np.where(depth_m > 0, depth_m, np.nan)
    surfaces = sorted(truth.surfaces, key=lambda s: s.height)
    heights = np.array([s.height for s in surfaces])
    norm = matplotlib.colors.Normalize(vmin=float(heights.min()),
                                       vmax=float(max(heights.max(), heights.min() + 0.01)))
    cmap = matplotlib.colormaps['viridis']
    figure, (left, right) = plt.subplots(1, 2, figsize=(13, 4.6),
                                         gridspec_kw={'width_ratios': [1.25, 1]})
    shown = left.imshow(depth, cmap='magma_r', interpolation='nearest')
    invalid = 100.0 * float(np.mean(~np.isfinite(depth)))
    left.set_title(f'{truth.scene}: depth, frame 0 ({invalid:.0f} % without depth)')
    left.set_xlabel('u [px]')
    left.set_ylabel('v [px]')
    figure.colorbar(shown, ax=left, label='depth z [m]', fraction=0.035)
    sx, sy = truth.container.inner_size
    right.add_patch(Rectangle((-sy / 2, -sx / 2), sy, sx, fill=False, edgecolor='grey', lw=2))
    for surface in surfaces:
        kind = surface.kind
        colour = cmap(norm(surface.height))
        outline = surface.outline[:, ::-1]
        if kind == 'film':
            # Films lie over what the camera sees (lids, caps): draw them open.
            right.add_patch(Polygon(outline, closed=True, facecolor='none', edgecolor=colour,
                                    lw=1.2, hatch='//'))
            continue
        right.add_patch(Polygon(outline, closed=True, facecolor=colour, edgecolor='black',
                                lw=0.6, alpha=0.9, linestyle='--' if kind == 'soft' else '-'))
    right.set_xlim(-sy / 2 - 0.02, sy / 2 + 0.02)
    right.set_ylim(sx / 2 + 0.02, -sx / 2 - 0.02)
    right.set_aspect('equal')
    right.set_xlabel('world y [m]')
    right.set_ylabel('world x [m]')
    right.set_title('support surfaces (hatched: film, dashed: soft)')
    mappable = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
    figure.colorbar(mappable, ax=right, label='height z [m]', fraction=0.046)
    figure.tight_layout()
    figure.savefig(path, dpi=80)
    plt.close(figure)
