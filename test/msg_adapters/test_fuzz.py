# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Generated messages raise nothing but msg_adapters' own errors.

The CI profile runs a few hundred examples per test; `make fuzz` runs the long profile
(PLACING_FUZZ_EXAMPLES, 10,000 by default).
"""

import os

from hypothesis import given, HealthCheck, settings, strategies as st
from msg_adapters.errors import AdapterError
from msg_adapters.place import msg_to_request, msg_to_result
from msg_adapters.pointcloud import pointcloud2_to_organized, pointcloud2_to_points
from msg_adapters.scene import msg_to_scene
import numpy as np
import pytest
from rosbags.typesys import get_typestore, Stores

TYPES = get_typestore(Stores.ROS2_JAZZY).types
EXAMPLES = int(os.environ.get('PLACING_FUZZ_EXAMPLES', '300'))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

field_names = st.sampled_from(['x', 'y', 'z', 'rgb', 'rgba', 'intensity', 'X', ''])
random_fields = st.lists(st.tuples(field_names, st.integers(-4, 40), st.integers(0, 9),
                                   st.integers(0, 3)), max_size=6)
xyz_fields = st.permutations([0, 4, 8]).map(
    lambda offsets: [(name, offset, 7, 1) for name, offset in zip('xyz', offsets)])
fields = st.one_of(random_fields, xyz_fields)


@st.composite
def clouds(draw):
    height = draw(st.integers(0, 6))
    width = draw(st.integers(0, 6))
    point_step = draw(st.integers(0, 32))
    row_step = draw(st.one_of(st.just(point_step * width),
                              st.integers(0, 200)))
    size = draw(st.one_of(st.just(height * row_step), st.integers(0, 1200)))
    data = np.frombuffer(draw(st.binary(min_size=size, max_size=size)), dtype=np.uint8)
    header = TYPES['std_msgs/msg/Header'](
        stamp=TYPES['builtin_interfaces/msg/Time'](sec=draw(st.integers(0, 2**31 - 1)),
                                                   nanosec=draw(st.integers(0, 10**9 - 1))),
        frame_id=draw(st.text(max_size=8)))
    point_fields = [TYPES['sensor_msgs/msg/PointField'](name=n, offset=o, datatype=d, count=c)
                    for n, o, d, c in draw(fields)]
    return TYPES['sensor_msgs/msg/PointCloud2'](
        header=header, height=height, width=width, fields=point_fields,
        is_bigendian=draw(st.booleans()), point_step=point_step, row_step=row_step,
        data=data, is_dense=draw(st.booleans()))


@FUZZ
@given(clouds(), st.integers(1, 5))
def test_cloud_readers_raise_only_adapter_errors(msg, stride):
    try:
        cloud = pointcloud2_to_organized(msg, stride=stride)
    except AdapterError:
        pass
    else:
        assert cloud.xyz.shape[:2] == cloud.valid.shape
        assert cloud.xyz.dtype == np.float32
    try:
        points, valid = pointcloud2_to_points(msg)
    except AdapterError:
        pass
    else:
        assert points.shape == (valid.shape[0], 3)


finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=64)


@FUZZ
@given(st.lists(finite_or_not, max_size=10), st.lists(finite_or_not, max_size=10),
       st.lists(st.integers(0, 40), max_size=5), st.integers(0, 12))
def test_scene_reader_raises_only_adapter_errors(centers, sizes, indices, cloud_points):
    pytest.importorskip('placing_interfaces')
    from msg_adapters.pointcloud import points_to_pointcloud2
    from placing_interfaces.msg import HorizontalRegion, Scene
    msg = Scene()
    msg.obstacle_centers = centers
    msg.obstacle_sizes = sizes
    msg.regions = [HorizontalRegion(id=1, point_indices=indices)]
    msg.support_cloud = points_to_pointcloud2(np.zeros((cloud_points, 3)), frame_id='world',
                                              stamp_ns=0)
    try:
        scene = msg_to_scene(msg)
    except AdapterError:
        pass
    else:
        assert scene.obstacle_centers.shape == scene.obstacle_sizes.shape


@FUZZ
@given(st.lists(finite_or_not, min_size=7, max_size=7), st.integers(0, 255),
       st.integers(0, 2**32 - 1))
def test_service_readers_raise_only_adapter_errors(pose, status, candidates):
    pytest.importorskip('placing_interfaces')
    from placing_interfaces.msg import PlacementCandidate
    from placing_interfaces.srv import PlaceObject
    request = PlaceObject.Request(max_candidates=candidates)
    (request.grasp.position.x, request.grasp.position.y, request.grasp.position.z,
     request.grasp.orientation.x, request.grasp.orientation.y, request.grasp.orientation.z,
     request.grasp.orientation.w) = pose
    try:
        msg_to_request(request)
    except AdapterError:
        pass
    response = PlaceObject.Response(status=status)
    response.candidates = [PlacementCandidate(pose=request.grasp)]
    try:
        msg_to_result(response)
    except AdapterError:
        pass
