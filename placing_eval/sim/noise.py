# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
A RealSense D435 depth-noise model: Intel's published figures, and a calibration to real captures.

Depth RMS error (Intel, "Tuning depth cameras for best performance", Grunnet-Jepsen et al.):
RMS(z) = z^2 * subpixel / (f_px * baseline), subpixel about 0.08 px for a D4 camera on a
textured target, baseline 50 mm (D435 datasheet), f_px = W / 2 / tan(HFOV / 2). Min-Z from the
same paper: f_px * baseline / 126 (the D4 searches 126 disparities). Depth is delivered in 1 mm
units (librealsense's default depth scale). The noise is spatially correlated (the thesis, 5.1:
"noise is not spatially independent ... planar surfaces present several local bumps"): white
noise low-pass filtered with a Gaussian and rescaled to unit variance, then to RMS(z).

D435NoiseConfig() is that Intel model (the committed thesis recordings were made with it).
calibrated_config() is the model calibrated to the real captures measured in
MEASURED_D435 (flat surfaces at 0.37-0.54 m, 1280 x 720, after a 41-pixel detrend): the RMS
follows noise_scale * subpixel * z^depth_exponent / (f_px * baseline) with subpixel and the
exponent fitted to the four captures (about 3x Intel's formula; the growth with depth is slower
than z^2 over that range), and the spatial correlation mixes a white part and two Gaussian
fields whose widths are given at 1280 px and scale with the rendered width (the bumps keep their
angular size). measure_detrended() applies the measurement's own method to simulated frames, so
model and measurement are compared like for like (placing_eval.perception.figures --noise).
The share of the variance that stays from frame to frame (static_share) was not measured: it
keeps the Intel model's 0.25.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import functools

import numpy as np
from placing_eval.sim.errors import SimConfigError
from scipy.ndimage import gaussian_filter, gaussian_filter1d, uniform_filter


__all__ = ['D435NoiseConfig', 'depth_rms', 'min_depth', 'smooth_field', 'mixed_field',
           'noisy_top_down',
           'calibrated_config', 'MEASURED_D435', 'CALIBRATED', 'sigma_scale',
           'detrended_residual', 'row_correlation', 'model_row_correlation',
           'DETREND_RETAINED', 'MEASURED_LAGS', 'DETREND_PX']

# Real captures (d435_noise_measured.json of the project's shared real data): surface, f_px [px],
# median depth [m], RMS after the 41-pixel detrend [m], row correlation at lags 1, 2, 4, 8, 16.
MEASURED_D435 = (
    ('table mat', 631.55, 0.477, 0.00183, (0.90, 0.78, 0.51, 0.07, -0.07)),
    ('white bin floor', 927.17, 0.536, 0.00146, (0.95, 0.91, 0.84, 0.60, 0.10)),
    ('white bin floor', 927.17, 0.474, 0.00124, (0.96, 0.92, 0.84, 0.63, 0.21)),
    ('white bin floor', 927.17, 0.367, 0.00084, (0.95, 0.90, 0.81, 0.62, 0.27)),
)
MEASURED_LAGS = (1, 2, 4, 8, 16)
DETREND_PX = 41  # box filter of the measurement's detrend [px]


@dataclass(frozen=True)
class D435NoiseConfig:
    """
    Parameters of the D435 model; each field names the figure it comes from.

    baseline: stereo baseline [m]; D435 datasheet, 50 mm.
    subpixel: RMS sub-pixel disparity error [px]; Intel's tuning paper, 0.08 typical.
    depth_unit: depth quantisation [m]; librealsense default depth units, 1 mm.
    max_disparity: disparity search range [px]; Intel: Min-Z = f_px * baseline / 126.
    min_z: nearest depth reported [m]; 0: that Min-Z for the rendered image's focal length. A
        depth stream aligned to the colour camera (realsense-ros align_depth) keeps the depth
        imagers' Min-Z while its focal length is the colour camera's.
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
    noise_scale: factor on the depth RMS [1] (1: the model; 2: a stress test).
    depth_exponent: RMS grows as z^depth_exponent [1]; Intel's formula: 2 (subpixel then is the
        disparity error; with another exponent it is the RMS at 1 m in the same units).
    white_share: share of the depth variance that is white (uncorrelated) noise [1].
    sigma_reference_width: image width at which the sigma_px figures hold [px]; 0: they hold at
        any rendered width (Intel model); else they scale with width / sigma_reference_width.
    """

    baseline: float = 0.050
    subpixel: float = 0.08
    depth_unit: float = 0.001
    max_disparity: int = 126
    min_z: float = 0.0
    max_range: float = 10.0
    static_share: float = 0.25
    dynamic_sigma_px: float = 3.0
    static_sigma_px: float = 6.0
    hole_sigma_px: float = 2.5
    hole_static_share: float = 0.7
    edge_jump: float = 0.02
    edge_dropout: float = 0.35
    stereo_shadow: bool = True
    noise_scale: float = 1.0
    depth_exponent: float = 2.0
    white_share: float = 0.0
    sigma_reference_width: int = 0

    def __post_init__(self) -> None:
        for name in ('baseline', 'subpixel', 'depth_unit', 'max_range'):
            if not float(getattr(self, name)) > 0:
                raise SimConfigError(f'D435NoiseConfig.{name} must be positive')
        if int(self.max_disparity) < 1:
            raise SimConfigError('D435NoiseConfig.max_disparity must be at least 1 px')
        if not 0.0 <= float(self.min_z) < float(self.max_range):
            raise SimConfigError('D435NoiseConfig.min_z must be in [0, max_range) m, got '
                                 f'{self.min_z!r}')
        for name in ('static_share', 'hole_static_share', 'edge_dropout'):
            if not 0.0 <= float(getattr(self, name)) <= 1.0:
                raise SimConfigError(f'D435NoiseConfig.{name} must be in [0, 1]')
        for name in ('dynamic_sigma_px', 'static_sigma_px', 'hole_sigma_px'):
            if not 0.0 <= float(getattr(self, name)) <= 50.0:
                raise SimConfigError(f'D435NoiseConfig.{name} must be in [0, 50] px')
        if not float(self.edge_jump) > 0:
            raise SimConfigError('D435NoiseConfig.edge_jump must be positive')
        if not 0.0 <= float(self.noise_scale) <= 100.0:
            raise SimConfigError('D435NoiseConfig.noise_scale must be in [0, 100]')
        if not 0.5 <= float(self.depth_exponent) <= 3.0:
            raise SimConfigError('D435NoiseConfig.depth_exponent must be in [0.5, 3]')
        if not 0.0 <= float(self.white_share) <= 1.0:
            raise SimConfigError('D435NoiseConfig.white_share must be in [0, 1]')
        if int(self.sigma_reference_width) < 0:
            raise SimConfigError('D435NoiseConfig.sigma_reference_width must be >= 0 px')

    def as_dict(self) -> dict:
        """Return the parameters as plain values."""
        return asdict(self)


def depth_rms(z: np.ndarray, f_px: float, config: D435NoiseConfig) -> np.ndarray:
    """Return the depth RMS error [m] at depth z [m] (any shape) for focal length f_px [px]."""
    z = np.asarray(z, dtype=np.float64)
    scale = config.noise_scale * config.subpixel / (f_px * config.baseline)
    if config.depth_exponent == 2.0:
        return z * z * scale
    return np.power(np.abs(z), config.depth_exponent) * scale


def sigma_scale(width: int, config: D435NoiseConfig) -> float:
    """Return the factor on the sigma_px figures for a rendered image width [px]."""
    if config.sigma_reference_width <= 0:
        return 1.0
    return float(width) / float(config.sigma_reference_width)


def min_depth(f_px: float, config: D435NoiseConfig) -> float:
    """Return the D4's Min-Z [m] for focal length f_px [px] (config.min_z when set)."""
    if config.min_z > 0:
        return float(config.min_z)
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


def noisy_top_down(z: np.ndarray, camera_height: float, f_px: float, decimation: int,
                   rng: np.random.Generator, noise_scale: float = 1.0,
                   config: D435NoiseConfig | None = None) -> np.ndarray:
    """
    Return heights z (H, W) [m] seen by a camera looking straight down, with its depth noise.

    The camera is camera_height [m] above z = 0 with a full image 2 f_px [px] wide; z is its
    grid decimated by decimation. The noise is config's (default CALIBRATED) at each point's
    depth, times noise_scale, spatially correlated as on the full image.
    """
    config = CALIBRATED if config is None else config
    sigma = depth_rms(camera_height - z, f_px, config) * noise_scale
    width = config.dynamic_sigma_px * sigma_scale(int(2 * f_px), config) / decimation
    return z + sigma * smooth_field(rng, z.shape, width)


def mixed_field(static: np.ndarray, dynamic: np.ndarray, static_share: float) -> np.ndarray:
    """Return sqrt(s) * static + sqrt(1 - s) * dynamic: unit variance if both have it."""
    return np.sqrt(static_share) * static + np.sqrt(1.0 - static_share) * dynamic


def _fit_amplitude(baseline: float = 0.050) -> tuple[float, float]:
    """Least-squares fit of log(RMS f / B) = log(subpixel) + p log(z); return (subpixel, p)."""
    z = np.array([row[2] for row in MEASURED_D435])
    value = np.array([row[3] * row[1] * baseline for row in MEASURED_D435])
    p, log_subpixel = np.polyfit(np.log(z), np.log(value), 1)
    return float(np.exp(log_subpixel)), float(p)


# Correlation of the calibrated model: a grid search over the white share and the two widths
# against the captures' mean row correlation at 1, 2, 4, 8 and 16 px, measured through the
# 41-pixel detrend like the captures (RMS error of the fit 0.1; a Gaussian low-pass cannot
# reproduce the slow tail of the bin floor, 0.1-0.27 at 16 px, and the table's fast one at once).
_CALIBRATED_CORRELATION = {'white_share': 0.05, 'dynamic_sigma_px': 4.5,
                           'static_sigma_px': 7.0, 'sigma_reference_width': 1280}
# Share of the model's RMS that the 41-pixel detrend keeps (a flat 1280 x 720 field, measured
# with detrended_residual; test_noise.py checks it): the raw RMS is the measured one / this.
DETREND_RETAINED = 0.885


def calibrated_config(noise_scale: float = 1.0, **changes) -> D435NoiseConfig:
    """
    Return the D435 model calibrated to MEASURED_D435, with noise_scale on its RMS.

    changes: further D435NoiseConfig fields (e.g. stereo_shadow=False).
    """
    subpixel, exponent = _fit_amplitude()
    values = dict(_CALIBRATED_CORRELATION, subpixel=subpixel / DETREND_RETAINED,
                  depth_exponent=exponent,
                  noise_scale=float(noise_scale))
    values.update(changes)
    return D435NoiseConfig(**values)


CALIBRATED = calibrated_config()


def model_row_correlation(config: D435NoiseConfig, lags, width: int = 1280) -> np.ndarray:
    """
    Return the model's correlation of depth errors at row lags [px], before any detrend.

    The Gaussian low-pass of sigma s gives exp(-d^2 / (4 s^2)); the mixture weights are the
    variance shares (white, static, dynamic).
    """
    lags = np.asarray(lags, np.float64)
    scale = sigma_scale(width, config)
    white = config.white_share
    static = (1.0 - white) * config.static_share
    dynamic = (1.0 - white) * (1.0 - config.static_share)
    out = np.zeros_like(lags)
    for share, sigma in ((static, config.static_sigma_px * scale),
                         (dynamic, config.dynamic_sigma_px * scale)):
        out += share * (np.exp(-lags ** 2 / (4.0 * sigma ** 2)) if sigma > 0 else (lags == 0))
    return out + white * (lags == 0)


def detrended_residual(error: np.ndarray, valid: np.ndarray, size: int = DETREND_PX
                       ) -> np.ndarray:
    """
    Return error minus its size x size box mean over valid pixels (nan where not valid).

    error: (H, W) depth error of a flat surface [m] (its plane already removed); pixels within
    size // 2 of an invalid pixel or the border are nan (the measurement eroded the plane too).
    """
    valid = np.asarray(valid, bool) & np.isfinite(error)
    filled = np.where(valid, error, 0.0)
    mean = uniform_filter(filled, size, mode='constant')
    share = uniform_filter(valid.astype(np.float64), size, mode='constant')
    out = np.full(error.shape, np.nan)
    full = valid & (share > 1.0 - 1e-9)
    out[full] = filled[full] - mean[full] / share[full]
    return out


def row_correlation(residual: np.ndarray, lags) -> np.ndarray:
    """Return the correlation coefficient of residual pixels lag columns apart in a row."""
    out = []
    for lag in lags:
        a, b = residual[:, :-lag], residual[:, lag:]
        both = np.isfinite(a) & np.isfinite(b)
        out.append(float(np.corrcoef(a[both], b[both])[0, 1]) if both.sum() > 2 else np.nan)
    return np.array(out)
