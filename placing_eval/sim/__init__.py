# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Synthetic RealSense D435 recordings of the thesis's chapter-4 scenes, with ground truth.

Scenes are triangle meshes of the known roller container and the objects of chapter 4, ray cast
from the camera pose of config/cell.yaml; a D435 noise model turns the exact depth into what
realsense-ros publishes with pointcloud.ordered_pc:=true. `python -m placing_eval.sim.generate`
writes one rosbag2 per scene with its ground truth and a picture.
"""
