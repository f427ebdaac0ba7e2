# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Compile the perception and planner kernels (numba) into their on-disk cache, once per install.

The first start of perception_node or planner_node after an install compiles their kernels
(about a minute and a half on 2 cores); numba keeps the machine code on disk beside the modules,
so each later start loads it in about a second. Run this once after `colcon build` (or let
`make setup` run it for a source checkout) so that the first node start is quick too:

    ros2 run placing compile_kernels
    python -m placing_tools.compile_kernels [--only perception|planner]

The planner's kernels compile in a second process while this one compiles perception's (the two
sets share no kernel; numba's compiler holds the GIL, so threads would not overlap). Prints what
it compiled and how long each part took; exits 0, or 1 with the error named when a kernel does
not compile.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

__all__ = ['CompileError', 'compile_kernels', 'compile_part', 'main', 'PARTS']

PARTS = ('perception', 'planner')


class CompileError(RuntimeError):
    """A part's kernels did not compile; the message names the error."""


def compile_part(part: str) -> float:
    """Compile (or load) one part's kernels in this process; return the wall time [s]."""
    began = time.perf_counter()
    if part == 'perception':
        from placing_perception.pipeline import PerceptionPipeline

        PerceptionPipeline()  # its warm-up compiles every perception kernel
    elif part == 'planner':
        from placing_planner.kernels import load_kernels

        load_kernels()
    else:
        raise ValueError(f'unknown part {part!r}; known: {", ".join(PARTS)}')
    return time.perf_counter() - began


def _child_command(part: str) -> list:
    """Return the command that compiles one part in a second process and prints its JSON."""
    return [sys.executable, '-m', 'placing_tools.compile_kernels', '--only', part, '--json']


def _finish(child: subprocess.Popen, part: str) -> float:
    """Wait for a child of _child_command; return its time or raise CompileError."""
    out, err = child.communicate()
    lines = out.strip().splitlines()
    if child.returncode == 0 and lines:
        try:
            return float(json.loads(lines[-1])[part])
        except (ValueError, KeyError, TypeError):
            pass
    named = err.strip().splitlines()
    last = named[-1].removeprefix('compile_kernels: ') if named else (
        f'exited with {child.returncode} and printed nothing')
    raise CompileError(f'{part}: {last}')


def compile_kernels(parallel: bool = True) -> dict:
    """
    Compile (or load) every kernel; return {'perception': s, 'planner': s} wall times.

    parallel: the planner's kernels in a second process meanwhile (else one after the other).
    """
    child = None
    if parallel:
        child = subprocess.Popen(_child_command('planner'), stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True)
    try:
        times = {'perception': compile_part('perception')}
    except BaseException:
        if child is not None:
            child.kill()
            child.wait()
        raise
    times['planner'] = _finish(child, 'planner') if child else compile_part('planner')
    return times


def main(argv=None) -> int:
    """Command line entry point (ROS arguments are ignored)."""
    parser = argparse.ArgumentParser(prog='compile_kernels', description=__doc__.splitlines()[1])
    parser.add_argument('--only', choices=PARTS, default=None,
                        help='compile one part in this process')
    parser.add_argument('--json', action='store_true',
                        help='print the times as one JSON object')
    args, _ = parser.parse_known_args(sys.argv[1:] if argv is None else argv)
    try:
        times = ({args.only: compile_part(args.only)} if args.only else compile_kernels())
    except CompileError as err:
        print(f'compile_kernels: {err}', file=sys.stderr)
        return 1
    except Exception as err:  # noqa: B902 - a compile error of any kind is reported, not raised
        print(f'compile_kernels: {type(err).__name__}: {err}', file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(times))
    else:
        print('compile_kernels: ' + ', '.join(f'{part} {seconds:.1f} s'
                                              for part, seconds in times.items())
              + ' (cached on disk for the nodes)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
