# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Recorded clouds read back as raw CDR and as organized clouds."""

import pathlib

from msg_adapters.bags import organized_clouds, raw_clouds
import pytest

BAG = pathlib.Path(__file__).resolve().parents[2] / 'bags' / 'toolbox'


def test_raw_and_organized_clouds_of_a_bag():
    if not BAG.is_dir():
        pytest.skip('bags/toolbox not generated')
    raw = list(raw_clouds(BAG, topic='/camera/camera/depth/color/points'))
    assert len(raw) == 10 and all(isinstance(r, bytes) for r, _ in raw)
    assert list(raw_clouds(BAG, topic='/no/such/topic')) == []
    clouds = list(organized_clouds(BAG, limit=3))
    assert len(clouds) == 3
    assert clouds[0].shape == (480, 848) and clouds[0].frame_id == 'camera_depth_optical_frame'
    assert 0.8 < clouds[0].valid.mean() < 1.0
    assert clouds[1].stamp_ns - clouds[0].stamp_ns == pytest.approx(1e9 / 30, abs=1e3)
