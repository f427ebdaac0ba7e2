# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The executables as processes: clean stops on SIGINT and SIGTERM, honest exit codes."""

from __future__ import annotations

import pathlib
import signal
import subprocess
import sys
import time

from placing_eval.sim.bag_io import write_bag
from placing_eval.tools.stops import process_env, READY, start_and_stop
import pytest

pytestmark = pytest.mark.ros

REPO = pathlib.Path(__file__).resolve().parents[2]
BAG = REPO / 'bags' / 'semi_filled'
PLAYER = ['--ros-args', '-p', f'bag:={BAG}', '-p', 'loop:=true', '-p',
          'wait_for_subscribers:=0.0']
WAYS = {'SIGINT': (signal.SIGINT,), 'SIGTERM': (signal.SIGTERM,),
        'SIGINT twice': (signal.SIGINT, signal.SIGINT)}


def _check(code, output, seconds):
    assert 'Traceback' not in output, output
    # nanobind (OMPL's bindings) reports instances still alive at the interpreter's teardown
    assert 'leaked' not in output, output
    assert code == 0, output
    assert seconds < 2.0, f'took {seconds:.2f} s to stop'


@pytest.mark.parametrize('way', sorted(WAYS))
@pytest.mark.parametrize('module', ['placing_planner.node', 'placing_tools.bag_player'])
def test_a_signal_stops_the_executable_cleanly(module, way, ros_domain):
    arguments = PLAYER if module == 'placing_tools.bag_player' else []
    _check(*start_and_stop(module, WAYS[way], ros_domain, arguments))


@pytest.mark.parametrize('way', sorted(WAYS))
def test_perception_node_stops_cleanly_while_clouds_arrive(way, ros_domain):
    player = subprocess.Popen([sys.executable, '-m', 'placing_tools.bag_player', *PLAYER],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              env=process_env(ros_domain))
    try:
        time.sleep(1.0)
        code, output, seconds = start_and_stop('placing_perception.node', WAYS[way],
                                               ros_domain, settle=1.0)
    finally:
        player.send_signal(signal.SIGINT)
        player.wait(timeout=10.0)
    assert READY['placing_perception.node'] in output
    _check(code, output, seconds)
    assert 'unexpected' not in output, output      # a frame in flight at the stop is no error
    assert player.returncode == 0


@pytest.mark.parametrize('module', ['placing_planner.node', 'placing_perception.node'])
def test_a_stopped_node_has_written_its_ros_log(module, ros_domain, tmp_path, monkeypatch):
    # the process ends without the interpreter's teardown (run_node), which would otherwise
    # be what closes the ROS log file after a SIGINT
    monkeypatch.setenv('ROS_LOG_DIR', str(tmp_path))
    ready = {'placing_planner.node': 'serving', 'placing_perception.node': 'listening on'}[module]
    _check(*start_and_stop(module, (signal.SIGINT,), ros_domain, ready=ready))
    logs = list(tmp_path.glob('*.log'))
    assert len(logs) == 1, logs
    assert ready in logs[0].read_text(encoding='utf-8'), logs[0].read_text()


def _player(arguments: list, domain: int) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'placing_tools.bag_player', '--ros-args',
                           *arguments], capture_output=True, text=True, timeout=60,
                          env=process_env(domain))


def test_bag_player_fails_loudly_on_a_bag_it_cannot_play(tmp_path, ros_domain):
    empty = tmp_path / 'empty'
    write_bag(empty, iter(()), zstd_level=1)
    cases = [
        (['-p', f'bag:={tmp_path / "missing"}'], 'does not exist'),
        (['-p', f'bag:={empty}'], 'has no messages'),
        (['-p', f'bag:={BAG}', '-p', 'topics:=[/no/such/topic]'], 'lacks the topics'),
        ([], 'parameter bag is empty'),
    ]
    for arguments, words in cases:
        result = _player(arguments, ros_domain)
        assert result.returncode == 1, (arguments, result.stdout, result.stderr)
        assert words in result.stderr and 'Traceback' not in result.stderr, result.stderr
        assert words not in result.stdout


HALF_BUILT = """
import atexit
import weakref

from msg_adapters.executables import run_node
from rclpy.node import Node

made = []


class Failing(Node):

    def __init__(self):
        super().__init__('failing_node')
        made.append(weakref.ref(self))
        self.create_timer(1.0, self.tick)  # node -> timer -> bound method -> node: a cycle
        raise ValueError('bad cell file')

    def tick(self):
        pass


atexit.register(lambda: print('collected' if made[0]() is None else 'alive', flush=True))
run_node(Failing, lambda node: None, (ValueError,))
"""


def test_a_node_that_fails_while_built_is_destroyed_before_the_exit(ros_domain):
    # Its rcl node holds the process's DDS participant; left alive at the fast exit, Fast DDS's
    # shared-memory files stay behind in /dev/shm.
    result = subprocess.run([sys.executable, '-c', HALF_BUILT], capture_output=True, text=True,
                            timeout=120, env=process_env(ros_domain))
    assert result.returncode == 1, result.stderr
    assert 'bad cell file' in result.stderr, result.stderr
    assert result.stdout.strip().splitlines()[-1] == 'collected', result.stdout


def test_a_node_refuses_a_cell_file_with_a_typo(tmp_path, ros_domain):
    cell = tmp_path / 'cell.yaml'
    cell.write_text('camera:\n  postion: [0.0, 0.0, 1.0]\n')
    for module in ('placing_perception.node', 'placing_planner.node'):
        result = subprocess.run([sys.executable, '-m', module, '--ros-args', '-p',
                                 f'cell_file:={cell}'], capture_output=True, text=True,
                                timeout=120, env=process_env(ros_domain))
        assert result.returncode == 1, (module, result.stdout, result.stderr)
        assert "unknown key ['postion'] in 'camera'" in result.stderr, result.stderr
        assert 'Traceback' not in result.stderr + result.stdout
