# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The package manifests parse as colcon and rosdep read them, and the bootstrap is idempotent."""

import configparser
import os
import pathlib
import subprocess
import time

from catkin_pkg.package import parse_package
import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]


def test_root_package_is_ament_python():
    package = parse_package(str(REPO / 'package.xml'))
    assert package.name == 'placing' and package.package_format == 3
    assert package.get_build_type() == 'ament_python'
    names = {d.name for d in package.exec_depends}
    assert {'rclpy', 'sensor_msgs', 'placing_interfaces', 'python3-numpy'} <= names


def test_interfaces_package_is_ament_cmake():
    package = parse_package(str(REPO / 'placing_interfaces' / 'package.xml'))
    assert package.get_build_type() == 'ament_cmake'
    assert 'rosidl_interface_packages' in {g.name for g in package.member_of_groups}


def test_console_scripts_install_where_ros2_run_looks():
    config = configparser.ConfigParser()
    config.read(REPO / 'setup.cfg')
    assert config['develop']['script_dir'] == '$base/lib/placing'
    assert config['install']['install_scripts'] == '$base/lib/placing'


def test_second_bootstrap_is_a_quick_no_op():
    stamp = pathlib.Path(os.environ.get('VIRTUAL_ENV', REPO / '.venv')) / (
        '.placing-bootstrap.stamp')
    if not stamp.exists():
        pytest.skip('the environment was not made by scripts/bootstrap.sh')
    bootstrap = [str(REPO / 'scripts' / 'bootstrap.sh')]
    subprocess.run(bootstrap, capture_output=True, check=True, timeout=600)  # may update
    start = time.monotonic()
    done = subprocess.run(bootstrap, capture_output=True, text=True, check=True, timeout=60)
    assert 'up to date' in done.stdout
    assert time.monotonic() - start < 5.0
