"""Dask worker preload for vimcert's local clusters: Ctrl-C belongs to the client.

A terminal sends SIGINT to its whole process group, the workers of a
``dask.distributed.LocalCluster`` included. The client (``vimcert bounds``) closes the
cluster and reports one line; a worker that also took the signal would print its own
traceback. Dask imports this module in each worker it starts (``preload``) and calls
:func:`dask_setup` in the worker's main thread, which ignores SIGINT from then on (the
client also starts the workers with SIGINT blocked, :mod:`vimcert.bounds.bnb.executor`).
"""

from __future__ import annotations

import contextlib
import signal
from typing import Any

from vimcert.bounds.bnb.blas_threads import set_blas_threads
from vimcert.bounds.bnb.heap import keep_heap

__all__ = ["dask_setup"]


def dask_setup(worker: Any) -> None:
    """Ignore SIGINT in this worker process (the client ends it); one BLAS thread; the
    heap kept (:mod:`vimcert.bounds.bnb.heap`).

    The worker is one single-threaded process per core: BLAS threads of its own would only
    take CPU from the other workers (:mod:`vimcert.bounds.bnb.blas_threads`).
    """
    with contextlib.suppress(ValueError):  # not the main thread: nothing to change
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    set_blas_threads(1)
    keep_heap()
