# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The obstacle map's switch to its numpy twins.

NUMPY_ONLY: when True, region_caps_and_noise and estimate_obstacles run their numpy twins
(region_caps_and_noise_numpy, estimate_obstacles_numpy) instead of the compiled passes (the
tests compare the two; read at each call, so a test may set it).
"""

NUMPY_ONLY = False
