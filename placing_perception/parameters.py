# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
perception_node's parameter schema and the PerceptionConfig built from its values.

SCHEMA is the one table of the node's parameters: the node declares it, config/perception.yaml
and the README's table are generated from it (python -m placing_tools.params --write; the tests
compare), and perception_config(SCHEMA.defaults()) equals PerceptionConfig().
"""

from __future__ import annotations

import math

from placing_common.parameters import ParameterSchema, ParameterSpec
from placing_perception.decimation import DecimationConfig, METHODS
from placing_perception.hope import HopeConfig
from placing_perception.normals import NormalConfig
from placing_perception.obstacles import ObstacleConfig
from placing_perception.pipeline import PerceptionConfig
from placing_perception.regions import RegionFilterConfig
from placing_perception.temporal_filter import TemporalFilterConfig
from placing_perception.transform import WorkingVolumeConfig

__all__ = ['SCHEMA', 'D435_TOPIC', 'perception_config']

D435_TOPIC = '/camera/camera/depth/color/points'

SCHEMA = ParameterSchema('perception_node', [
    ParameterSpec('input_topic', D435_TOPIC, 'organized PointCloud2 of the D435 '
                  '(realsense-ros with pointcloud.ordered_pc:=true)', read_only=True),
    ParameterSpec('input_reliability', 'reliable', 'QoS reliability of the subscription; '
                  'reliable matches realsense-ros and delivers large clouds through Fast DDS',
                  choices=('reliable', 'best_effort'), read_only=True),
    ParameterSpec('cell_file', '', 'cell description (world frame, container, camera '
                  'extrinsic); empty: the package config/cell.yaml', read_only=True),
    ParameterSpec('process_latest_only', True, 'process only the newest frame, the others are '
                  'skipped while a frame is processed (true), or every frame in order (false)'),
    ParameterSpec('queue_depth', 10, 'frames kept waiting when processing every frame', '',
                  1, 1000),
    ParameterSpec('expected_frame_id', '', 'frame the clouds must be in; empty: the cell '
                  'camera frame'),
    ParameterSpec('max_points', 4_000_000, 'largest cloud accepted (height x width)',
                  'points', 1, 100_000_000),
    ParameterSpec('max_age', 0.0, 'drop clouds whose stamp is older than this against the '
                  'node clock; 0 disables (recorded bags carry old stamps)', 's', 0.0, 3600.0),
    ParameterSpec('publish_markers', True, 'publish ~/markers for RViz (built only while '
                  'something subscribes to them)'),
    ParameterSpec('marker_period', 0.5, 'shortest time between two ~/markers arrays; 0: one '
                  'per scene', 's', 0.0, 3600.0),
    ParameterSpec('error_log_period', 2.0, 'shortest time between two reports of the same '
                  'kind of bad input (the others are counted)', 's', 0.0, 3600.0),
    ParameterSpec('decimation.factor', 4, 'keep one pixel in factor x factor (thesis: 4)', '',
                  1, 8),
    ParameterSpec('decimation.method', 'subsample', 'subsample (thesis Eq. 3.1) or '
                  "librealsense's block median / mean", choices=METHODS),
    ParameterSpec('temporal.enabled', True, 'run the temporal filter'),
    ParameterSpec('temporal.alpha', 0.4, 'weight of the current frame (librealsense: 0.4)',
                  '', 0.0, 1.0),
    ParameterSpec('temporal.delta', 20.0, 'largest change still smoothed (librealsense: 20)',
                  'depth units (mm)', 0.001, 10000.0),
    ParameterSpec('temporal.persistence', 3, 'hole filling: librealsense persistency index '
                  '(3: valid in 2 of the last 4)', '', 0, 8),
    ParameterSpec('volume.min_depth', 0.1, 'nearest depth kept', 'm', 0.0, 10.0),
    ParameterSpec('volume.max_depth', 1.5, 'farthest depth kept (thesis: 1.5)', 'm', 0.05,
                  10.0),
    ParameterSpec('volume.margin', 0.01, 'growth of the container (or table) footprint kept in '
                  'x and y; negative shrinks it', 'm', -0.2, 0.5),
    ParameterSpec('volume.floor_tolerance', 0.02, 'how far below the floor (table top) '
                  'points are kept (depth noise)', 'm', 0.0, 1.0),
    ParameterSpec('volume.max_height', 0.0, 'highest world z kept; 0: no limit but the depth '
                  'range', 'm', 0.0, 10.0),
    ParameterSpec('obstacles.inflation', 1.10, 'cuboid base inflation k (thesis: 1.10)', '',
                  1.0, 3.0),
    ParameterSpec('obstacles.cell_size', 0.01, 'merge grid cell edge', 'm', 0.001, 0.2),
    ParameterSpec('obstacles.height_step', 0.01, 'box heights rounded up to this', 'm',
                  0.0001, 0.2),
    ParameterSpec('obstacles.shadow_margin', 0.015, 'heights grown by this in x and y, over '
                  "what the sensor's stereo shadow hides beside tall objects", 'm', 0.0, 0.5),
    ParameterSpec('obstacles.region_margin', 0.005, 'region points raise their cell at most to '
                  'their plane plus this', 'm', 0.0, 0.5),
    ParameterSpec('obstacles.cap_sigmas', 3.0, '... plus at least this many standard errors of '
                  "the plane's fitted height at the point (a small region's plane tilts with "
                  'the noise); 0: off', '', 0.0, 100.0),
    ParameterSpec('obstacles.fill_unobserved_only', True, 'the shadow margin fills only cells '
                  'that have no points of their own'),
    ParameterSpec('obstacles.own_points', True, 'a cell takes the heights of its own points'),
    ParameterSpec('obstacles.edge_step', 0.02, 'a block spanning more height than this does not '
                  'raise cells that have points of their own', 'm', 0.0, 1.0),
    ParameterSpec('obstacles.own_slack', 0.005, 'a point outside every region raises its cell '
                  'this much above itself', 'm', 0.0, 0.5),
    ParameterSpec('obstacles.own_slack_sigmas', 2.0, '... or this many noise RMS, whichever is '
                  'larger', '', 0.0, 100.0),
    ParameterSpec('obstacles.ray_slack', True, 'a point outside every region also reaches '
                  "farther out by its noise slack times its ray's horizontal share (the depth "
                  'noise moves it along its ray)'),
    ParameterSpec('obstacles.shadow_run', 16, 'runs of at most this many pixels without depth '
                  'along a row are bridged by the segment between their ends', 'pixels', 0, 256),
    ParameterSpec('obstacles.absorb_pixels', 4, 'points outside every region this close to one '
                  'may join it', 'pixels', 0, 16),
    ParameterSpec('obstacles.absorb_sigmas', 3.5, "... when within this many of the region's "
                  'robust residual spreads of its plane', '', 0.0, 100.0),
    ParameterSpec('obstacles.observed_share', 0.0, 'a cell within this share of the grid '
                  'spacing of a region point at or below its cap is observed (not filled from '
                  'its neighbours; 0: off)', '', 0.0, 1.0),
    ParameterSpec('obstacles.face_sigmas', 3.0, "a point whose ray meets a container wall's "
                  'inner face within this many noise RMS beyond it lies on the face and raises '
                  'nothing, unless a neighbour off the faces reaches its height (0: off)', '',
                  0.0, 100.0),
    ParameterSpec('obstacles.face_depth', 0.02, 'a face point lies at most this far inside '
                  'its face', 'm', 0.0, 0.1),
    ParameterSpec('obstacles.face_stretch', 0.02, 'the wall faces are cut into stretches this '
                  'long, each with a slab as deep and as high as its face points (they stay '
                  'covered)', 'm', 0.001, 10.0),
    ParameterSpec('normals.window_radius', 2.5, 'integral-image window radius at 1 m',
                  'pixels', 0.5, 64.0),
    ParameterSpec('normals.depth_change_factor', 0.02, 'depth edge where a neighbour step '
                  'exceeds this times z^2 (no smoothing across it)', '1/m', 0.0001, 1.0),
    ParameterSpec('normals.max_radius', 4, 'largest window radius', 'pixels', 1, 64),
    ParameterSpec('normals.edge_sigmas', 5.0, 'a depth edge is at least this many noise RMS of '
                  'the frame', '', 0.0, 100.0),
    ParameterSpec('normals.fill_holes', True, 'fill isolated dropouts for the normal windows'),
    ParameterSpec('normals.sparse_min_points', 0, 'a pixel without a window normal (a neighbour '
                  'without depth or beyond a step) gets the normal of a plane fitted to at least '
                  'this many pixels of its window near its depth (0: off, else at least 4)',
                  'points', 0, 1000),
    ParameterSpec('hope.theta_max', 0.28, 'largest normal tilt of a horizontal point (99th '
                  'percentile on a flat floor at 0.85 m; thesis set-up: 0.531)', 'rad', 0.0,
                  1.5707963),
    ParameterSpec('hope.dz_max', 0.005, 'largest height step between joined neighbours', 'm',
                  0.0001, 0.1),
    ParameterSpec('hope.min_points', 20, 'smallest region', 'points', 1, 1_000_000),
    ParameterSpec('hope.connectivity', 4, 'grid neighbours joined', '', 4, 8,
                  choices=(4, 8)),
    ParameterSpec('hope.noise_adaptive', True, "measure each frame's noise and gate by it "
                  '(theta_max and dz_max then only apply without a noise estimate)'),
    ParameterSpec('hope.theta_sigmas', 4.0, 'normal gate in multiples of the expected '
                  'normal-tilt noise', '', 0.0, 100.0),
    ParameterSpec('hope.theta_cap', 0.75, 'largest normal gate', 'rad', 0.0, 1.5707963),
    ParameterSpec('hope.dz_sigmas', 3.5, 'height gate in multiples of the neighbour-difference '
                  'noise', '', 0.0, 100.0),
    ParameterSpec('hope.dz_cap', 0.03, 'largest height gate', 'm', 0.0, 1.0),
    ParameterSpec('hope.attach_steps', 2, 'points without a normal join a neighbouring region '
                  'this many grid steps out', 'pixels', 0, 16),
    ParameterSpec('regions.max_tilt', 0.08, 'largest plane tilt (thesis: 0.08)', 'rad', 0.0,
                  1.5707963),
    ParameterSpec('regions.max_curvature', 0.02, 'largest surface variation (thesis: 0.02)',
                  '', 0.0, 0.3333),
    ParameterSpec('regions.min_area', 0.0003, 'smallest region outline area', 'm^2', 0.0,
                  10.0),
    ParameterSpec('regions.min_height', -1.0, 'regions lower than this world z are ignored '
                  '(-1: none below the floor)', 'm', -1.0, 5.0),
    ParameterSpec('regions.trim_sigmas', 3.0, 'plane-residual cut, in noise RMS', '', 0.0,
                  100.0),
    ParameterSpec('regions.trim_min', 0.004, 'smallest plane-residual cut', 'm', 0.0, 1.0),
    ParameterSpec('regions.merge_gap', 1, 'fragments this close may merge', 'pixels', 0, 8),
    ParameterSpec('regions.merge_sigmas', 4.0, 'fragments merge when their planes agree within '
                  'this many standard errors', '', 0.0, 100.0),
    ParameterSpec('regions.merge_min', 0.001, 'height difference always allowed for a merge',
                  'm', 0.0, 1.0),
    ParameterSpec('regions.tilt_sigmas', 2.0, 'slack of the tilt test, in standard errors of '
                  'the fitted normal', '', 0.0, 100.0),
    ParameterSpec('regions.max_tilt_noisy', 0.12, 'largest tilt bound with the slack', 'rad',
                  0.0, 1.5707963),
    ParameterSpec('regions.max_bend', 6.0, 'a region bent more than this is rejected ...',
                  '1/m', 0.0, 10000.0),
    ParameterSpec('regions.bend_sigmas', 2.5, '... when the bend is this significant (standard '
                  'errors)', '', 0.0, 100.0),
    ParameterSpec('regions.noise_pixels', 4.0, 'grid pixels per independent noise sample', '',
                  1.0, 1000.0),
    ParameterSpec('regions.grow_steps', 2, 'regions grow on their own planes this many pixels',
                  'pixels', 0, 64),
    ParameterSpec('regions.grow_sigmas', 3.0, '... taking points within this many robust '
                  'residual spreads of the plane', '', 0.0, 100.0),
    ParameterSpec('regions.merge_share', 0.9, 'a fragment merges into a neighbour whose plane '
                  'holds this share of its points', '', 0.0, 1.0),
    ParameterSpec('regions.held_gap', 1, '... when they come this close', 'pixels', 0, 16),
    ParameterSpec('regions.fragment_share', 0.25, '... and it has at most this share of its '
                  "neighbour's points", '', 0.0, 1.0),
    ParameterSpec('regions.local_radius', 2, "a region's points whose window of this radius "
                  'rises off its plane are dropped (0: never) ...', 'pixels', 0, 8),
    ParameterSpec('regions.local_sigmas', 3.0, '... by more than this many standard errors of '
                  "the window's mean residual", '', 0.0, 100.0),
    ParameterSpec('regions.band_gap', 4, 'regions this close that do not touch merge across '
                  'a band without depth (0: never) ...', 'pixels', 0, 16),
    ParameterSpec('regions.band_sigmas', 6.0, '... when the larger plane holds merge_share of '
                  "the smaller one's points within this many robust residual spreads ...", '',
                  0.0, 100.0),
    ParameterSpec('regions.band_off_share', 0.2, '... and at most this share of the band '
                  'between them is valid points off both planes by as much', '', 0.0, 1.0),
    ParameterSpec('regions.occluder_gap', 0, 'regions of one plane farther apart than band_gap '
                  'merge across a band of this half-width that shows no depth or points in '
                  'front of the plane (0: never) ...', 'pixels', 0, 64),
    ParameterSpec('regions.occluder_behind_share', 0.02, '... when at most this share of the '
                  'band is valid points behind a plane (a gap, a hole, a step down)', '', 0.0,
                  1.0),
    ParameterSpec('regions.surround_radius', 6, 'a region too small for its own bending test '
                  'is rejected when its surroundings fall away smoothly this many pixels out '
                  '(a ball, a lying can; 0: never) ...', 'pixels', 0, 16),
    ParameterSpec('regions.surround_share', 0.8, '... on at least this share of its edge '
                  '...', '', 0.0, 1.0),
    ParameterSpec('regions.surround_sigmas', 5.0, '... and lie below its plane by more than '
                  'this many standard errors of their mean ...', '', 0.0, 100.0),
    ParameterSpec('regions.surround_depth_sigmas', 2.0, '... and this many noise RMS of a point',
                  '', 0.0, 100.0),
    ParameterSpec('regions.surround_step_sigmas', 2.0, 'a pixel continues a surface when it '
                  'differs from a neighbour by at most this many neighbour-difference RMS ...',
                  '', 0.0, 100.0),
    ParameterSpec('regions.surround_rise', 1.0, '... plus this slope times their horizontal '
                  'distance', '', 0.0, 100.0),
    ParameterSpec('regions.max_arch', 16.0, 'a region curved across its minor axis more than '
                  'this, falling away on both sides (a lying can), is rejected ...', '1/m', 0.0,
                  10000.0),
    ParameterSpec('regions.arch_sigmas', 3.0, '... when the curvature is this significant '
                  "(standard errors from the region's own fit residual)", '', 0.0, 100.0),
    ParameterSpec('regions.slack_arch_sigmas', 1.0, 'a region tilted beyond max_tilt (passing '
                  'by the noise slack) is rejected as arched when it is convex across its '
                  'minor axis by this many standard errors (0: off)', '', 0.0, 100.0),
])


def perception_config(values: dict, stride_in_adapter: bool = False) -> PerceptionConfig:
    """
    Build the frozen PerceptionConfig from parameter values ({dotted name: value}).

    Every `section.field` parameter sets that field of that section's dataclass; fields that
    are not parameters keep their defaults. With stride_in_adapter the plain subsampling
    happens while reading the message (no copy), and the pipeline's decimation factor is 1.
    """
    sections: dict = {}
    for name, value in values.items():
        section, dot, leaf = name.partition('.')
        if dot and section in _SECTIONS:
            sections.setdefault(section, {})[leaf] = value
    volume = sections.get('volume', {})
    if 'max_height' in volume:
        volume['max_height'] = volume['max_height'] or math.inf  # 0: no limit
    decimation = sections.get('decimation', {})
    if stride_in_adapter and decimation.get('method', 'subsample') == 'subsample':
        decimation['factor'] = 1
    return PerceptionConfig(**{section: cls(**sections.get(section, {}))
                               for section, cls in _SECTIONS.items()})


_SECTIONS = {'decimation': DecimationConfig, 'temporal': TemporalFilterConfig,
             'volume': WorkingVolumeConfig, 'obstacles': ObstacleConfig, 'normals': NormalConfig,
             'hope': HopeConfig, 'regions': RegionFilterConfig}
