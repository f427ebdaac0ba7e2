# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Compile the perception and planner kernels (numba) into their on-disk cache, once per install.

The first start of perception_node or planner_node after an install compiles their kernels
(about a minute on 2 cores); numba keeps the machine code on disk beside the modules, so each
later start loads it in about a second. Run this once after `colcon build` (or let
`make setup` run it for a source checkout) so that the first node start is quick too:

    ros2 run placing compile_kernels
    python -m placing_tools.compile_kernels

Prints what it compiled and how long it took; exits 0, or 1 with the error named when a kernel
does not compile.
"""

from __future__ import annotations

import sys
import time

__all__ = ['compile_kernels', 'main']


def compile_kernels() -> dict:
    """Compile (or load) every kernel; return {'perception': s, 'planner': s} wall times."""
    times = {}
    began = time.perf_counter()
    from placing_perception.pipeline import PerceptionPipeline

    PerceptionPipeline()  # its warm-up compiles every perception kernel
    times['perception'] = time.perf_counter() - began
    began = time.perf_counter()
    from placing_planner.kernels import load_kernels

    load_kernels()
    times['planner'] = time.perf_counter() - began
    return times


def main(argv=None) -> int:
    """Command line entry point (no arguments; ROS arguments are ignored)."""
    try:
        times = compile_kernels()
    except Exception as err:  # noqa: B902 - a compile error of any kind is reported, not raised
        print(f'compile_kernels: {type(err).__name__}: {err}', file=sys.stderr)
        return 1
    print(f'compile_kernels: perception {times["perception"]:.1f} s, planner '
          f'{times["planner"]:.1f} s (cached on disk for the nodes)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
