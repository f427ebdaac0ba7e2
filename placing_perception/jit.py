# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The one compiler setting for perception's compiled kernels (numba).

Every kernel is compiled with `kernel`: nopython mode, the GIL released (the node's other
callbacks keep running), inlined into the kernels that call it (numba's IR inlining: a call
that passes arrays to a kernel compiled on its own costs reference counting on every call,
several times the work of a per-pixel helper), and cached on disk, so a restarted node loads
machine code instead of compiling it. numba keeps the cache beside the module when that folder
is writable, else in the user's cache folder; the environment variable NUMBA_CACHE_DIR moves
it. numba checks a cached kernel against its own source file's time stamp only: a kernel calls
only kernels of its own module, so that editing a helper recompiles its callers.
"""

from __future__ import annotations

import numba

__all__ = ['kernel']


def kernel(function):
    """Return `function` compiled with the perception setting (see the module docstring)."""
    return numba.njit(cache=True, nogil=True, inline='always')(function)
