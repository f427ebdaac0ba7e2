# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The executables as processes: clean stops on SIGINT and SIGTERM, honest exit codes."""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time

from placing_eval.sim.bag_io import write_bag
import pytest

pytestmark = pytest.mark.ros

REPO = pathlib.Path(__file__).resolve().parents[2]
BAG = REPO / 'bags' / 'semi_filled'
READY = {  # what each executable logs once it runs
    'placing_perception.node': 'listening on',
    'placing_planner.node': 'serving',
    'placing_tools.bag_player': 'playing',
}


def _env(domain: int) -> dict:
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                PYTHONUNBUFFERED='1')


def _arguments(module: str) -> list:
    if module == 'placing_tools.bag_player':
        return ['--ros-args', '-p', f'bag:={BAG}', '-p', 'loop:=true',
                '-p', 'wait_for_subscribers:=0.0']
    return []


def start_and_stop(module: str, sig: int, domain: int, timeout: float = 60.0):
    """Start module, wait until it logs that it runs, send sig; return (rc, output, seconds)."""
    process = subprocess.Popen([sys.executable, '-m', module, *_arguments(module)],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               env=_env(domain))
    output = []
    deadline = time.monotonic() + timeout
    os.set_blocking(process.stdout.fileno(), False)
    while not any(READY[module] in line for line in output):
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            raise AssertionError(f'{module} did not start:\n' + ''.join(output)
                                 + (process.stdout.read() or ''))
        line = process.stdout.readline()
        if line:
            output.append(line)
        else:
            time.sleep(0.05)
    time.sleep(0.5)
    sent = time.monotonic()
    process.send_signal(sig)
    try:
        process.wait(timeout=10.0)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    stopped = time.monotonic() - sent
    os.set_blocking(process.stdout.fileno(), True)
    output.append(process.stdout.read())
    return process.returncode, ''.join(output), stopped


@pytest.mark.parametrize('module', sorted(READY))
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_signal_stops_the_executable_cleanly(module, sig, ros_domain):
    code, output, seconds = start_and_stop(module, sig, ros_domain)
    assert 'Traceback' not in output, output
    assert code == 0, output
    assert seconds < 2.0, f'{module} took {seconds:.2f} s to stop'


def _player(arguments: list, domain: int) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'placing_tools.bag_player', '--ros-args',
                           *arguments], capture_output=True, text=True, timeout=60,
                          env=_env(domain))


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
