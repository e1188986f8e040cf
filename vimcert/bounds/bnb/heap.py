"""glibc's heap kept in the process between chunks, so temporaries stop costing page faults.

A chunk of boxes allocates NumPy temporaries of 0.1-2 MB each, thousands of times. glibc's
malloc serves a request above its mmap threshold (128 KiB at start, raised adaptively) with
a fresh mapping and unmaps it on free, and trims the heap top back to the kernel above its
trim threshold: every such temporary then faults in zeroed pages again. Measured on the UR5
60000-box run, serially: 696,000 minor page faults and 2.9 s of system time in 22.5 s of
CPU; with the heap kept (:func:`keep_heap`) 46,000 faults and 0.3 s of system time, the
same JSON. Two processes faulting at once on the two virtual cores also slow each other
(the host zeroes and maps the pages), which is where much of a 2-worker Dask run's extra
CPU went.

:func:`keep_heap` sets, once per process, a fixed mmap threshold of :data:`MMAP_THRESHOLD`
(larger arrays are rare and still mapped), a trim threshold of :data:`TRIM_THRESHOLD` and a
top pad of :data:`TOP_PAD` through ``mallopt``. The memory stays with the process (its peak
resident size does not grow: the same arrays are reused). It never changes a result, only
where the bytes live. Off glibc it does nothing.

Examples
--------
>>> keep_heap() in (True, False)
True
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys
import threading

__all__ = ["MMAP_THRESHOLD", "TOP_PAD", "TRIM_THRESHOLD", "keep_heap"]

#: Requests above this many bytes are mapped (glibc's largest fixed threshold, 32 MiB).
MMAP_THRESHOLD = 32 * 1024 * 1024
#: Free memory at the heap top kept before it is given back to the kernel, in bytes.
TRIM_THRESHOLD = 256 * 1024 * 1024
#: Extra bytes the heap grows by each time it grows.
TOP_PAD = 64 * 1024 * 1024

# glibc's mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_THRESHOLD = -3

_lock = threading.Lock()
_done: dict[str, bool] = {}


def _libc() -> ctypes.CDLL | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    except OSError:
        return None
    return libc if hasattr(libc, "mallopt") else None


def keep_heap() -> bool:
    """Set glibc's malloc to keep its heap (once per process); whether it is set.

    A forked child inherits the setting with its parent's heap; a spawned process sets
    its own on its first call.
    """
    with _lock:
        if "set" not in _done:
            libc = _libc()
            ok = libc is not None
            if libc is not None:
                libc.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
                libc.mallopt.restype = ctypes.c_int
                for param, value in (
                    (_M_MMAP_THRESHOLD, MMAP_THRESHOLD),
                    (_M_TRIM_THRESHOLD, TRIM_THRESHOLD),
                    (_M_TOP_PAD, TOP_PAD),
                ):
                    ok = bool(libc.mallopt(param, value)) and ok
            _done["set"] = ok
        return _done["set"]
