# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The life of an executable: start a node, spin it, stop cleanly on SIGINT or SIGTERM.

`ros2 launch` forwards SIGINT to every process while the terminal sends its own, so a node sees
two in a row: the first stops spinning, a second one during the clean-up must not interrupt it
(no KeyboardInterrupt traceback, exit code 0).
"""

from __future__ import annotations

import atexit
import ctypes
import gc
import os
import signal
import sys
from typing import Callable, NoReturn

import rclpy
from rclpy.executors import ExternalShutdownException

__all__ = ['run_node', 'retain_freed_memory', 'EXIT_BAD_INPUT']

EXIT_BAD_INPUT = 1


# glibc's mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_MMAP_THRESHOLD_MAX = 32 * 1024 * 1024  # the largest glibc accepts on 64-bit machines


def retain_freed_memory(trim_threshold: int = 1 << 30) -> bool:
    """
    Keep the memory of freed large buffers in the process for the next ones (glibc only).

    Each raw take of a 1280x720 cloud allocates two 18 MB buffers (rcl's serialized message
    and the Python bytes) and frees them after the frame. glibc serves such blocks from fresh
    mappings or trims them off its heap's top once freed, so that the next frame may fault in
    every page again: about 6,000 page faults a frame and 0.6 of a core in the kernel, measured
    in perception_node's process (docs/performance.md). Here every block up to 32 MB comes from
    the heap and up to trim_threshold [bytes] of free heap stays mapped for the next one.
    Return whether glibc took both settings (False elsewhere: nothing changes).
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (AttributeError, OSError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    return bool(mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD_MAX)
                and mallopt(_M_TRIM_THRESHOLD, int(trim_threshold)))


def run_node(make_node: Callable, spin: Callable, errors: tuple = (), args=None) -> NoReturn:
    """
    Run one node until shutdown, then end the process with its exit code.

    make_node() builds the node (after rclpy.init); spin(node) runs it until it is done or the
    context shuts down. An exception of a type in errors is printed on stderr as
    '<node>: <message>' and gives EXIT_BAD_INPUT; SIGINT and SIGTERM give 0. On the way out
    the node is destroyed (one whose construction failed is collected), the ROS log file closed
    and the context released; then the process ends without the interpreter's teardown
    (_end_process). Any other exception goes on with its traceback through the interpreter's
    normal exit.
    """
    rclpy.init(args=args)
    node, code, faulted = None, 0, False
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
            faulted = True
            raise
    finally:
        _ignore_further_stops()
        if node is not None:
            node.destroy_node()
        else:
            # make_node() raised after rclpy had made its node: that half-built node is
            # garbage now; collecting it destroys its rcl node before the context goes, else
            # Fast DDS's shared-memory files of the process stay behind in /dev/shm.
            gc.collect()
        context = rclpy.get_default_context()
        rclpy.try_shutdown()
        _release(context)
        del node
        if faulted:
            # What start-up froze is freed before the interpreter's teardown: bindings that
            # count their instances (OMPL's nanobind) would otherwise report the cycles among
            # them as leaks on stderr.
            gc.unfreeze()
            gc.collect()
    _end_process(code)


def _end_process(code: int) -> NoReturn:
    """
    End the process with code now, without the interpreter's teardown.

    What the interpreter would still do after run_node is free the start-up's objects (about
    300,000: rclpy, numba, OMPL, Pinocchio) and unload their modules: 0.6-0.75 s of CPU for
    planner_node on an idle 2-core machine, 2.6 s once on a loaded one, while ros2 launch
    waits for the process. The atexit handlers run and the standard streams are flushed first.
    """
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed or broken pipe: nothing left to say there
            pass
    os._exit(code)


def _release(context) -> None:
    """
    Finish the context's logging (the ROS log file is written out) and release the context.

    After a SIGINT, rclpy's signal handler has shut the context down already, so try_shutdown
    skips its logging's end and only the interpreter's teardown would close the log file.
    """
    with context._lock:  # rclpy's own step of Context.shutdown, which needs the lock
        context._logging_fini()
    context.destroy()


def _ignore_further_stops() -> None:
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
