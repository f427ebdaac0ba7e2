# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Where the package's installed files are: config/, launch/ and (in a checkout) bags/.

An installed package (colcon build, with or without --symlink-install) keeps them in its share
directory, found through the ament index as `ros2 run` finds the package itself. A source
checkout used in place (the project's own environment, `pip install -e`) has no ament index
entry for placing; then the checkout's root is used.
"""

from __future__ import annotations

import functools
import pathlib

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
from placing_common.errors import ResourceError

__all__ = ['PACKAGE', 'share_dir', 'config_file', 'bags_dir', 'source_root', 'data_root']

PACKAGE = 'placing'


def source_root() -> pathlib.Path | None:
    """Return the root of the source checkout this module runs from, or None if installed."""
    root = pathlib.Path(__file__).resolve().parents[1]
    return root if (root / 'package.xml').is_file() and (root / 'config').is_dir() else None


@functools.lru_cache(maxsize=None)
def share_dir() -> pathlib.Path:
    """
    Return the package's share directory (config/, launch/).

    The ament index's entry for placing first (an installed package), else the source checkout.
    Raises ResourceError when neither exists.
    """
    try:
        installed = pathlib.Path(get_package_share_directory(PACKAGE))
    except (PackageNotFoundError, ValueError):
        installed = None
    if installed is not None and (installed / 'config').is_dir():
        return installed
    root = source_root()
    if root is not None:
        return root
    raise ResourceError(
        f'cannot find the share directory of {PACKAGE}: no ament index entry (source the '
        'workspace: source install/setup.bash) and not running from a source checkout')


def config_file(name: str) -> pathlib.Path:
    """Return the path of config/<name> in the share directory (it may not exist)."""
    return share_dir() / 'config' / name


def bags_dir() -> pathlib.Path:
    """Return the folder of the recorded scenes: share/placing/bags (bags/ in a checkout)."""
    return share_dir() / 'bags'


def data_root() -> pathlib.Path:
    """Return the source checkout (its test data, out/) if running from one, else share_dir()."""
    return source_root() or share_dir()
