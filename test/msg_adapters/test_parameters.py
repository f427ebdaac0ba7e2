# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Declared parameters refuse out-of-range values, unknown choices and failed node checks."""

from msg_adapters.parameters import declare_parameters, ParameterSpec
import pytest

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

from rclpy.parameter import Parameter  # noqa: E402

SPECS = [
    ParameterSpec('decimation', 4, 'keep every n-th pixel', '', 1, 8),
    ParameterSpec('max_depth', 1.5, 'working depth', 'm', 0.1, 10.0),
    ParameterSpec('method', 'subsample', 'decimation method',
                  choices=('subsample', 'median_mean')),
    ParameterSpec('topic', '/camera/camera/depth/color/points', 'input topic', read_only=True),
]


def odd_decimation_refused(values):
    return 'decimation 3 is refused by the node' if values['decimation'] == 3 else None


def test_ranges_choices_and_node_checks(ros_context):
    node = rclpy.create_node('params_under_test', context=ros_context)
    try:
        values = declare_parameters(node, SPECS, odd_decimation_refused)
        assert values['decimation'] == 4 and values['method'] == 'subsample'
        descriptor = node.describe_parameter('max_depth')
        assert '[m]' in descriptor.description
        assert descriptor.floating_point_range[0].to_value == 10.0

        def set_one(name, value):
            return node.set_parameters([Parameter(name, value=value)])[0]

        assert not set_one('decimation', 9).successful
        assert not set_one('method', 'mean').successful
        refused = set_one('decimation', 3)
        assert not refused.successful and 'refused by the node' in refused.reason
        assert values['decimation'] == 4
        assert set_one('decimation', 2).successful and values['decimation'] == 2
        assert not set_one('topic', '/other').successful
    finally:
        node.destroy_node()


def test_out_of_range_start_value_is_an_error(ros_context):
    node = rclpy.create_node('params_bad_start', context=ros_context,
                             parameter_overrides=[Parameter('max_depth', value=20.0)])
    try:
        with pytest.raises(Exception, match='max_depth'):
            declare_parameters(node, SPECS)
    finally:
        node.destroy_node()
