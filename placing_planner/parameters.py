# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
planner_node's parameter schema.

SCHEMA is the one table of the node's ROS parameters: the node declares it,
config/planner_node.yaml and the README's table are generated from it (python -m
placing_tools.params --write; the tests compare). The planner's own settings (robot, IK,
search, motion) are in the planner file (config/planner.yaml,
placing_planner.planner.load_planner_config), named by `planner_file`.
"""

from __future__ import annotations

from placing_common.parameters import ParameterSchema, ParameterSpec

__all__ = ['SCHEMA']

SCHEMA = ParameterSchema('planner_node', [
    ParameterSpec('scene_topic', 'perception_node/scene', 'Scene messages to plan in; a '
                  "relative name resolves in the node's namespace (/cell1/perception_node/"
                  'scene under __ns:=/cell1)', read_only=True),
    ParameterSpec('cell_file', '', 'cell description; empty: the package config/cell.yaml',
                  read_only=True),
    ParameterSpec('planner_file', '', 'planner settings; empty: the package '
                  'config/planner.yaml', read_only=True),
    ParameterSpec('max_scene_age', 10.0, 'a scene received longer ago than this is stale; '
                  '0 never', 's', 0.0, 86400.0),
    ParameterSpec('seed', 0, 'seed of the random generator of every request (same seed, '
                  'scene and request: same placement)', '', 0, 2**31 - 1),
    ParameterSpec('planners', 2, 'requests planned at the same time (one planner each)', '',
                  1, 16, read_only=True),
    ParameterSpec('publish_markers', True, 'publish candidate footprints on ~/markers'),
])
