# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Perception core: organized D435 cloud -> obstacle cuboids and horizontal support regions.

Pure numpy/scipy; no rclpy and no message types (the ROS node lives in placing_perception.node).
One module per stage, each with a frozen config dataclass; placing_perception.pipeline chains them.
"""
