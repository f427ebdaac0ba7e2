# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The D435 depth camera's pinhole model and its rays."""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from placing_eval.sim.errors import SimConfigError


__all__ = ['CameraModel', 'parse_resolution']


def parse_resolution(text: str) -> tuple[int, int]:
    """Return (width, height) from 'WxH', e.g. '848x480'."""
    try:
        width, height = (int(part) for part in str(text).lower().split('x'))
    except ValueError as err:
        raise SimConfigError(f'a resolution is WIDTHxHEIGHT, e.g. 848x480, got {text!r}') from err
    if width < 8 or height < 8:
        raise SimConfigError(f'resolution {width}x{height} is too small')
    return width, height


@dataclass(frozen=True)
class CameraModel:
    """
    Pinhole model of the D435 depth stream (the left imager, which is the depth origin).

    width, height: image size [px] (D435 default depth profile 848 x 480; 1280 x 720 on request);
    hfov_deg: horizontal field of view [deg] (datasheet: 87 +- 3 deg).
    Square pixels, no distortion (librealsense reports zero Brown-Conrady coefficients for
    depth), principal point at the image centre: cx = (width - 1) / 2, cy = (height - 1) / 2
    in pixel-index coordinates, so that pixel (u, v) looks along ((u - cx) / fx, (v - cy) / fy, 1).
    """

    width: int = 848
    height: int = 480
    hfov_deg: float = 87.0

    def __post_init__(self) -> None:
        object.__setattr__(self, 'width', int(self.width))
        object.__setattr__(self, 'height', int(self.height))
        object.__setattr__(self, 'hfov_deg', float(self.hfov_deg))
        if self.width < 8 or self.height < 8:
            raise SimConfigError(f'camera size {self.width}x{self.height} is too small')
        if not 10.0 <= self.hfov_deg <= 170.0:
            raise SimConfigError(f'hfov_deg must be in [10, 170], got {self.hfov_deg}')

    @property
    def fx(self) -> float:
        """Focal length [px]: width / 2 / tan(hfov / 2)."""
        return self.width / 2.0 / math.tan(math.radians(self.hfov_deg) / 2.0)

    @property
    def fy(self) -> float:
        """Focal length along v [px] (square pixels)."""
        return self.fx

    @property
    def cx(self) -> float:
        """Principal point u [px]."""
        return (self.width - 1) / 2.0

    @property
    def cy(self) -> float:
        """Principal point v [px]."""
        return (self.height - 1) / 2.0

    def k_matrix(self) -> np.ndarray:
        """Return the (3, 3) intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def ray_factors(self) -> tuple[np.ndarray, np.ndarray]:
        """
        Return (W,) float32 (u - cx) / fx and (H,) float32 (v - cy) / fy.

        A point at depth z on pixel (u, v) is (z * a[u], z * b[v], z) in the optical frame, in
        float32 like librealsense's rs2_deproject_pixel_to_point.
        """
        a = ((np.arange(self.width) - self.cx) / self.fx).astype(np.float32)
        b = ((np.arange(self.height) - self.cy) / self.fy).astype(np.float32)
        return a, b

    def rays(self) -> np.ndarray:
        """Return (H, W, 3) float64 ray directions in the optical frame with z = 1."""
        a = (np.arange(self.width) - self.cx) / self.fx
        b = (np.arange(self.height) - self.cy) / self.fy
        out = np.ones((self.height, self.width, 3))
        out[..., 0] = a[None, :]
        out[..., 1] = b[:, None]
        return out

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (N, 2) pixel coordinates (u, v) and (N,) depth z of (N, 3) optical points."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        z = points[:, 2]
        with np.errstate(divide='ignore', invalid='ignore'):
            u = points[:, 0] / z * self.fx + self.cx
            v = points[:, 1] / z * self.fy + self.cy
        return np.stack([u, v], axis=1), z

    def as_dict(self) -> dict:
        """Return the intrinsics as plain numbers (for the ground-truth file)."""
        return {'width': self.width, 'height': self.height, 'hfov_deg': self.hfov_deg,
                'fx': self.fx, 'fy': self.fy, 'cx': self.cx, 'cy': self.cy,
                'distortion_model': 'plumb_bob', 'distortion': [0.0] * 5}
