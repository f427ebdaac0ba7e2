# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Tools around the placing nodes: a rosbag2 player for machines without rosbag2."""
