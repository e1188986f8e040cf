"""The thread count of the OpenBLAS libraries loaded in this process, read and set.

NumPy's OpenBLAS starts one thread per core, and its idle threads spin before they sleep.
On a Dask cluster each single-threaded worker is one of as many processes as there are
cores, so a worker's BLAS threads only take CPU from the others: measured on the UR5
60000-box run, serially, one BLAS thread instead of two bounds the same boxes with 15 %
less CPU and no more wall time. Workers forked from the client inherit its loaded
OpenBLAS (an environment variable read when NumPy loads it comes too late), so
:func:`set_blas_threads` sets the count through the library's own call. The count never
changes a result here: the bound kernels' BLAS calls give the same bits with any count
(the serial and the Dask runs compare equal, byte for byte).

Examples
--------
>>> previous = set_blas_threads(1)
>>> set_blas_threads(previous) in (1, 0)
True
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator

__all__ = ["blas_libraries", "set_blas_threads"]

#: ``(setter, getter)`` symbol names, the 64-bit-integer builds (NumPy's wheels) first.
_SYMBOLS = (
    ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
    ("openblas_set_num_threads64_", "openblas_get_num_threads64_"),
    ("openblas_set_num_threads", "openblas_get_num_threads"),
)


def _mapped_paths() -> Iterator[str]:
    """Paths of the shared objects mapped into this process whose name says OpenBLAS."""
    seen: set[str] = set()
    with contextlib.suppress(OSError), open("/proc/self/maps", encoding="utf-8") as maps:
        for line in maps:
            path = line.rsplit(None, 1)[-1] if line.count(" ") >= 5 else ""
            if path.startswith("/") and "openblas" in path.lower() and path not in seen:
                seen.add(path)
                yield path


def blas_libraries() -> list[tuple[ctypes.CDLL, str, str]]:
    """The loaded OpenBLAS libraries with their set/get symbol names (none off Linux)."""
    found = []
    for path in _mapped_paths():
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for setter, getter in _SYMBOLS:
            if hasattr(lib, setter) and hasattr(lib, getter):
                found.append((lib, setter, getter))
                break
    return found


def set_blas_threads(count: int) -> int:
    """Set every loaded OpenBLAS to ``count`` threads; the previous count (0: none loaded)."""
    previous = 0
    for lib, setter, getter in blas_libraries():
        previous = max(previous, int(getattr(lib, getter)()))
        getattr(lib, setter)(ctypes.c_int(max(int(count), 1)))
    return previous
