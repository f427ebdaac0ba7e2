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
from placing_perception.jit import kernel
from placing_perception.validation import (check_flag, check_int, check_number, organized_depth,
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
        object.__setattr__(self, 'quantize', check_flag('quantize', self.quantize))
        object.__setattr__(self, 'enabled', check_flag('enabled', self.enabled))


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
    Stateful temporal filter over an organized depth image or cloud (one compiled pass).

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

    def _state(self) -> tuple:
        return (self._last, self._history, self._table, self._alpha, self._one_minus_alpha,
                self._delta, self._unit, self.config.quantize)

    def apply_depth(self, depth) -> np.ndarray:
        """Filter one (H, W) depth image [m]; return the filtered (H, W) float32 image [m]."""
        depth = organized_depth(depth)
        if not self.config.enabled:
            return np.where(np.isfinite(depth) & (depth > 0), depth, np.float32(0))
        self._prepare('depth', depth.shape)
        out = np.empty(depth.shape, np.float32)
        _filter_depth(depth, np.ones((1, 1), bool), out, *self._state())
        self.frames += 1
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
        if valid is not None:
            valid = organized_mask(valid, z.shape)
        if not self.config.enabled:
            cur_valid = np.isfinite(z) & (z > 0)
            if valid is not None:
                cur_valid &= valid
            out = np.zeros(planes.shape, np.float32)
            np.copyto(out, planes, where=cur_valid)
            return out, cur_valid
        self._prepare('planes', z.shape)
        out = np.empty(planes.shape, np.float32)
        out_valid = np.empty(z.shape, bool)
        given = valid if valid is not None else np.ones((1, 1), bool)
        _filter_planes(planes, given, valid is not None, self._last_planes, out, out_valid,
                       *self._state())
        self.frames += 1
        return out, out_valid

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


@kernel
def _step_pixel(cur, cur_valid, i, j, last, history, table, alpha, one_minus_alpha, delta,
                quantize):
    """
    Advance pixel (i, j) one frame; cur: its depth [units] (0 when not cur_valid).

    Update last and history in place; return (output [units], filled from the history).
    """
    prev = last[i, j]
    prev_valid = prev > 0
    agree = cur_valid and prev_valid and abs(cur - prev) < delta
    out = cur
    if agree:
        out = cur * alpha + prev * one_minus_alpha
        if quantize:
            out = np.floor(out)
    fill = False
    if cur_valid:
        last[i, j] = out
    else:
        fill = prev_valid and table[history[i, j]]
        if fill:
            out = prev
    shifted = np.uint8((history[i, j] << 1) & 0xFF)
    if cur_valid:
        shifted = np.uint8(shifted | 1) if agree else np.uint8(1)
    history[i, j] = shifted
    return out, fill


@kernel
def _measure(z, given, use_given, i, j, unit, quantize):
    """Return pixel (i, j)'s depth in units (0 when invalid) and its validity."""
    ok = np.isfinite(z) and z > 0
    if use_given:
        ok = ok and given[i, j]
    cur = z / unit if ok else np.float32(0)
    if quantize:
        cur = np.rint(cur)
        ok = ok and cur > 0
    return cur, ok


@kernel
def _filter_depth(depth, no_mask, out, last, history, table, alpha, one_minus_alpha, delta, unit,
                  quantize):
    """One frame of the filter on an (H, W) depth image [m]; out: (H, W) filtered [m]."""
    height, width = depth.shape
    for i in range(height):
        for j in range(width):
            cur, ok = _measure(depth[i, j], no_mask, False, i, j, unit, quantize)
            value, _ = _step_pixel(cur, ok, i, j, last, history, table, alpha,
                                   one_minus_alpha, delta, quantize)
            out[i, j] = value * unit


@kernel
def _filter_planes(planes, given, use_given, last_planes, out, out_valid, last, history, table,
                   alpha, one_minus_alpha, delta, unit, quantize):
    """
    One frame of the filter on (3, H, W) planes [m], fused: measure, step, scale x and y.

    given: (H, W) validity when use_given; last_planes: (3, H, W) last filtered point per
    pixel, updated; out, out_valid: (3, H, W) filtered planes (0 where invalid) and mask.
    """
    height, width = planes.shape[1:]
    for i in range(height):
        for j in range(width):
            z = planes[2, i, j]
            cur, ok = _measure(z, given, use_given, i, j, unit, quantize)
            value, fill = _step_pixel(cur, ok, i, j, last, history, table, alpha,
                                      one_minus_alpha, delta, quantize)
            out_valid[i, j] = ok or fill
            if ok:
                ratio = value * unit / z
                for c in range(3):
                    point = planes[c, i, j] * ratio
                    out[c, i, j] = point
                    last_planes[c, i, j] = point
            elif fill:
                for c in range(3):
                    out[c, i, j] = last_planes[c, i, j]
            else:
                for c in range(3):
                    out[c, i, j] = 0
