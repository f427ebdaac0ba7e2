# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Robot-cell launch: perception_node and planner_node, optionally the RealSense D435 driver.

    ros2 launch placing placing.launch.py camera:=true cell_file:=/path/to/my_cell.yaml

Arguments: camera (start realsense2_camera with an organized cloud), cell_file (world frame,
container and camera extrinsic; default the package's config/cell.yaml), perception_params and
planner_params (ROS parameter files; default the package's config/perception.yaml and an empty
override), planner_file (planner settings, default config/planner.yaml).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription, LogInfo
from launch.conditions import IfCondition
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Return the launch description of a placing robot cell."""
    share = get_package_share_directory('placing')
    config = os.path.join(share, 'config')
    arguments = [
        DeclareLaunchArgument('camera', default_value='false',
                              description='start realsense2_camera (D435, ordered cloud)'),
        DeclareLaunchArgument('cell_file', default_value=os.path.join(config, 'cell.yaml')),
        DeclareLaunchArgument('perception_params',
                              default_value=os.path.join(config, 'perception.yaml')),
        DeclareLaunchArgument('planner_file', default_value=os.path.join(config, 'planner.yaml')),
    ]
    perception = Node(
        package='placing', executable='perception_node', name='perception_node',
        output='screen',
        parameters=[LaunchConfiguration('perception_params'),
                    {'cell_file': LaunchConfiguration('cell_file')}])
    planner = Node(
        package='placing', executable='planner_node', name='planner_node', output='screen',
        parameters=[{'cell_file': LaunchConfiguration('cell_file'),
                     'planner_file': LaunchConfiguration('planner_file')}])
    actions = arguments + [perception, planner]
    if _has_package('realsense2_camera'):
        actions.append(IncludeLaunchDescription(
            PythonLaunchDescriptionSource(os.path.join(
                get_package_share_directory('realsense2_camera'), 'launch', 'rs_launch.py')),
            launch_arguments={'pointcloud.enable': 'true', 'pointcloud.ordered_pc': 'true',
                              'depth_module.depth_profile': '848x480x30'}.items(),
            condition=IfCondition(LaunchConfiguration('camera'))))
    else:
        actions.append(LogInfo(condition=IfCondition(LaunchConfiguration('camera')),
                               msg='camera:=true but realsense2_camera is not installed'))
    return LaunchDescription(actions)


def _has_package(name: str) -> bool:
    try:
        get_package_share_directory(name)
    except Exception:  # noqa: B902 - PackageNotFoundError differs between versions
        return False
    return True
