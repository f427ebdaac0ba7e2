# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""A built pipeline has every kernel a real frame needs: the first frame compiles nothing."""

import json
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[2]

# In a fresh interpreter: kernels compiled by earlier tests in this process would hide a gap.
SCRIPT = """
import importlib
import json
import pkgutil

import numba
from msg_adapters.bags import POINTCLOUD2, raw_clouds
from msg_adapters import pointcloud as reader
from msg_adapters.pointcloud import pointcloud2_to_organized, warm_up_reader
from rosbags.typesys import get_typestore, Stores
from placing_eval.perception.evaluate import truth_cell
from placing_eval.sim.ground_truth import load
import placing_perception
from placing_perception import pipeline
from placing_perception.parameters import perception_config

# every module of placing_perception (the node's too), so that a new module's kernels count
MODULES = [reader] + [importlib.import_module(info.name) for info in pkgutil.walk_packages(
    placing_perception.__path__, 'placing_perception.')]


def signatures():
    return {f'{module.__name__}.{name}': len(value.signatures)
            for module in MODULES for name, value in vars(module).items()
            if isinstance(value, numba.core.registry.CPUDispatcher)
            and value.py_func.__module__ == module.__name__}


store = get_typestore(Stores.ROS2_JAZZY)
built, added = {}, {}
for scene in ('semi_filled', 'clutter'):
    bag = '@BAGS@/' + scene
    # As the node builds its pipeline: the read's kernel, then the pipeline's warm-up.
    warm_up_reader()
    perception = pipeline.PerceptionPipeline(perception_config({}, True), truth_cell(load(bag)))
    built = signatures()
    for raw, _ in raw_clouds(bag, limit=3):
        msg = store.deserialize_cdr(raw, POINTCLOUD2)
        # The node's read: every fourth pixel of every fourth row (decimation 4).
        cloud = pointcloud2_to_organized(msg, with_rgb=False, stride=4)
        perception.process(cloud.xyz, cloud.valid)
    added.update({name: count for name, count in signatures().items()
                  if count != built.get(name)})
print(json.dumps({'compiled': sum(count > 0 for count in built.values()), 'added': added}))
"""


def test_the_first_real_frames_compile_no_kernel():
    script = SCRIPT.replace('@BAGS@', str(REPO / 'bags'))
    done = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                          timeout=600, cwd=REPO)
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result['compiled'] >= 20, result
    assert result['added'] == {}, result
