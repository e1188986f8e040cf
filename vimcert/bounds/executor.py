"""Where branch and bound evaluates its boxes: in this process, or on a Dask cluster.

:func:`~vimcert.bounds.bnb.maximise` evaluates each generation of child boxes in chunks of
a fixed size (independent of the executor) and concatenates the chunk results in chunk
order. A chunk's result depends only on the chunk, so every executor returns the same
arrays and the branch and bound takes the same decisions: results are bit-identical
between :class:`SerialExecutor` and :class:`DaskExecutor` for the same box budget.

:class:`DaskExecutor` either starts a ``dask.distributed.LocalCluster`` with ``workers``
single-threaded worker processes or joins the scheduler at ``address``; the chunk task
(the bound and value functions, with their enclosures) is scattered to the workers the
first time it is run and kept there (the workspace scheduler alternates four tasks).

Examples
--------
>>> import numpy as np
>>> task = lambda lo, hi: (lo.sum(axis=1), hi - lo, hi.sum(axis=1))
>>> out = SerialExecutor().run(task, [(np.zeros((2, 1)), np.ones((2, 1)))])
>>> out[0][2].tolist()
[1.0, 1.0]
"""

from __future__ import annotations

import re
import socket
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from vimcert.errors import SolverError

__all__ = [
    "CONNECT_TIMEOUT_S",
    "BoxExecutor",
    "ChunkTask",
    "DaskExecutor",
    "SerialExecutor",
    "check_scheduler",
]

#: How long joining a scheduler may take: the TCP connection, then Dask's handshake. A bad
#: address fails in this time with one line instead of Dask's default 20 s of retries.
CONNECT_TIMEOUT_S = 5.0

_ADDRESS = re.compile(r"(?:(tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):([0-9]{1,5})")

Arr = NDArray[np.float64]
#: ``task(lo, hi) -> (upper bounds, split scores, values at the box centres)``.
ChunkTask = Callable[[Arr, Arr], tuple[Arr, Arr, Arr]]
#: Chunk tasks a :class:`DaskExecutor` keeps scattered on its workers.
_KEEP_TASKS = 8


class BoxExecutor(Protocol):
    """Evaluates a chunk task on a list of chunks, returning the results in order."""

    #: Number of workers (1 for serial).
    workers: int

    def run(self, task: ChunkTask, chunks: Sequence[tuple[Arr, Arr]]) -> list[tuple[Arr, Arr, Arr]]:
        """``[task(lo, hi) for lo, hi in chunks]``, possibly in parallel."""
        ...


class SerialExecutor:
    """Evaluate chunks one after the other in this process."""

    workers = 1

    def run(self, task: ChunkTask, chunks: Sequence[tuple[Arr, Arr]]) -> list[tuple[Arr, Arr, Arr]]:
        """``[task(lo, hi) for lo, hi in chunks]``."""
        return [task(lo, hi) for lo, hi in chunks]


def _call(task: ChunkTask, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
    return task(lo, hi)


def check_scheduler(address: str) -> None:
    """Refuse a scheduler address that is malformed or where nothing listens, quickly.

    Accepted: ``tcp://HOST:PORT``, ``tls://HOST:PORT`` or ``HOST:PORT`` (Dask's default
    is TCP), the port in 1..65535, an IPv6 host in brackets. The TCP connection is tried
    once with :data:`CONNECT_TIMEOUT_S`, so a refused port or an unroutable host is one
    line at once, not a hang.

    Raises
    ------
    SolverError
        Naming the address and what is wrong.

    Examples
    --------
    >>> try:
    ...     check_scheduler("http://localhost:8786")
    ... except SolverError as exc:
    ...     print(exc)
    solver dask failed while connecting: 'http://localhost:8786' is not a scheduler address (give tcp://HOST:PORT)
    """
    match = _ADDRESS.fullmatch(address.strip())
    if match is None or not 1 <= int(match.group(3)) <= 65535:
        raise SolverError(
            "dask", f"{address!r} is not a scheduler address (give tcp://HOST:PORT)", "connecting"
        )
    host, port = match.group(2).strip("[]"), int(match.group(3))
    try:
        with socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S):
            pass
    except OSError as exc:
        reason = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise SolverError(
            "dask", f"cannot reach a scheduler at {address}: {reason}", "connecting"
        ) from exc


class DaskExecutor:
    """Evaluate chunks on a Dask distributed cluster (a new LocalCluster or an existing one).

    Parameters
    ----------
    workers
        Start a ``LocalCluster`` with this many single-threaded workers.
    address
        Or join the scheduler at this address (``tcp://host:8786``).
    processes
        LocalCluster workers as processes (True) or threads in this process (False).

    Use as a context manager; the cluster it started is closed on exit.
    """

    def __init__(
        self, workers: int | None = None, address: str | None = None, *, processes: bool = True
    ) -> None:
        if (workers is None) == (address is None):
            raise SolverError("dask", "give exactly one of workers or address", "starting Dask")
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError as exc:
            raise SolverError("dask", f"dask.distributed is not installed ({exc})", "") from exc
        self._cluster: Any = None
        # id -> (task, its future on the workers); the task is held so its id stays unique
        self._shared: dict[int, tuple[ChunkTask, Any]] = {}
        if address is not None:
            check_scheduler(address)
        try:
            if address is not None:
                self._client = Client(address, timeout=f"{CONNECT_TIMEOUT_S:g}s")
            else:
                assert workers is not None
                self._cluster = LocalCluster(
                    n_workers=int(workers),
                    threads_per_worker=1,
                    processes=processes,
                    dashboard_address=None,
                )
                self._client = Client(self._cluster)
        except (OSError, TimeoutError) as exc:
            raise SolverError("dask", f"{type(exc).__name__}: {exc}", "connecting") from exc
        except Exception as exc:
            if address is None:
                if isinstance(exc, ValueError):
                    raise SolverError("dask", f"ValueError: {exc}", "starting a cluster") from exc
                raise
            # something listens at the address but is not a Dask scheduler: its bytes
            # decode as garbage frames (a MemoryError for a huge length, a ValueError)
            raise SolverError(
                "dask",
                f"the server at {address} did not answer as a Dask scheduler "
                f"({type(exc).__name__}: {exc})",
                "connecting",
            ) from exc
        self.workers = max(len(self._client.scheduler_info().get("workers", {})), 1)

    def run(self, task: ChunkTask, chunks: Sequence[tuple[Arr, Arr]]) -> list[tuple[Arr, Arr, Arr]]:
        """Submit every chunk, gather the results in chunk order."""
        if len(chunks) <= 1:
            return [task(lo, hi) for lo, hi in chunks]
        if id(task) not in self._shared:
            if len(self._shared) >= _KEEP_TASKS:
                self._shared.clear()
            self._shared[id(task)] = (task, self._client.scatter(task, broadcast=True, hash=False))
        shared = self._shared[id(task)][1]
        futures = [self._client.submit(_call, shared, lo, hi, pure=False) for lo, hi in chunks]
        try:
            results: list[tuple[Arr, Arr, Arr]] = self._client.gather(futures)
        except Exception as exc:  # a worker died or the task failed remotely
            raise SolverError("dask", f"{type(exc).__name__}: {exc}", "evaluating boxes") from exc
        return results

    def close(self) -> None:
        """Close the client and any cluster this executor started."""
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
