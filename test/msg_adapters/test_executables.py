# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""retain_freed_memory: freed cloud-sized buffers are reused, not faulted in again."""

import subprocess
import sys
import textwrap

import pytest

# A 1280x720 cloud's raw take twenty times: two 18 MB copies (rcl's serialized message, then
# the Python bytes) made and freed; print the minor page faults of the last nineteen.
_ROUNDS = textwrap.dedent("""
    import resource, sys
    from msg_adapters.executables import retain_freed_memory
    if sys.argv[1] == 'retain':
        assert retain_freed_memory()
    size = 18_432_000
    source = bytes(size)
    for count in range(20):
        if count == 1:
            before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        serialized = bytearray(source)
        taken = bytearray(serialized)
        del serialized, taken
    print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
""")


def _faults(mode: str) -> int:
    out = subprocess.run([sys.executable, '-c', _ROUNDS, mode], capture_output=True,
                         text=True, timeout=60, check=True)
    return int(out.stdout.split()[-1])


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='glibc and getrusage')
def test_freed_cloud_sized_buffers_are_reused_without_page_faults():
    pages = 18_432_000 // 4096
    retained = _faults('retain')
    # at most the two buffers of one round faulted in once, where the heap had to grow
    assert retained <= 2 * pages, f'{retained} page faults in 19 rounds: buffers faulted again'
    # without it glibc gives the two freed buffers back to the kernel (their 36.9 MB at the
    # heap's top exceed its trim threshold, twice the 18 MB its mmap threshold grew to)
    assert _faults('plain') > 10 * pages
