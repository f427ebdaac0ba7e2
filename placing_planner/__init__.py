# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Placement planner core: a grasped object, a Scene -> a ranked placement and an arm motion.

Pure numpy/scipy with Pinocchio (kinematics), python-fcl (collision) and OMPL (motion); no rclpy
and no message types (the ROS node lives in placing_planner.node). One module per algorithm, each
with a frozen config dataclass; placing_planner.planner chains them.
"""
