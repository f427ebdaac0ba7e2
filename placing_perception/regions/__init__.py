# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Post-filter of HoPE's regions and their descriptors (thesis 3.3.2).

Per region: the least-squares plane (the covariance's eigenvector of the smallest eigenvalue);
tilt = angle between its normal and +z, rejected above max_tilt (thesis: 0.08 rad; the thesis
writes 5.0 degrees, 0.08 rad is 4.6 degrees); curvature l0 / (l0 + l1 + l2) of the covariance
eigenvalues (Eq. 3.3), rejected above max_curvature (thesis: 0.02); area of the convex outline,
rejected below min_area. Accepted regions become placing_common.scene.Region with their height,
centroid, horizontal principal axes, outline, tilt, curvature and point indices.

What these tests can and cannot reject: the tilt test catches a plane tilted by more than
max_tilt; the curvature of a spherical cap of angular radius a (rim normal tilt a) is about
a^2 / 24, 0.012 at a = theta_max = 0.531 rad, so a cap whose normals all pass HoPE's normal test
also passes a 0.02 curvature bound; a cap is only rejected when its region is cut off-centre
(then it is tilted) or spans more than about 0.7 rad.

With the frame's NoiseEstimate (placing_perception.normals.estimate_noise) the regions are first
refined (refine_labels): each region's plane is fitted on its points near its median height
(a level face that HoPE joined to a ramp, a plank on the floor, keeps its own level), every
region's points farther from that plane than trim_sigmas times the expected noise at their
depth or the region's own robust residual spread are dropped, and so are the points whose
(2 local_radius + 1)^2 window of the region's pixels rises off the plane by more than
local_sigmas standard errors of a window mean (a ramp's foot, a blurred rim); the rest is
split into connected pieces (a region that crept from a level face over a curved or sloped rim
loses the rim), pieces with fewer than min_points are dropped; then fragments of one plane are
merged:
regions whose pixels come within merge_gap grid pixels of each other and whose planes agree
at the midpoint of their centroids within merge_sigmas standard errors of the two heights (or
merge_min, or one neighbour-difference RMS at their depth, for a sensor's systematic errors).
After the merge the regions grow on their own planes (grow_steps times, a 4-neighbour outside
every region joins when it lies within grow_sigmas robust residual spreads of the plane, the
spread at most the frame's typical one at the region's depth), and a fragment (at most
fragment_share of a neighbour's points, within held_gap pixels) joins the neighbour whose plane
holds merge_share of its points; regions within band_gap pixels join whatever their sizes
when the larger plane holds merge_share of the smaller one within band_sigmas robust residual
spreads and at most band_off_share of the band between them is valid points off both planes
(the rest without depth or on a plane: a far floor cut by dropouts is one surface, two boxes
of one height parted by a visible crack are two); with occluder_gap, regions of one plane
farther apart than band_gap join across a band (within occluder_gap pixels of both) that
shows no depth or points in front of the plane as seen from the camera, an object standing on
the surface that hides it, with at most occluder_behind_share of the band behind the plane (a
gap, a hole, a step down). A region that passes the shape tests but
lies on the plane of a neighbour rejected as tilted (within grow_sigmas of its own residual
RMS) is a piece of that ramp and rejected as 'tilt'. Regions with most points beyond the
container's inner footprint (its wall tops) are rejected as 'outside'; the tilt test
also takes the slope of the regression z = a + g . (x, y), which a narrow region's
least-squares normal understates.
The tests then allow for the noise: the tilt bound grows by tilt_sigmas standard errors of the
fitted normal (up to max_tilt_noisy), the surface
variation is taken after removing the expected noise variance, and a quadratic fit
z = a + b x + c y + d x^2 + e x y + f y^2 rejects regions bent by more than max_bend (1 / radius)
with a significance of bend_sigmas standard errors (a ball's cap, a lying can), whatever the
cap's size. Standard errors count one independent sample per noise_pixels grid pixels (the
noise is spatially correlated). A region too small for that bending test to show a bend of
max_bend is also judged by what surrounds it (_rounded): a level face ends in a step or goes
on along its plane, while the top of a ball or of a lying can goes on smoothly downwards on
every side; such a region is rejected as 'rounded'. A narrow strip along a lying can's top
shows no significant bend of max_bend in its worse-determined axis, but its curvature across
its minor axis, taken from the same fit, is a single well-posed quantity: a region curved
across it by more than max_arch (falling away on both sides) with a significance of
arch_sigmas standard errors is rejected as 'arched'; the error counts the fit's own residual
RMS (one independent sample per noise_pixels grid pixels), not the frame's noise at the
region's depth, which a coarse grid's neighbour differences inflate with the slopes among them.
The tilt test's noise slack is for level pieces that the noise tilts: a region tilted beyond
max_tilt that is also convex across its minor axis by slack_arch_sigmas standard errors (an
off-centre cut of a ball's cap or of a lying can's top is both) is rejected as 'arched'.
"""

from __future__ import annotations

import numpy as np
from placing_perception.normals import NoiseEstimate
from placing_perception.regions.config import RegionCandidate, RegionFilterConfig
from placing_perception.regions.describe import describe_regions
from placing_perception.regions.merge import _band_counts, _grow_on_planes, _held_shares
from placing_perception.regions.shape import _arch, _surround
from placing_perception.regions.trim import _trim_and_merge

__all__ = ['RegionFilterConfig', 'RegionCandidate', 'describe_regions', 'load_kernels',
           'refine_labels']


def refine_labels(planes, labels, depth, noise: NoiseEstimate,
                  config: RegionFilterConfig | None = None, min_points: int = 1,
                  mask=None, viewpoint=None) -> np.ndarray:
    """
    Trim, merge and grow HoPE's regions (see the module docstring); return (H, W) int32 labels.

    planes: (3, H, W) world x, y, z [m]; labels: (H, W) int, 0 = none; depth: (H, W) optical
    z [m]; min_points: pieces smaller than this are dropped; mask: (H, W) bool valid points
    (None: no growth); viewpoint: (3,) camera origin in the world [m] (None: above every
    region's plane), the side of a plane that occluders are on.
    """
    labels = _trim_and_merge(planes, labels, depth, noise, config, min_points)
    if mask is not None:
        config = config if config is not None else RegionFilterConfig()
        labels = _grow_on_planes(planes, labels, np.asarray(mask, bool), config, depth, noise,
                                 viewpoint)
    return labels


def load_kernels() -> None:
    """
    Compile (or load from numba's cache) the kernels a warm-up frame leaves out.

    The surround test runs only on regions too small for their own bending test, which the
    pipeline's synthetic warm-up frame does not have, nor two pieces of one plane.
    """
    one, indices = np.zeros(1), np.ones(1, np.int64)
    labels = np.zeros((2, 2), np.int32)
    _surround(labels, np.zeros((2, 2), np.float32), np.zeros((3, 2, 2), np.float32),
              np.zeros(1, np.int64), np.zeros(2, np.int64), np.zeros((1, 3)), one, one, one,
              0.0, 1.0, np.zeros(1, bool), 1)
    # The merges across bands and the held shares run only where two pieces of a plane meet.
    _band_counts(labels, np.zeros((2, 2), bool), np.zeros((3, 4), np.float32),
                 np.zeros((1, 3)), one, one, one, indices, indices, 1)
    _arch(np.zeros((1, 6)), np.zeros((1, 6, 6)), np.zeros((1, 6)), np.zeros((1, 2)), one, one,
          4.0)
    _held_shares(np.zeros(1, np.int64), np.zeros(2, np.int64), np.zeros((3, 2), order='F'),
                 np.zeros((2, 3), order='F'), one, one, one, np.zeros(0, np.int64),
                 np.zeros(0, np.int64))
