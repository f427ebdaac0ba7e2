# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""RViz markers (visualization_msgs/MarkerArray) for scenes and placement candidates."""

from __future__ import annotations

import colorsys

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
import numpy as np
from placing_common.scene import Scene
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

__all__ = ['scene_markers', 'footprint_markers', 'region_colour']


def region_colour(region_id: int) -> tuple[float, float, float]:
    """Return a stable, well separated RGB colour in [0, 1] for an id (golden-ratio hues)."""
    hue = (0.61803398875 * (int(region_id) + 1)) % 1.0
    return colorsys.hsv_to_rgb(hue, 0.85, 0.95)


def _header(frame_id: str, stamp_ns: int):
    return Header(stamp=Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000),
                  frame_id=frame_id)


def _delete_all(header):
    return Marker(header=header, action=Marker.DELETEALL)


def scene_markers(scene: Scene, max_boxes: int = 2000):
    """
    Return a MarkerArray: obstacle cuboids (namespace 'obstacles') and region outlines.

    The array starts with DELETEALL so that boxes and regions of an older scene disappear.
    At most max_boxes cuboids are drawn.
    """
    header = _header(scene.frame_id, scene.stamp_ns)
    markers = [_delete_all(header)]
    for index, (center, size) in enumerate(zip(scene.obstacle_centers[:max_boxes],
                                               scene.obstacle_sizes[:max_boxes])):
        marker = Marker(header=header, ns='obstacles', id=index, type=Marker.CUBE,
                        action=Marker.ADD)
        marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = map(
            float, center)
        marker.pose.orientation.w = 1.0
        marker.scale.x, marker.scale.y, marker.scale.z = (float(max(s, 1e-4)) for s in size)
        marker.color = ColorRGBA(r=0.85, g=0.2, b=0.2, a=0.35)
        markers.append(marker)
    for region in scene.regions:
        r, g, b = region_colour(region.id)
        marker = Marker(header=header, ns='regions', id=int(region.id), type=Marker.LINE_STRIP,
                        action=Marker.ADD)
        marker.pose.orientation.w = 1.0
        marker.scale.x = 0.006
        marker.color = ColorRGBA(r=r, g=g, b=b, a=1.0)
        outline = np.vstack([region.outline, region.outline[:1]]) if len(region.outline) else []
        marker.points = [Point(x=float(x), y=float(y), z=float(region.height) + 0.002)
                         for x, y in outline]
        markers.append(marker)
    return MarkerArray(markers=markers)


def footprint_markers(frame_id: str, stamp_ns: int, corners: list, scores: list):
    """
    Return a MarkerArray of candidate footprints (namespace 'candidates').

    corners: per candidate a (4, 3) array of the object's bottom face corners in the world
    frame [m]; scores: objective values, best first (the best is drawn thickest, in green).
    """
    header = _header(frame_id, stamp_ns)
    markers = [_delete_all(header)]
    for index, (face, _) in enumerate(zip(corners, scores)):
        marker = Marker(header=header, ns='candidates', id=index, type=Marker.LINE_STRIP,
                        action=Marker.ADD)
        marker.pose.orientation.w = 1.0
        marker.scale.x = 0.008 if index == 0 else 0.003
        marker.color = (ColorRGBA(r=0.1, g=0.9, b=0.2, a=1.0) if index == 0
                        else ColorRGBA(r=0.9, g=0.8, b=0.1, a=0.8))
        face = np.asarray(face, dtype=np.float64).reshape(-1, 3)
        marker.points = [Point(x=float(x), y=float(y), z=float(z))
                         for x, y, z in np.vstack([face, face[:1]])]
        markers.append(marker)
    return MarkerArray(markers=markers)
