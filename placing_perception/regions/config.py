# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The region filter's settings and the verdict on each candidate region."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from placing_perception.errors import ConfigError
from placing_perception.validation import check_number

__all__ = ['RegionFilterConfig', 'RegionCandidate']


@dataclass(frozen=True)
class RegionFilterConfig:
    """
    Post-filter bounds.

    max_tilt: plane tilt [rad] (thesis 0.08); max_curvature: surface variation [1] (thesis
    0.02); min_area: outline area [m^2] (0.0003: the r = 2.5 cm can lids of 4.1.2 are perceived
    as 4-9 cm^2 through the film); min_height: regions lower than this world z are dropped [m]
    (-1: none, the floor being z = 0; the thesis's single-object experiments ignore the layer
    of boxes the object stands on). With a NoiseEstimate (see the module docstring):
    trim_sigmas [1] and trim_min [m]: plane-residual cut; merge_gap [grid pixels],
    merge_sigmas [1], merge_min [m]: fragment merge; tilt_sigmas [1]: slack of the tilt test,
    in standard errors of the fitted normal, up to max_tilt_noisy [rad]; max_bend [1/m] and
    bend_sigmas [1]: the bending test (6 1/m: radius 17 cm; the balls and lying cans that must
    not become regions curve by 12 1/m or more, while the spatially correlated noise bends a
    small flat top by up to about 6 1/m on dev at 1x; a flatter real bend passes here and the
    planner's support check judges each placement on it); noise_pixels: grid pixels per
    independent noise sample [1]; grow_steps [grid pixels], grow_sigmas [1]: growth on the
    region planes; merge_share, fragment_share [1], held_gap [grid pixels]: the merge after growth;
    local_radius [grid pixels] (0: off) and local_sigmas [1]: the windowed residual test;
    band_gap [grid pixels] (0: off), band_sigmas and band_off_share [1]: the merge across
    bands without depth; occluder_gap [grid pixels] (0: off) and occluder_behind_share [1]:
    the merge across bands of occluders (points in front of the plane, see
    _occluder_pairs); surround_radius [grid pixels] (0: off), surround_share [1],
    surround_sigmas [1], surround_depth_sigmas [1], surround_step_sigmas [1] and
    surround_rise [1]: the test of what surrounds a region (see _rounded); max_arch [1/m] and
    arch_sigmas [1]: the arch test (the curvature across the minor axis, see _bending);
    slack_arch_sigmas [1] (0: off): a region that passes the tilt test only by its noise slack
    (tilted by more than max_tilt) is rejected as 'arched' when it is convex across its minor
    axis by at least this many standard errors of that curvature.
    """

    max_tilt: float = 0.08
    max_curvature: float = 0.02
    min_area: float = 0.0003
    min_height: float = -1.0
    trim_sigmas: float = 3.0
    trim_min: float = 0.004
    merge_gap: int = 1
    merge_sigmas: float = 4.0
    merge_min: float = 0.001
    tilt_sigmas: float = 2.0
    max_tilt_noisy: float = 0.12
    max_bend: float = 6.0
    bend_sigmas: float = 2.5
    noise_pixels: float = 4.0
    grow_steps: int = 2
    grow_sigmas: float = 3.0
    merge_share: float = 0.9
    held_gap: int = 1
    fragment_share: float = 0.25
    local_radius: int = 2
    local_sigmas: float = 3.0
    band_gap: int = 4
    band_sigmas: float = 6.0
    band_off_share: float = 0.2
    occluder_gap: int = 0
    occluder_behind_share: float = 0.02
    surround_radius: int = 6
    surround_share: float = 0.8
    surround_sigmas: float = 5.0
    surround_depth_sigmas: float = 2.0
    surround_step_sigmas: float = 2.0
    surround_rise: float = 1.0
    max_arch: float = 16.0
    arch_sigmas: float = 3.0
    slack_arch_sigmas: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, 'max_tilt',
                           check_number('max_tilt', self.max_tilt, 0.0, np.pi / 2))
        object.__setattr__(self, 'max_curvature',
                           check_number('max_curvature', self.max_curvature, 0.0, 1.0 / 3.0))
        object.__setattr__(self, 'min_area', check_number('min_area', self.min_area, 0.0))
        if np.isnan(self.min_height):
            raise ConfigError('min_height must be a number (-1: none below the floor)')
        for name in ('trim_sigmas', 'merge_sigmas', 'tilt_sigmas', 'bend_sigmas',
                     'surround_sigmas', 'surround_depth_sigmas', 'surround_step_sigmas',
                     'surround_rise', 'arch_sigmas', 'slack_arch_sigmas'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 100.0))
        for name in ('trim_min', 'merge_min'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 1.0))
        for name in ('max_bend', 'max_arch'):
            object.__setattr__(self, name, check_number(name, getattr(self, name), 0.0, 1e4))
        object.__setattr__(self, 'max_tilt_noisy',
                           check_number('max_tilt_noisy', self.max_tilt_noisy, 0.0, np.pi / 2))
        object.__setattr__(self, 'noise_pixels',
                           check_number('noise_pixels', self.noise_pixels, 1.0, 1e3))
        for name, high in (('held_gap', 16), ('grow_steps', 64), ('local_radius', 8),
                           ('band_gap', 16), ('occluder_gap', 64), ('surround_radius', 16)):
            value = getattr(self, name)
            if int(value) != value or not 0 <= value <= high:
                raise ConfigError(f'{name} must be an integer in 0..{high}, got {value!r}')
        object.__setattr__(self, 'fragment_share',
                           check_number('fragment_share', self.fragment_share, 0.0, 1.0))
        object.__setattr__(self, 'merge_share',
                           check_number('merge_share', self.merge_share, 0.0, 1.0))
        object.__setattr__(self, 'surround_share',
                           check_number('surround_share', self.surround_share, 0.0, 1.0))
        object.__setattr__(self, 'grow_sigmas',
                           check_number('grow_sigmas', self.grow_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'local_sigmas',
                           check_number('local_sigmas', self.local_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'band_sigmas',
                           check_number('band_sigmas', self.band_sigmas, 0.0, 100.0))
        object.__setattr__(self, 'band_off_share',
                           check_number('band_off_share', self.band_off_share, 0.0, 1.0))
        object.__setattr__(self, 'occluder_behind_share',
                           check_number('occluder_behind_share', self.occluder_behind_share,
                                        0.0, 1.0))
        if int(self.merge_gap) != self.merge_gap or not 0 <= self.merge_gap <= 8:
            raise ConfigError(f'merge_gap must be an integer in 0..8, got {self.merge_gap!r}')


@dataclass(frozen=True)
class RegionCandidate:
    """
    One HoPE region and the post-filter's verdict.

    label, points, tilt [rad], curvature [1], area [m^2] (nan when not computed), accepted,
    reason ('' when accepted; else 'degenerate' (points on a line), 'height' (below
    min_height), 'tilt', 'curvature', 'bent' (the quadratic fit's bending), 'outside' (on
    the container's wall tops), 'rounded' (its surroundings fall away smoothly on every side,
    see _rounded), 'arched' (it falls away on both sides of its minor axis: the top of a
    lying can; or it needs the tilt test's noise slack and is convex across that axis, see
    slack_arch_sigmas), 'outline' (no hull) or 'area'); bend, bend_error: the quadratic
    fit's largest principal curvature and its standard error [1/m]; arch, arch_error: its
    curvature across the minor axis (positive: convex) and its standard error [1/m] (0 and
    inf without a noise estimate).
    """

    label: int
    points: int
    tilt: float
    curvature: float
    area: float
    accepted: bool
    reason: str
    bend: float = 0.0
    bend_error: float = float('inf')
    arch: float = 0.0
    arch_error: float = float('inf')
