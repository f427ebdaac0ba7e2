# Generated from placing_planner/parameters.py by `python -m placing_tools.params --write`: edit the schema, not this file.
# The defaults of planner_node: ros2 run placing planner_node --ros-args --params-file <share>/config/planner_node.yaml
# `/**/planner_node` matches the node in any namespace. Units and ranges: `ros2 param describe`.
/**/planner_node:
  ros__parameters:
    # Scene messages to plan in; a relative name resolves in the node's namespace (/cell1/perception_node/scene under __ns:=/cell1) (read-only)
    scene_topic: 'perception_node/scene'
    # cell description; empty: the package config/cell.yaml (read-only)
    cell_file: ''
    # planner settings; empty: the package config/planner.yaml (read-only)
    planner_file: ''
    # a scene received longer ago than this is stale; 0 never [s] (0.0 .. 86400.0)
    max_scene_age: 10.0
    # seed of the random generator of every request (same seed, scene and request: same placement) (0 .. 2147483647)
    seed: 0
    # requests planned at the same time (one planner each) (1 .. 16) (read-only)
    planners: 2
    # publish candidate footprints on ~/markers
    publish_markers: true
