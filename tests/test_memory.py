"""The process's freed memory goes back to the system (``hopperid.memory``, glibc)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from hopperid import memory


def _rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


@pytest.mark.skipif(not sys.platform.startswith("linux") or memory._libc() is None, reason="glibc only")
def test_freed_heap_between_live_arrays_is_returned():
    """Arrays below glibc's memory-map threshold come from the heap: freeing most of them,
    with every 16th still in use, leaves their pages with the process until the heap's
    free pages are released (a long log's per-channel arrays did this)."""
    if not hasattr(memory._libc(), "malloc_trim"):
        pytest.skip("not glibc")
    memory.release_freed_heap()
    arrays = [np.ones(100 * 1024 // 8) for _ in range(800)]     # 80 MiB of 100 KiB arrays
    kept = arrays[::16]
    del arrays
    before = _rss_mib()
    assert memory.release_freed_heap()
    after = _rss_mib()
    assert before - after > 40, (before, after)    # of the 75 MiB freed
    assert all(float(a.sum()) == a.size for a in kept)   # the arrays in use are intact
