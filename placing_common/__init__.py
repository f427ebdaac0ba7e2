# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Plain data types shared by the perception and planner cores (numpy only, no ROS)."""
