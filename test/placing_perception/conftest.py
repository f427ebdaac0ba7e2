# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Fixtures for the perception tests: a librealsense software depth camera as an oracle."""

from __future__ import annotations

import numpy as np
import pytest


class SoftwareDepthCamera:
    """A pyrealsense2 software_device with one Z16 depth stream; push() returns a depth frame."""

    def __init__(self, rs, width: int, height: int, depth_unit: float) -> None:
        self._rs = rs
        self.depth_unit = depth_unit
        self.width, self.height = width, height
        self.device = rs.software_device()
        self.sensor = self.device.add_sensor('Depth')
        stream = rs.video_stream()
        stream.type = rs.stream.depth
        stream.index = 0
        stream.uid = 0
        stream.width, stream.height = width, height
        stream.fps = 30
        stream.bpp = 2
        stream.fmt = rs.format.z16
        intrinsics = rs.intrinsics()
        intrinsics.width, intrinsics.height = width, height
        intrinsics.fx = intrinsics.fy = 0.9 * width
        intrinsics.ppx, intrinsics.ppy = width / 2, height / 2
        intrinsics.model = rs.distortion.none
        stream.intrinsics = intrinsics
        self.profile = self.sensor.add_video_stream(stream)
        self.sensor.add_read_only_option(rs.option.depth_units, depth_unit)
        self.queue = rs.frame_queue(4, keep_frames=True)
        self.sensor.open(self.profile)
        self.sensor.start(self.queue)
        self._count = 0
        self._alive = []

    def push(self, image: np.ndarray):
        """Inject an (H, W) uint16 image; return the depth frame librealsense delivers."""
        image = np.ascontiguousarray(image, dtype=np.uint16)
        assert image.shape == (self.height, self.width)
        self._alive = [image]
        frame = self._rs.software_video_frame()
        frame.pixels = image
        frame.stride = self.width * 2
        frame.bpp = 2
        frame.timestamp = self._count * 1000.0 / 30
        frame.frame_number = self._count
        frame.domain = self._rs.timestamp_domain.hardware_clock
        frame.profile = self.profile.as_video_stream_profile()
        frame.depth_units = self.depth_unit
        self._count += 1
        self.sensor.on_video_frame(frame)
        return self.queue.wait_for_frame(2000)

    def close(self) -> None:
        """Stop and close the sensor."""
        self.sensor.stop()
        self.sensor.close()


@pytest.fixture
def software_depth_camera():
    """Return a factory camera(width, height, depth_unit=0.001); all are closed afterwards."""
    rs = pytest.importorskip('pyrealsense2')
    cameras = []

    def make(width: int, height: int, depth_unit: float = 0.001) -> SoftwareDepthCamera:
        camera = SoftwareDepthCamera(rs, width, height, depth_unit)
        cameras.append(camera)
        return camera

    yield make
    for camera in cameras:
        camera.close()


@pytest.fixture
def random_planes_and_labels():
    """Return make(seed, count): (3, 60, 80) float32 points near (0.3, -0.2, 0.8) m, labels."""

    def make(seed: int, count: int):
        rng = np.random.default_rng(seed)
        planes = (rng.normal(size=(3, 60, 80)) * 0.05
                  + np.array([0.3, -0.2, 0.8])[:, None, None])
        labels = rng.integers(0, count + 1, size=(60, 80)).astype(np.int32)
        labels[labels == count] = 0  # the last label has no pixel
        return planes.astype(np.float32), labels

    return make
