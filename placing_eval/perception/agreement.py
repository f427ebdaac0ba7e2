# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Whether two perceptions of one frame found the same support surfaces.

A benchmark's speed ratio compares two methods only when they do the same job. Two
segmentations of one scene may cut it differently (the Open3D baseline's RANSAC plane joins four
touching box tops of equal height that the pipeline keeps apart; the pipeline keeps a film's can
lids apart that the baseline joins), so one-to-one matches (IoU) measure the cut, not what was
found. Here a region counts as found by the other side when the other side's regions within
height_gate of its height cover at least min_cover of its outline's area, whatever their number.
Both directions are reported; one-to-one IoU matches beside them.
"""

from __future__ import annotations

from dataclasses import dataclass

from shapely.geometry import Polygon
from shapely.ops import unary_union

__all__ = ['AgreementConfig', 'Agreement', 'surface_agreement']


@dataclass(frozen=True)
class AgreementConfig:
    """
    Matching rules.

    min_area: regions smaller than this are not counted [m^2]; height_gate: the other side's
    regions within this of a region's height may cover it [m]; min_cover: share of a region's
    outline they must cover [1]; min_iou: one-to-one match by intersection over union [1].
    """

    min_area: float = 0.01
    height_gate: float = 0.02
    min_cover: float = 0.5
    min_iou: float = 0.5


@dataclass(frozen=True)
class Agreement:
    """
    How far two scenes' regions agree.

    found_by_other: share of the first scene's regions of at least min_area covered by the
    second's [1]; found_in_first: the same the other way round [1]; one_to_one: share of the
    first scene's regions that one region of the second matches by IoU [1]; counted, other:
    the numbers of regions of at least min_area on each side. A share is 1.0 when its side
    has no such region.
    """

    found_by_other: float
    found_in_first: float
    one_to_one: float
    counted: int
    other: int


def _polygons(scene) -> list:
    """Return [(outline polygon, height [m])] of a scene's regions with a valid outline."""
    out = []
    for region in scene.regions:
        if len(region.outline) < 3:
            continue
        polygon = Polygon(region.outline[:, :2])
        if not polygon.is_valid:
            polygon = polygon.buffer(0)
        if not polygon.is_empty:
            out.append((polygon, float(region.height)))
    return out


def _covered(polygon: Polygon, height: float, others: list, config: AgreementConfig) -> bool:
    near = [p for p, h in others if abs(h - height) <= config.height_gate]
    if not near:
        return False
    share = polygon.intersection(unary_union(near)).area / polygon.area
    return share >= config.min_cover


def _matched_one_to_one(polygon: Polygon, height: float, others: list,
                        config: AgreementConfig) -> bool:
    for other, other_height in others:
        if abs(height - other_height) > config.height_gate or not polygon.intersects(other):
            continue
        union = polygon.union(other).area
        if union > 0 and polygon.intersection(other).area / union >= config.min_iou:
            return True
    return False


def surface_agreement(first, second, config: AgreementConfig = AgreementConfig()) -> Agreement:
    """Return the Agreement of two placing_common.scene.Scene (first: ours, second: theirs)."""
    ours, theirs = _polygons(first), _polygons(second)
    mine = [(p, h) for p, h in ours if p.area >= config.min_area]
    other = [(p, h) for p, h in theirs if p.area >= config.min_area]

    def share(items, against, test) -> float:
        if not items:
            return 1.0
        return sum(test(p, h, against, config) for p, h in items) / len(items)

    return Agreement(found_by_other=share(mine, theirs, _covered),
                     found_in_first=share(other, ours, _covered),
                     one_to_one=share(mine, theirs, _matched_one_to_one),
                     counted=len(mine), other=len(other))
