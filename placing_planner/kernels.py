# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The planner's compiled kernels (numba), loaded before the first search.

Each module's kernels are compiled with cache=True: numba keeps machine code beside the module
when that folder is writable, else in the user's cache folder (NUMBA_CACHE_DIR moves it), so a
restarted node loads them in about 0.1 s instead of compiling them for seconds.
"""

from __future__ import annotations

from placing_planner import collision, placement, search_tree, support, support_batch, surface

__all__ = ['load_kernels']


def load_kernels() -> None:
    """Load (or compile) the kernels of collision, placement, search_tree and the support."""
    for module in (collision, placement, search_tree, support, support_batch, surface):
        module.load_kernels()
