"""The process's memory: freed arrays given back to the system (glibc; a no-op elsewhere).

glibc serves an allocation below its memory-map threshold from the heap, and a freed
block there goes back to the system only if it is at the heap's top. The samples of a
long log pass through many arrays of one channel's size (1.8 MiB for 240 s at 1 kHz),
so without these a command kept some 100 MiB it had freed beside what it used.
"""

from __future__ import annotations

import functools
import sys
from typing import Any

#: Arrays at least this large [bytes] get their own memory map, returned to the system when
#: freed (glibc's ``M_MMAP_THRESHOLD``; -3 is its ``mallopt`` parameter number).
MMAP_THRESHOLD_BYTES = 4 << 20


@functools.lru_cache(maxsize=1)
def _libc() -> Any:
    """The C library (a ``ctypes.CDLL``) on Linux, else None."""
    if not sys.platform.startswith("linux"):
        return None
    import ctypes   # not at import: the command line's start-up

    try:
        return ctypes.CDLL(None)
    except OSError:
        return None


def return_freed_arrays() -> bool:
    """Fix glibc's threshold above which an allocation is a memory map of its own.

    glibc raises the threshold (up to 32 MiB) each time a mapped block is freed, after
    which arrays of a few MiB come from the heap, which fragments and does not shrink: on
    240 s logs ``hopperid identify`` kept some 30 MiB it had freed (261 -> 234 MiB peak),
    ``update`` of 60 s logs 20 MiB (295 -> 273 MiB). A fixed threshold (as the
    ``MALLOC_MMAP_THRESHOLD_`` variable sets it) keeps the peak to what is in use; 4 MiB,
    not glibc's initial 128 KiB, because each mapped block costs fresh zeroed pages: at
    1 MiB identify's system time on that pair grew from 0.4 s to 4.8 s (at 4 MiB 1.9 s).
    A process-wide setting: the command line's own process sets it, not a library call.
    Returns whether it was set (not on another C library).
    """
    libc = _libc()
    try:
        return bool(libc is not None and libc.mallopt(-3, MMAP_THRESHOLD_BYTES))
    except AttributeError:   # musl and others have no mallopt
        return False


def release_freed_heap() -> bool:
    """Give the heap's free pages back to the system (glibc's ``malloc_trim(0)``: also
    those between blocks in use); a few ms. Called between the stages of a long log (a
    log read, a test's measurement built, a test identified). Returns whether it ran."""
    libc = _libc()
    if libc is None:
        return False
    try:
        libc.malloc_trim(0)
    except AttributeError:   # not glibc
        return False
    return True
