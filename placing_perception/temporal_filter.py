# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Per-pixel exponential temporal filter with librealsense's semantics (thesis Alg. 4).

Per pixel, with `prev` the value stored for the pixel (0 = none) and `cur` the new measurement:

- cur valid, prev none: output cur, store cur, history = {now}.
- both valid, |cur - prev| < delta: output alpha * cur + (1 - alpha) * prev, store it, add now
  to the history.
- both valid, |cur - prev| >= delta (an edge or a moved object): output cur, store cur,
  history = {now}.
- cur invalid: output prev if the validity history of the last 8 frames passes the persistence
  rule, else no depth; the stored value stays; now is recorded as invalid.

Persistence rules (index as librealsense's "holes fill" option): 0 never fill, 1 valid in 8 of
the last 8 frames, 2 in 2 of 3, 3 in 2 of 4 (default), 4 in 2 of 8, 5 in 1 of 2, 6 in 1 of 5,
7 in 1 of 8, 8 always (whenever a value is stored). "The last n frames" are the n frames before
the current one.

librealsense stores Z16 depth in whole depth units and truncates the filtered value;
TemporalFilterConfig.quantize reproduces that so the filter agrees with rs.temporal_filter to
one depth unit. The filter assumes a camera that does not move; call reset() when it does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_perception.validation import (check_int, check_number, organized_depth,
                                           organized_mask, organized_planes, organized_xyz)

__all__ = ['TemporalFilterConfig', 'TemporalFilter', 'persistence_table']

# Persistence index -> (number of previous frames looked at, how many of them must be valid).
_PERSISTENCE_RULES = {1: (8, 8), 2: (3, 2), 3: (4, 2), 4: (8, 2), 5: (2, 1), 6: (5, 1),
                      7: (8, 1)}


@dataclass(frozen=True)
class TemporalFilterConfig:
    """
    Temporal filter settings (librealsense defaults, as used in the thesis).

    alpha: weight of the current frame [1], 0 <= alpha <= 1 (1 = no smoothing);
    delta: largest change still smoothed [depth units], > 0 (20 units = 20 mm);
    persistence: hole-filling rule index 0..8 (3 = valid in 2 of the last 4 frames);
    depth_unit: size of one depth unit [m] (D435: 0.001);
    quantize: round measurements to whole depth units and truncate the filtered value, as the
        Z16 pipeline of librealsense does;
    enabled: False passes frames through unchanged.
    """

    alpha: float = 0.4
    delta: float = 20.0
    persistence: int = 3
    depth_unit: float = 0.001
    quantize: bool = True
    enabled: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, 'alpha', check_number('alpha', self.alpha, 0.0, 1.0))
        object.__setattr__(self, 'delta',
                           check_number('delta', self.delta, 0.0, low_open=True,
                                        high=1e6))
        object.__setattr__(self, 'persistence', check_int('persistence', self.persistence, 0, 8))
        object.__setattr__(self, 'depth_unit',
                           check_number('depth_unit', self.depth_unit, 0.0, 1.0, low_open=True))
        object.__setattr__(self, 'quantize', bool(self.quantize))
        object.__setattr__(self, 'enabled', bool(self.enabled))


def persistence_table(persistence: int) -> np.ndarray:
    """
    Return a (256,) bool table: may a hole be filled given an 8-frame validity history.

    The history byte has bit k set when the pixel was valid k + 1 frames ago (bit 0: the
    previous frame).
    """
    persistence = check_int('persistence', persistence, 0, 8)
    history = np.arange(256, dtype=np.uint16)
    if persistence == 0:
        return np.zeros(256, dtype=bool)
    if persistence == 8:
        return np.ones(256, dtype=bool)
    window, needed = _PERSISTENCE_RULES[persistence]
    bits = (history[:, None] >> np.arange(window)) & 1
    return bits.sum(axis=1) >= needed


class TemporalFilter:
    """
    Stateful temporal filter over an organized depth image or cloud (vectorised per pixel).

    apply_depth: (H, W) depth [m], 0 or non-finite = no depth.
    apply_planes: (3, H, W) x, y, z planes [m] in the camera optical frame with an (H, W)
    validity mask; z is filtered and x, y scaled along each pixel's ray.
    apply_xyz: the same for an (H, W, 3) cloud.
    A change of resolution or of input kind starts a new history (as librealsense does on a
    new stream profile).
    """

    def __init__(self, config: TemporalFilterConfig | None = None) -> None:
        self.config = config if config is not None else TemporalFilterConfig()
        self._table = persistence_table(self.config.persistence)
        self._alpha = np.float32(self.config.alpha)
        self._one_minus_alpha = np.float32(1.0) - self._alpha
        self._delta = np.float32(self.config.delta)
        self._unit = np.float32(self.config.depth_unit)
        self._kind = ''
        self._shape: tuple = ()
        self._last = np.zeros((0, 0), np.float32)
        self._history = np.zeros((0, 0), np.uint8)
        self._last_planes = np.zeros((3, 0, 0), np.float32)
        self.frames = 0

    def reset(self) -> None:
        """Forget all history: the next frame passes through unchanged."""
        self._kind = ''
        self._shape = ()
        self.frames = 0

    def _prepare(self, kind: str, shape: tuple) -> None:
        if kind == self._kind and shape == self._shape:
            return
        self._kind, self._shape = kind, shape
        self._last = np.zeros(shape, np.float32)
        self._history = np.zeros(shape, np.uint8)
        if kind == 'planes':
            self._last_planes = np.zeros((3,) + shape, np.float32)
        self.frames = 0

    def _step(self, cur: np.ndarray, cur_valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Advance one frame on (H, W) depth in units (0 where invalid).

        Return the output in units and the (H, W) mask of pixels filled from the history.
        """
        prev = self._last
        prev_valid = prev > 0
        agree = np.abs(cur - prev) < self._delta
        agree &= cur_valid
        agree &= prev_valid
        filtered = cur * self._alpha
        filtered += prev * self._one_minus_alpha
        if self.config.quantize:
            np.floor(filtered, out=filtered)
        out = np.where(agree, filtered, cur)
        self._last = np.where(cur_valid, out, prev)
        fill = self._table[self._history]
        fill &= prev_valid
        fill &= ~cur_valid
        np.copyto(out, prev, where=fill)
        history = np.left_shift(self._history, 1)
        history[cur_valid & ~agree] = 0
        history |= cur_valid
        self._history = history
        self.frames += 1
        return out, fill

    def apply_depth(self, depth) -> np.ndarray:
        """Filter one (H, W) depth image [m]; return the filtered (H, W) float32 image [m]."""
        depth = organized_depth(depth)
        if not self.config.enabled:
            return np.where(np.isfinite(depth) & (depth > 0), depth, np.float32(0))
        self._prepare('depth', depth.shape)
        cur_valid = np.isfinite(depth) & (depth > 0)
        cur = np.where(cur_valid, depth, np.float32(0)) / self._unit
        if self.config.quantize:
            np.rint(cur, out=cur)
            cur_valid &= cur > 0
        out, _ = self._step(cur, cur_valid)
        out *= self._unit
        return out

    def apply_planes(self, planes, valid=None) -> tuple[np.ndarray, np.ndarray]:
        """
        Filter one organized cloud given as planes.

        planes: (3, H, W) x, y, z [m], camera optical frame (z is the depth along the ray);
        valid: (H, W) bool or None (then z > 0 and finite).
        Return the filtered (3, H, W) float32 planes (0 where invalid) and their (H, W) mask.
        """
        planes = organized_planes(planes)
        z = planes[2]
        cur_valid = np.isfinite(z) & (z > 0)
        if valid is not None:
            cur_valid &= organized_mask(valid, z.shape)
        if not self.config.enabled:
            out = np.zeros(planes.shape, np.float32)
            np.copyto(out, planes, where=cur_valid)
            return out, cur_valid
        self._prepare('planes', z.shape)
        cur = np.zeros(z.shape, np.float32)
        np.divide(z, self._unit, out=cur, where=cur_valid)
        if self.config.quantize:
            np.rint(cur, out=cur)
            cur_valid &= cur > 0
        out_units, fill = self._step(cur, cur_valid)
        ratio = np.zeros(z.shape, np.float32)
        np.divide(out_units * self._unit, z, out=ratio, where=cur_valid)
        out = np.zeros(planes.shape, np.float32)
        np.multiply(planes, ratio, out=out, where=cur_valid)
        np.copyto(self._last_planes, out, where=cur_valid)
        np.copyto(out, self._last_planes, where=fill)
        return out, cur_valid | fill

    def apply_xyz(self, xyz, valid=None) -> tuple[np.ndarray, np.ndarray]:
        """
        Filter one organized cloud (H, W, 3) [m] in the camera optical frame.

        valid: (H, W) bool or None. Return the filtered (H, W, 3) float32 cloud (0 where
        invalid) and its (H, W) mask; same state as apply_planes.
        """
        xyz = organized_xyz(xyz)
        out, out_valid = self.apply_planes(xyz.transpose(2, 0, 1), valid)
        return np.ascontiguousarray(out.transpose(1, 2, 0)), out_valid

    def __repr__(self) -> str:
        return f'TemporalFilter({self.config!r}, frames={self.frames})'
