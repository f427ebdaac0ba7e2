# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Robot-cell launch: perception_node and planner_node, optionally the RealSense D435 driver.

    ros2 launch placing placing.launch.py camera:=true cell_file:=/path/to/my_cell.yaml
    ros2 launch placing placing.launch.py namespace:=cell1 planner_params:=/path/to/mine.yaml

Every argument is declared below with its description (`ros2 launch placing placing.launch.py
--show-args` lists them): camera, namespace, cell_file, perception_params, planner_params and
planner_file. Both nodes get their parameter file (config/perception.yaml and
config/planner_node.yaml, generated from the nodes' schemas) and the cell file.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription, LogInfo
from launch.conditions import IfCondition
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# name: (default below the package's config folder or a value, description)
ARGUMENTS = {
    'camera': ('false', 'start realsense2_camera (D435) with an organized cloud (true/false)'),
    'namespace': ('', 'namespace of both nodes, e.g. cell1: topics and the place service '
                  'move below /cell1'),
    'cell_file': ('cell.yaml', 'cell description: world frame, container or table, camera '
                  'extrinsic and robot base'),
    'perception_params': ('perception.yaml', 'ROS parameter file of perception_node'),
    'planner_params': ('planner_node.yaml', 'ROS parameter file of planner_node'),
    'planner_file': ('planner.yaml', 'planner settings: robot, IK, support, tree search, '
                     'motion'),
}


def generate_launch_description():
    """Return the launch description of a placing robot cell."""
    config = os.path.join(get_package_share_directory('placing'), 'config')
    actions = [
        DeclareLaunchArgument(name, default_value=(os.path.join(config, default)
                                                   if default.endswith('.yaml') else default),
                              description=description)
        for name, (default, description) in ARGUMENTS.items()]
    cell = {'cell_file': LaunchConfiguration('cell_file')}
    actions.append(Node(
        package='placing', executable='perception_node', name='perception_node',
        namespace=LaunchConfiguration('namespace'), output='screen',
        parameters=[LaunchConfiguration('perception_params'), cell]))
    actions.append(Node(
        package='placing', executable='planner_node', name='planner_node',
        namespace=LaunchConfiguration('namespace'), output='screen',
        parameters=[LaunchConfiguration('planner_params'), cell,
                    {'planner_file': LaunchConfiguration('planner_file')}]))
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
