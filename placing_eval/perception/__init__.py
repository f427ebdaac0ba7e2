# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Perception evaluation: accuracy, benchmark, Open3D baseline, calibration, real data, figures."""
