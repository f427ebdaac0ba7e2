# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Planner evaluation: baselines, chapter-4 experiments, benchmark and the physics check."""
