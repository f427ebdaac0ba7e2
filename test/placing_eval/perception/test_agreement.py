# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Two perceptions agree on the surfaces they found, however they cut them."""

import numpy as np
from placing_common.scene import Region, Scene
from placing_eval.perception.agreement import AgreementConfig, surface_agreement


def square(index: int, x0: float, y0: float, x1: float, y1: float, height: float) -> Region:
    outline = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return Region(id=index, height=height, centroid=[(x0 + x1) / 2, (y0 + y1) / 2, height],
                  major_axis=[1, 0, 0], minor_axis=[0, 1, 0], area=(x1 - x0) * (y1 - y0),
                  tilt=0.0, curvature=0.0, outline=outline, point_indices=np.zeros(0, np.uint32))


def scene(*regions) -> Scene:
    return Scene(regions=tuple(regions))


def test_four_box_tops_are_found_in_one_plane_that_joins_them():
    # Four touching 20 x 20 cm box tops at 0.2 m against one 40 x 40 cm plane over them.
    ours = scene(*(square(i, x, y, x + 0.2, y + 0.2, 0.2) for i, (x, y) in
                   enumerate([(0, 0), (0.2, 0), (0, 0.2), (0.2, 0.2)])))
    theirs = scene(square(0, 0.0, 0.0, 0.4, 0.4, 0.201))
    agreement = surface_agreement(ours, theirs)
    assert agreement.found_by_other == 1.0 and agreement.found_in_first == 1.0
    # One to one, no box top matches the plane (IoU 0.25).
    assert agreement.one_to_one == 0.0
    assert (agreement.counted, agreement.other) == (4, 1)


def test_a_surface_at_another_height_or_half_covered_is_not_found():
    ours = scene(square(0, 0.0, 0.0, 0.3, 0.3, 0.1), square(1, 0.5, 0.0, 0.8, 0.3, 0.1))
    # The first at 3 cm above ours; the second covered on 40 % of its area only.
    theirs = scene(square(0, 0.0, 0.0, 0.3, 0.3, 0.13), square(1, 0.5, 0.0, 0.62, 0.3, 0.1))
    agreement = surface_agreement(ours, theirs)
    assert agreement.found_by_other == 0.0
    assert agreement.found_in_first == 0.5  # their second lies on our second
    wider = surface_agreement(ours, theirs, AgreementConfig(height_gate=0.04, min_cover=0.35))
    assert wider.found_by_other == 1.0


def test_small_regions_are_not_counted_and_no_region_agrees():
    tiny = square(0, 0.0, 0.0, 0.05, 0.05, 0.1)  # 25 cm^2
    agreement = surface_agreement(scene(tiny), scene())
    assert (agreement.found_by_other, agreement.found_in_first, agreement.counted) == \
        (1.0, 1.0, 0)
    big = square(1, 0.0, 0.0, 0.2, 0.2, 0.1)
    assert surface_agreement(scene(big), scene()).found_by_other == 0.0
