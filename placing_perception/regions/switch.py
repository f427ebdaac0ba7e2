# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The region kernels' switch to their numpy twins.

NUMPY_ONLY: when True, every compiled pass of placing_perception.regions runs its numpy twin
instead (the kernels' tests compare the two; read at each call, so a test may set it).
"""

NUMPY_ONLY = False
