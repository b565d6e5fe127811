"""Keep NumPy's temporaries on the heap (glibc ``mallopt``).

A right-hand-side evaluation at N = 4096 creates a few hundred temporary arrays of 32 KiB
to 128 KiB. With glibc's defaults, blocks from 128 KiB up are ``mmap``-ed and unmapped on
every free, and freed heap top above 128 KiB is trimmed back to the operating system, so
the same pages are faulted in again at the next operation: measured here as up to half
the run time spent in system calls. Raising the mmap and trim thresholds lets glibc reuse
those blocks. The setting is process-wide and changes nothing but allocator reuse; it is
applied once, when the first simulator is built, and skipped where glibc is absent or
``MAGLAUNCH_NO_MALLOPT=1`` is set.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os

_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_THRESHOLD = -3
_done = False


def tune_malloc() -> bool:
    """Raise glibc's mmap/trim thresholds once; returns whether the setting is active."""
    global _done
    if _done:
        return True
    if os.environ.get("MAGLAUNCH_NO_MALLOPT") == "1":
        return False
    name = ctypes.util.find_library("c")
    if not name:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    ok = mallopt(_M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1
    ok &= mallopt(_M_TRIM_THRESHOLD, 512 * 1024 * 1024) == 1
    ok &= mallopt(_M_TOP_PAD, 16 * 1024 * 1024) == 1
    _done = bool(ok)
    return _done
