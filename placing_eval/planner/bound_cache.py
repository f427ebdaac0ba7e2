# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The cache of overhang_bound's results, one small JSON file per pair, kept in the repository.

A result is keyed by everything it depends on: the drop test's MuJoCo model of the scene and
the object (DropTester.xml), the object's size, the lowest support height looked at and the
search's raster and yaw steps. A changed truth or physics model misses the cache, and
`make eval-planner` then reports the bound as unknown instead of a stale one.
"""

from __future__ import annotations

import hashlib
import json
import math
import pathlib

import numpy as np

__all__ = ['CACHE_DIR', 'DEFAULT_CELL', 'DEFAULT_YAW_STEP', 'cache_path', 'read', 'write']

CACHE_DIR = pathlib.Path(__file__).resolve().parents[1] / 'out' / 'overhang_cache'
_VERSION = 'overhang bound 2'
DEFAULT_CELL = 0.002  # [m] overhang_bound's raster and position step
DEFAULT_YAW_STEP = math.radians(1.0)  # [rad] its yaw step


def cache_path(name: str, xml: str, size, lowest: float, cell: float, yaw_step: float
               ) -> pathlib.Path:
    """Return the cache file of a pair's bound (name '<scene>/<object>'; steps [m], [rad])."""
    digest = hashlib.sha1(_VERSION.encode())
    digest.update(xml.encode())
    digest.update(np.asarray(size, dtype=np.float64).tobytes())
    digest.update(repr((round(float(lowest), 9), float(cell), float(yaw_step))).encode())
    return CACHE_DIR / f'{name.replace("/", "__")}_{digest.hexdigest()[:16]}.json'


def read(name: str, xml: str, size, lowest: float, cell: float, yaw_step: float
         ) -> dict | None:
    """Return the cached result (overhang_bound's JSON figures of a pair) or None."""
    path = cache_path(name, xml, size, lowest, cell, yaw_step)
    if not path.is_file():
        return None
    return json.loads(path.read_text())


def write(name: str, xml: str, size, lowest: float, cell: float, yaw_step: float,
          figures: dict) -> pathlib.Path:
    """Store a pair's result; return its file."""
    path = cache_path(name, xml, size, lowest, cell, yaw_step)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(figures, sort_keys=True) + '\n')
    return path
