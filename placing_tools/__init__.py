# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Tools a robot cell runs beside the nodes: a rosbag2 player and the place client."""
