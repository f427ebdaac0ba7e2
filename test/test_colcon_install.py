# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
As a robot cell runs it: colcon build (plain install), then the installed executables.

The workspace is built as the README says (`colcon build --base-paths src/placing
src/placing/placing_interfaces`, no --symlink-install) into a temporary folder; the executables
start from install/placing/lib/placing/ (what `ros2 run` executes) with the install's
environment, from a folder outside the source tree. perception_node must publish a scene of the
bag that the installed bag_player plays from the installed share folder, and planner_node must
answer a place call.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import signal
import subprocess
import tempfile
import time

from msg_adapters.place import msg_to_result, request_to_msg
from placing_common.place import PlaceRequest, PlaceStatus
from placing_planner.catalog import load_catalog
from placing_planner.object_model import top_grasp
import pytest

rclpy = pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[1]


def _install_env(workspace: pathlib.Path, domain: int) -> dict:
    setup = workspace / 'install' / 'setup.bash'
    dump = subprocess.run(['bash', '-c', f'source {setup} && env -0'], capture_output=True,
                          check=True, env=dict(os.environ)).stdout
    env = dict(item.split('=', 1) for item in dump.decode().split('\0') if '=' in item)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1')
    return env


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    colcon = shutil.which('colcon')
    if colcon is None:
        pytest.fail('colcon is not installed (requirements/test.txt names it)')
    root = tmp_path_factory.mktemp('placing_ws')
    (root / 'src').mkdir()
    (root / 'src' / 'placing').symlink_to(REPO)
    result = subprocess.run(
        [colcon, 'build', '--base-paths', 'src/placing', 'src/placing/placing_interfaces',
         '--event-handlers', 'console_cohesion-'], cwd=root, capture_output=True, text=True,
        timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return root


def test_the_install_is_used_not_the_source(workspace, ros_domain, tmp_path):
    env = _install_env(workspace, ros_domain)
    script = ('import placing_perception, placing_common.resources as r; '
              'print(placing_perception.__file__); print(r.share_dir())')
    lines = subprocess.run(['python3', '-c', script], cwd=tmp_path, env=env,
                           capture_output=True, text=True, check=True).stdout.split()
    install = str(workspace / 'install' / 'placing')
    assert all(line.startswith(install) for line in lines), lines
    for name in ('perception_node', 'planner_node', 'bag_player', 'place_client'):
        assert (workspace / 'install' / 'placing' / 'lib' / 'placing' / name).is_file()
    for name in ('config/cell.yaml', 'config/planner.yaml', 'config/objects.yaml',
                 'config/perception.yaml', 'config/planner_node.yaml',
                 'launch/placing.launch.py', 'bags/semi_filled/metadata.yaml'):
        assert (workspace / 'install' / 'placing' / 'share' / 'placing' / name).is_file(), name


def test_installed_nodes_perceive_a_replayed_bag_and_answer_a_place_call(
        workspace, ros_domain, ros_context, tmp_path):
    from placing_interfaces.msg import Scene
    from placing_interfaces.srv import PlaceObject
    env = _install_env(workspace, ros_domain)
    lib = workspace / 'install' / 'placing' / 'lib' / 'placing'
    bag = workspace / 'install' / 'placing' / 'share' / 'placing' / 'bags' / 'semi_filled'
    logs, processes = {}, {}
    share = workspace / 'install' / 'placing' / 'share' / 'placing'
    commands = {  # as the README's robot-cell section runs them
        'perception_node': [str(lib / 'perception_node'), '--ros-args', '--params-file',
                            str(share / 'config' / 'perception.yaml')],
        'planner_node': [str(lib / 'planner_node'), '--ros-args', '--params-file',
                         str(share / 'config' / 'planner_node.yaml')],
        'bag_player': [str(lib / 'bag_player'), '--ros-args', '-p', f'bag:={bag}',
                       '-p', 'loop:=true'],
    }
    node = rclpy.create_node('cell_executive', context=ros_context)
    scenes = []
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(Scene, '/perception_node/scene', scenes.append, latched)
    client = node.create_client(PlaceObject, '/planner_node/place')
    executor = rclpy.executors.SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    # as the README's robot-cell section says, once after the build
    compiled = subprocess.run([str(lib / 'compile_kernels')], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=600)
    assert compiled.returncode == 0, compiled.stdout + compiled.stderr
    assert 'compile_kernels: perception' in compiled.stdout
    try:
        for name, command in commands.items():
            logs[name] = open(tmp_path / f'{name}.log', 'w+', encoding='utf-8')
            processes[name] = subprocess.Popen(command, cwd=tmp_path, env=env,
                                               stdout=logs[name], stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 120.0
        while not (scenes and client.service_is_ready()) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            for name, process in processes.items():
                assert process.poll() is None, f'{name} exited: {_read(logs[name])}'
        assert scenes, 'no scene: ' + _read(logs['perception_node'])
        assert client.service_is_ready(), 'no place service: ' + _read(logs['planner_node'])
        assert len(scenes[-1].regions) >= 5
        model = load_catalog()['small_box']
        request = request_to_msg(PlaceRequest(object_name='small_box', grasp=top_grasp(model),
                                              time_budget=5.0))
        deadline = time.monotonic() + 90.0
        while True:  # planner_node may get the latched scene a moment after this node
            future = client.call_async(request)
            # Fast DDS may drop a response sent before the client's response reader is matched
            # ('failed to send response (timeout)' in the planner's log): ask again, as a task
            # executive would
            attempt_end = min(time.monotonic() + 20.0, deadline)
            while not future.done() and time.monotonic() < attempt_end:
                executor.spin_once(timeout_sec=0.05)
            if not future.done():
                client.remove_pending_request(future)
                assert time.monotonic() < deadline, 'no answer: ' + _read(logs['planner_node'])
                continue
            result = msg_to_result(future.result())
            if result.status is not PlaceStatus.NO_SCENE or time.monotonic() > deadline:
                break
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
        assert result.status is PlaceStatus.SUCCESS, result.reason
        # The task executive's call of the README, through the installed place_client.
        called = subprocess.run([str(lib / 'place_client'), '--object', 'small_box',
                                 '--budget', '5.0', '--candidates', '3', '--json'],
                                cwd=tmp_path, env=env, capture_output=True, text=True,
                                timeout=120)
        assert called.returncode == 0, called.stdout + called.stderr
        assert json.loads(called.stdout.splitlines()[-1])['status'] == 'SUCCESS'
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        for name, process in processes.items():
            try:
                process.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        executor.shutdown()
        node.destroy_node()
    for name, process in processes.items():
        output = _read(logs[name])
        assert process.returncode == 0 and 'Traceback' not in output, (name, output)


# The stages up to HoPE on the pipeline's warm-up frame: the kernels counted below, without
# the region and obstacle stages' (which a full warm-up compiles for 80 s more in a new cache).
_KERNEL_CACHE_SCRIPT = """
import json, time
began = time.perf_counter()
import numpy as np
from numba.core.registry import CPUDispatcher
from placing_common.cell import Cell
from placing_perception import decimation, hope, normals, pipeline, temporal_filter, transform
cell, config = Cell(), pipeline.PerceptionConfig()
xyz = pipeline.warm_up_frame(cell, np.random.default_rng(0))
planes, valid = decimation.decimate_to_planes(xyz, None, config.decimation)
planes, valid = temporal_filter.TemporalFilter(config.temporal).apply_planes(planes, valid)
cloud = transform.to_world_window(planes, valid, cell.camera_pose, cell.container,
                                  config.volume)
noise = normals.estimate_noise(cloud.planes, cloud.depth, cloud.mask)
field = normals.estimate_normals(cloud.planes, cloud.mask, cloud.depth, cloud.viewpoint,
                                 config.normals, noise)
hope.grow_regions(cloud.planes, field, config.hope, noise, cloud.depth, cloud.mask)
kernels = [obj for module in (decimation, hope, normals, temporal_filter, transform)
           for obj in vars(module).values()
           if isinstance(obj, CPUDispatcher) and obj.signatures]
print(json.dumps({'seconds': time.perf_counter() - began, 'kernels': len(kernels),
                  'hits': sum(len(k.stats.cache_hits) for k in kernels),
                  'misses': sum(len(k.stats.cache_misses) for k in kernels),
                  'paths': sorted({k.stats.cache_path for k in kernels})}))
"""


def test_installed_kernels_are_cached_outside_a_read_only_install(workspace, ros_domain,
                                                                  tmp_path):
    """
    With the installed package read-only, numba caches the kernels in the user's cache.

    The first run of the stages up to HoPE compiles their kernels and writes them to the user
    cache folder; the second loads every one of them from there, faster.
    """
    env = _install_env(workspace, ros_domain)
    env.pop('NUMBA_CACHE_DIR', None)
    env['XDG_CACHE_HOME'] = str(tmp_path / 'cache')
    package = pathlib.Path(subprocess.run(
        ['python3', '-c', 'import placing_perception; print(placing_perception.__file__)'],
        cwd=tmp_path, env=env, capture_output=True, text=True, check=True).stdout.strip()).parent
    assert str(package).startswith(str(workspace / 'install'))
    folders = [package] + [path for path in package.rglob('*') if path.is_dir()]
    modes = {folder: folder.stat().st_mode for folder in folders}
    # the node of another test of this module may have cached kernels in the writable install
    cached = set(package.rglob('*.nb[ic]'))
    immutable = []
    try:
        for folder in folders:
            folder.chmod(0o555)
        if _writable(package) and shutil.which('chattr'):  # root writes to 0o555 folders
            for folder in folders:
                if subprocess.run(['chattr', '+i', str(folder)]).returncode == 0:
                    immutable.append(folder)
        if _writable(package):
            pytest.skip('this user can write to a read-only folder (root without chattr)')
        runs = []
        for _ in range(2):
            result = subprocess.run(['python3', '-c', _KERNEL_CACHE_SCRIPT], cwd=tmp_path,
                                    env=env, capture_output=True, text=True, timeout=300)
            assert result.returncode == 0, result.stderr[-3000:]
            runs.append(json.loads(result.stdout.splitlines()[-1]))
    finally:
        for folder in immutable:
            subprocess.run(['chattr', '-i', str(folder)], check=True)
        for folder, mode in modes.items():
            folder.chmod(mode)
    first, second = runs
    assert first['kernels'] >= 10 and first['misses'] == first['kernels'], first
    assert second['hits'] == second['kernels'] == first['kernels'], second
    assert second['misses'] == 0, second
    cache = str(tmp_path / 'cache' / 'numba')
    assert all(path.startswith(cache) for path in second['paths']), runs
    assert set(package.rglob('*.nb[ic]')) == cached
    assert second['seconds'] < first['seconds'] / 3, runs


def _writable(folder: pathlib.Path) -> bool:
    """Return whether a file can be created in folder (numba's test of a cache folder)."""
    try:
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return False
    return True


def _read(log) -> str:
    log.flush()
    log.seek(0)
    return log.read()[-4000:]
