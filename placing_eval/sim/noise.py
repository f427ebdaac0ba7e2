# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
A RealSense D435 depth-noise model grounded in Intel's published figures.

Depth RMS error (Intel, "Tuning depth cameras for best performance", Grunnet-Jepsen et al.):
RMS(z) = z^2 * subpixel / (f_px * baseline), subpixel about 0.08 px for a D4 camera on a
textured target, baseline 50 mm (D435 datasheet), f_px = W / 2 / tan(HFOV / 2). Min-Z from the
same paper: f_px * baseline / 126 (the D4 searches 126 disparities). Depth is delivered in 1 mm
units (librealsense's default depth scale). The noise is spatially correlated (the thesis, 5.1:
"noise is not spatially independent ... planar surfaces present several local bumps"): white
noise low-pass filtered with a Gaussian and rescaled to unit variance, then to RMS(z).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import functools

import numpy as np
from placing_eval.sim.errors import SimConfigError
from scipy.ndimage import gaussian_filter, gaussian_filter1d


__all__ = ['D435NoiseConfig', 'depth_rms', 'min_depth', 'smooth_field', 'mixed_field']


@dataclass(frozen=True)
class D435NoiseConfig:
    """
    Parameters of the D435 model; each field names the figure it comes from.

    baseline: stereo baseline [m]; D435 datasheet, 50 mm.
    subpixel: RMS sub-pixel disparity error [px]; Intel's tuning paper, 0.08 typical.
    depth_unit: depth quantisation [m]; librealsense default depth units, 1 mm.
    max_disparity: disparity search range [px]; Intel: Min-Z = f_px * baseline / 126.
    max_range: farthest depth reported [m]; datasheet, about 10 m.
    static_share: share of the depth variance that is fixed over time [1] (a static scene keeps
        part of its bumps: projector pattern and matching bias); our choice, no Intel figure.
    dynamic_sigma_px, static_sigma_px: Gaussian low-pass widths of the frame-to-frame and the
        static noise [px]; "bumps" a few pixels wide as in the thesis's Tables 4.1 and 4.13.
    hole_sigma_px: size of the blobs in which depth goes missing [px].
    hole_static_share: share of the dropout field's variance that is fixed over time [1]: holes
        on dark or glossy patches mostly stay, their borders flicker.
    edge_jump: a pixel whose 3 x 3 neighbourhood spans more than this depth [m] is on an edge.
    edge_dropout: probability [0, 1] per frame that an edge pixel has no depth (the matching
        window straddles two depths).
    stereo_shadow: drop pixels that the right imager (baseline along +x of the optical frame)
        cannot see: the band left of each near object in the depth image.
    """

    baseline: float = 0.050
    subpixel: float = 0.08
    depth_unit: float = 0.001
    max_disparity: int = 126
    max_range: float = 10.0
    static_share: float = 0.25
    dynamic_sigma_px: float = 3.0
    static_sigma_px: float = 6.0
    hole_sigma_px: float = 2.5
    hole_static_share: float = 0.7
    edge_jump: float = 0.02
    edge_dropout: float = 0.35
    stereo_shadow: bool = True

    def __post_init__(self) -> None:
        for name in ('baseline', 'subpixel', 'depth_unit', 'max_range'):
            if not float(getattr(self, name)) > 0:
                raise SimConfigError(f'D435NoiseConfig.{name} must be positive')
        if int(self.max_disparity) < 1:
            raise SimConfigError('D435NoiseConfig.max_disparity must be at least 1 px')
        for name in ('static_share', 'hole_static_share', 'edge_dropout'):
            if not 0.0 <= float(getattr(self, name)) <= 1.0:
                raise SimConfigError(f'D435NoiseConfig.{name} must be in [0, 1]')
        for name in ('dynamic_sigma_px', 'static_sigma_px', 'hole_sigma_px'):
            if not 0.0 <= float(getattr(self, name)) <= 50.0:
                raise SimConfigError(f'D435NoiseConfig.{name} must be in [0, 50] px')
        if not float(self.edge_jump) > 0:
            raise SimConfigError('D435NoiseConfig.edge_jump must be positive')

    def as_dict(self) -> dict:
        """Return the parameters as plain values."""
        return asdict(self)


def depth_rms(z: np.ndarray, f_px: float, config: D435NoiseConfig) -> np.ndarray:
    """Return the depth RMS error [m] at depth z [m] (any shape) for focal length f_px [px]."""
    z = np.asarray(z, dtype=np.float64)
    return z * z * config.subpixel / (f_px * config.baseline)


def min_depth(f_px: float, config: D435NoiseConfig) -> float:
    """Return the D4's Min-Z [m] for focal length f_px [px]."""
    return f_px * config.baseline / config.max_disparity


@functools.lru_cache(maxsize=32)
def _filtered_std(sigma_px: float) -> float:
    """Return the std of unit white noise after scipy's 2-D Gaussian filter (mode 'wrap')."""
    radius = int(4.0 * sigma_px + 0.5)
    impulse = np.zeros(2 * radius + 3)
    impulse[radius + 1] = 1.0
    kernel = gaussian_filter1d(impulse, sigma_px, mode='constant', truncate=4.0)
    return float(np.sum(kernel ** 2))  # separable: variance (sum k^2)^2, std sum k^2


def smooth_field(rng: np.random.Generator, shape: tuple, sigma_px: float) -> np.ndarray:
    """
    Return a (H, W) stationary Gaussian field with zero mean and unit variance.

    White noise from rng, low-pass filtered with a Gaussian of sigma_px [px] (periodic borders,
    so every pixel has the same variance) and rescaled by the filter's exact gain.
    """
    white = rng.standard_normal(shape)
    if sigma_px <= 0.0:
        return white
    return gaussian_filter(white, sigma_px, mode='wrap', truncate=4.0) / _filtered_std(
        float(sigma_px))


def mixed_field(static: np.ndarray, dynamic: np.ndarray, static_share: float) -> np.ndarray:
    """Return sqrt(s) * static + sqrt(1 - s) * dynamic: unit variance if both have it."""
    return np.sqrt(static_share) * static + np.sqrt(1.0 - static_share) * dynamic
