# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Evaluation of placing, kept apart from the runtime a robot cell runs.

- `placing_eval.sim`: the synthetic D435 (camera model, noise, ray casting), the chapter-4
  scenes, their ground truth and the recordings' generator.
- `placing_eval.perception`: accuracy against the truth, the perception benchmark, the Open3D
  baseline, the noise calibration, the real-data loaders and the figures.
- `placing_eval.planner`: the uniform and grid baselines, the chapter-4 experiments, the planner
  benchmark and the MuJoCo physics check.
- `placing_eval.tools`: the demo, its pictures and the soak run.

It imports the runtime packages (msg_adapters, placing_common, placing_perception,
placing_planner, placing_tools); none of them imports it (a layers contract in setup.cfg,
checked by the tests).
"""
