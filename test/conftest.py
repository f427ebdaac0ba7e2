# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""Test-wide set-up: an isolated ROS 2 domain per test process, and a live rclpy context."""

import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]


def _domain_id() -> int:
    """
    Pick a DDS domain per process so that parallel test runs cannot hear each other.

    Linux allows domains 0 to 101 with the default port mapping; 0 is left to real robots.
    """
    worker = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')
    index = int(''.join(ch for ch in worker if ch.isdigit()) or 0)
    return 1 + (os.getpid() * 7 + index) % 101


os.environ['ROS_DOMAIN_ID'] = str(_domain_id())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


@pytest.fixture
def ros_context():
    """Yield an initialised rclpy Context of its own; shut down afterwards."""
    rclpy = pytest.importorskip('rclpy')
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(os.environ['ROS_DOMAIN_ID']))
    try:
        yield context
    finally:
        context.try_shutdown()


@pytest.fixture
def repo_root() -> pathlib.Path:
    """Return the repository root."""
    return REPO


@pytest.fixture
def ros_domain() -> int:
    """Return this test process's ROS_DOMAIN_ID, for the processes a test starts."""
    return int(os.environ['ROS_DOMAIN_ID'])
