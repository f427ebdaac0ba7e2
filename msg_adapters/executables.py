# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The life of an executable: start a node, spin it, stop cleanly on SIGINT or SIGTERM.

`ros2 launch` forwards SIGINT to every process while the terminal sends its own, so a node sees
two in a row: the first stops spinning, a second one during the clean-up must not interrupt it
(no KeyboardInterrupt traceback, exit code 0).
"""

from __future__ import annotations

import gc
import signal
import sys
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException

__all__ = ['run_node', 'EXIT_BAD_INPUT']

EXIT_BAD_INPUT = 1


def run_node(make_node: Callable, spin: Callable, errors: tuple = (), args=None) -> int:
    """
    Run one node until shutdown; return the process exit code.

    make_node() builds the node (after rclpy.init); spin(node) runs it until it is done or the
    context shuts down. An exception of a type in errors is printed on stderr as
    '<node>: <message>' and gives EXIT_BAD_INPUT; SIGINT and SIGTERM give 0.
    """
    rclpy.init(args=args)
    node, code = None, 0
    try:
        node = make_node()
        # The start-up's objects (rclpy, numba, models: about 270,000) move to the permanent
        # generation, so that the collector's full passes while spinning skip them (they took
        # about 7 % of perception_node's thread at 30 Hz).
        gc.freeze()
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as err:  # noqa: B902 - sorted below
        # A signal shuts the context down while the executor may be taking a message; what
        # the executor raises then is the shutdown, not a fault.
        if not rclpy.ok():
            pass
        elif isinstance(err, errors):
            name = node.get_name() if node is not None else sys.argv[0].rsplit('/', 1)[-1]
            print(f'{name}: {err}', file=sys.stderr)
            code = EXIT_BAD_INPUT
        else:
            raise
    finally:
        _ignore_further_stops()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        # What start-up froze is freed before the interpreter's teardown: bindings that count
        # their instances (OMPL's nanobind) would otherwise report the cycles among them as
        # leaks on stderr.
        del node
        gc.unfreeze()
        gc.collect()
    return code


def _ignore_further_stops() -> None:
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
