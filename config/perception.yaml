# Generated from placing_perception/parameters.py by `python -m placing_tools.params --write`: edit the schema, not this file.
# The defaults of perception_node: ros2 run placing perception_node --ros-args --params-file <share>/config/perception.yaml
# `/**/perception_node` matches the node in any namespace. Units and ranges: `ros2 param describe`.
/**/perception_node:
  ros__parameters:
    # organized PointCloud2 of the D435 (realsense-ros with pointcloud.ordered_pc:=true) (read-only)
    input_topic: '/camera/camera/depth/color/points'
    # QoS reliability of the subscription; reliable matches realsense-ros and delivers large clouds through Fast DDS (reliable, best_effort) (read-only)
    input_reliability: 'reliable'
    # cell description (world frame, container, camera extrinsic); empty: the package config/cell.yaml (read-only)
    cell_file: ''
    # process only the newest frame, the others are skipped while a frame is processed (true), or every frame in order (false)
    process_latest_only: true
    # frames kept waiting when processing every frame (1 .. 1000)
    queue_depth: 10
    # frame the clouds must be in; empty: the cell camera frame
    expected_frame_id: ''
    # largest cloud accepted (height x width) [points] (1 .. 100000000)
    max_points: 4000000
    # drop clouds whose stamp is older than this against the node clock; 0 disables (recorded bags carry old stamps) [s] (0.0 .. 3600.0)
    max_age: 0.0
    # publish ~/markers for RViz (built only while something subscribes to them)
    publish_markers: true
    # shortest time between two ~/markers arrays; 0: one per scene [s] (0.0 .. 3600.0)
    marker_period: 0.5
    # shortest time between two reports of the same kind of bad input (the others are counted) [s] (0.0 .. 3600.0)
    error_log_period: 2.0
    decimation:
      # keep one pixel in factor x factor (thesis: 4) (1 .. 8)
      factor: 4
      # subsample (thesis Eq. 3.1) or librealsense's block median / mean (subsample, librealsense)
      method: 'subsample'
    temporal:
      # run the temporal filter
      enabled: true
      # weight of the current frame (librealsense: 0.4) (0.0 .. 1.0)
      alpha: 0.4
      # largest change still smoothed (librealsense: 20) [depth units (mm)] (0.001 .. 10000.0)
      delta: 20.0
      # hole filling: librealsense persistency index (3: valid in 2 of the last 4) (0 .. 8)
      persistence: 3
    volume:
      # nearest depth kept [m] (0.0 .. 10.0)
      min_depth: 0.1
      # farthest depth kept (thesis: 1.5) [m] (0.05 .. 10.0)
      max_depth: 1.5
      # growth of the container (or table) footprint kept in x and y; negative shrinks it [m] (-0.2 .. 0.5)
      margin: 0.01
      # how far below the floor (table top) points are kept (depth noise) [m] (0.0 .. 1.0)
      floor_tolerance: 0.02
      # highest world z kept; 0: no limit but the depth range [m] (0.0 .. 10.0)
      max_height: 0.0
    obstacles:
      # cuboid base inflation k (thesis: 1.10) (1.0 .. 3.0)
      inflation: 1.1
      # merge grid cell edge [m] (0.001 .. 0.2)
      cell_size: 0.01
      # box heights rounded up to this [m] (0.0001 .. 0.2)
      height_step: 0.01
      # heights grown by this in x and y, over what the sensor's stereo shadow hides beside tall objects [m] (0.0 .. 0.5)
      shadow_margin: 0.015
      # region points raise their cell at most to their plane plus this [m] (0.0 .. 0.5)
      region_margin: 0.005
      # ... plus at least this many standard errors of the plane's fitted height at the point (a small region's plane tilts with the noise); 0: off (0.0 .. 100.0)
      cap_sigmas: 3.0
      # the shadow margin fills only cells that have no points of their own
      fill_unobserved_only: true
      # a cell takes the heights of its own points
      own_points: true
      # a block spanning more height than this does not raise cells that have points of their own [m] (0.0 .. 1.0)
      edge_step: 0.02
      # a point outside every region raises its cell this much above itself [m] (0.0 .. 0.5)
      own_slack: 0.005
      # ... or this many noise RMS, whichever is larger (0.0 .. 100.0)
      own_slack_sigmas: 2.0
      # a point outside every region also reaches farther out by its noise slack times its ray's horizontal share (the depth noise moves it along its ray)
      ray_slack: true
      # runs of at most this many pixels without depth along a row are bridged by the segment between their ends [pixels] (0 .. 256)
      shadow_run: 16
      # points outside every region this close to one may join it [pixels] (0 .. 16)
      absorb_pixels: 4
      # ... when within this many of the region's robust residual spreads of its plane (0.0 .. 100.0)
      absorb_sigmas: 3.5
      # a cell within this share of the grid spacing of a region point at or below its cap is observed (not filled from its neighbours; 0: off) (0.0 .. 1.0)
      observed_share: 0.0
      # a point whose ray meets a container wall's inner face within this many noise RMS beyond it lies on the face and raises nothing, unless a neighbour off the faces reaches its height (0: off) (0.0 .. 100.0)
      face_sigmas: 3.0
      # a face point lies at most this far inside its face [m] (0.0 .. 0.1)
      face_depth: 0.02
      # the wall faces are cut into stretches this long, each with a slab as deep and as high as its face points (they stay covered) [m] (0.001 .. 10.0)
      face_stretch: 0.02
    normals:
      # integral-image window radius at 1 m [pixels] (0.5 .. 64.0)
      window_radius: 2.5
      # depth edge where a neighbour step exceeds this times z^2 (no smoothing across it) [1/m] (0.0001 .. 1.0)
      depth_change_factor: 0.02
      # largest window radius [pixels] (1 .. 64)
      max_radius: 4
      # a depth edge is at least this many noise RMS of the frame (0.0 .. 100.0)
      edge_sigmas: 5.0
      # fill isolated dropouts for the normal windows
      fill_holes: true
      # a pixel without a window normal (a neighbour without depth or beyond a step) gets the normal of a plane fitted to at least this many pixels of its window near its depth (0: off, else at least 4) [points] (0 .. 1000)
      sparse_min_points: 0
    hope:
      # largest normal tilt of a horizontal point (99th percentile on a flat floor at 0.85 m; thesis set-up: 0.531) [rad] (0.0 .. 1.5707963)
      theta_max: 0.28
      # largest height step between joined neighbours [m] (0.0001 .. 0.1)
      dz_max: 0.005
      # smallest region [points] (1 .. 1000000)
      min_points: 20
      # grid neighbours joined (4, 8)
      connectivity: 4
      # measure each frame's noise and gate by it (theta_max and dz_max then only apply without a noise estimate)
      noise_adaptive: true
      # normal gate in multiples of the expected normal-tilt noise (0.0 .. 100.0)
      theta_sigmas: 4.0
      # largest normal gate [rad] (0.0 .. 1.5707963)
      theta_cap: 0.75
      # height gate in multiples of the neighbour-difference noise (0.0 .. 100.0)
      dz_sigmas: 3.5
      # largest height gate [m] (0.0 .. 1.0)
      dz_cap: 0.03
      # points without a normal join a neighbouring region this many grid steps out [pixels] (0 .. 16)
      attach_steps: 2
    regions:
      # largest plane tilt (thesis: 0.08) [rad] (0.0 .. 1.5707963)
      max_tilt: 0.08
      # largest surface variation (thesis: 0.02) (0.0 .. 0.3333)
      max_curvature: 0.02
      # smallest region outline area [m^2] (0.0 .. 10.0)
      min_area: 0.0003
      # regions lower than this world z are ignored (-1: none below the floor) [m] (-1.0 .. 5.0)
      min_height: -1.0
      # plane-residual cut, in noise RMS (0.0 .. 100.0)
      trim_sigmas: 3.0
      # smallest plane-residual cut [m] (0.0 .. 1.0)
      trim_min: 0.004
      # fragments this close may merge [pixels] (0 .. 8)
      merge_gap: 1
      # fragments merge when their planes agree within this many standard errors (0.0 .. 100.0)
      merge_sigmas: 4.0
      # height difference always allowed for a merge [m] (0.0 .. 1.0)
      merge_min: 0.001
      # slack of the tilt test, in standard errors of the fitted normal (0.0 .. 100.0)
      tilt_sigmas: 2.0
      # largest tilt bound with the slack [rad] (0.0 .. 1.5707963)
      max_tilt_noisy: 0.12
      # a region bent more than this is rejected ... [1/m] (0.0 .. 10000.0)
      max_bend: 6.0
      # ... when the bend is this significant (standard errors) (0.0 .. 100.0)
      bend_sigmas: 2.5
      # grid pixels per independent noise sample (1.0 .. 1000.0)
      noise_pixels: 4.0
      # regions grow on their own planes this many pixels [pixels] (0 .. 64)
      grow_steps: 2
      # ... taking points within this many robust residual spreads of the plane (0.0 .. 100.0)
      grow_sigmas: 3.0
      # a fragment merges into a neighbour whose plane holds this share of its points (0.0 .. 1.0)
      merge_share: 0.9
      # ... when they come this close [pixels] (0 .. 16)
      held_gap: 1
      # ... and it has at most this share of its neighbour's points (0.0 .. 1.0)
      fragment_share: 0.25
      # a region's points whose window of this radius rises off its plane are dropped (0: never) ... [pixels] (0 .. 8)
      local_radius: 2
      # ... by more than this many standard errors of the window's mean residual (0.0 .. 100.0)
      local_sigmas: 3.0
      # regions this close that do not touch merge across a band without depth (0: never) ... [pixels] (0 .. 16)
      band_gap: 4
      # ... when the larger plane holds merge_share of the smaller one's points within this many robust residual spreads ... (0.0 .. 100.0)
      band_sigmas: 6.0
      # ... and at most this share of the band between them is valid points off both planes by as much (0.0 .. 1.0)
      band_off_share: 0.2
      # regions of one plane farther apart than band_gap merge across a band of this half-width that shows no depth or points in front of the plane (0: never) ... [pixels] (0 .. 64)
      occluder_gap: 0
      # ... when at most this share of the band is valid points behind a plane (a gap, a hole, a step down) (0.0 .. 1.0)
      occluder_behind_share: 0.02
      # a region too small for its own bending test is rejected when its surroundings fall away smoothly this many pixels out (a ball, a lying can; 0: never) ... [pixels] (0 .. 16)
      surround_radius: 6
      # ... on at least this share of its edge ... (0.0 .. 1.0)
      surround_share: 0.8
      # ... and lie below its plane by more than this many standard errors of their mean ... (0.0 .. 100.0)
      surround_sigmas: 5.0
      # ... and this many noise RMS of a point (0.0 .. 100.0)
      surround_depth_sigmas: 2.0
      # a pixel continues a surface when it differs from a neighbour by at most this many neighbour-difference RMS ... (0.0 .. 100.0)
      surround_step_sigmas: 2.0
      # ... plus this slope times their horizontal distance (0.0 .. 100.0)
      surround_rise: 1.0
      # a region curved across its minor axis more than this, falling away on both sides (a lying can), is rejected ... [1/m] (0.0 .. 10000.0)
      max_arch: 16.0
      # ... when the curvature is this significant (standard errors from the region's own fit residual) (0.0 .. 100.0)
      arch_sigmas: 3.0
      # a region tilted beyond max_tilt (passing by the noise slack) is rejected as arched when it is convex across its minor axis by this many standard errors (0: off) (0.0 .. 100.0)
      slack_arch_sigmas: 1.0
