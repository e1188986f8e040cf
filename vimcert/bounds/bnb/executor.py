"""Where branch and bound evaluates its boxes: in this process, or on a Dask cluster.

:func:`~vimcert.bounds.bnb.maximise.maximise` evaluates each generation of child boxes in chunks of
a fixed size (independent of the executor) and concatenates the chunk results in chunk
order. A chunk's result depends only on the chunk, so every executor returns the same
arrays and the branch and bound takes the same decisions: results are bit-identical
between :class:`SerialExecutor` and :class:`DaskExecutor` for the same box budget.

:class:`DaskExecutor` either starts a ``dask.distributed.LocalCluster`` with ``workers``
single-threaded worker processes or joins the scheduler at ``address``, and places one
actor on each worker (:mod:`vimcert.bounds.bnb.dispatch`). The chunk task (the bound and
value functions, with their enclosures) is sent to each actor the first time it runs
it and kept there (the workspace scheduler alternates four tasks), so the model travels
once per worker; each call then ships only the boxes, as a direct call to the actor (one
message each way) rather than a Dask task (a dozen messages through the scheduler). The
chunks of one call are grouped into calls of about :data:`TASK_US` reference
microseconds (the per-box cost of :mod:`vimcert.bounds.workspace.cost_model`), at least one per
worker, so the overhead per call stays small against the work; each chunk is still
evaluated on its own, so the grouping does not change a bit. :meth:`DaskExecutor.submit`
runs one-off work (the sampled side's searches) on a worker while the caller goes on.
With two workers or more it asks for look-ahead (:mod:`vimcert.bounds.bnb.lookahead`):
several rounds call :meth:`DaskExecutor.run` from threads at once, with a priority (the
round the scheduler waits for first) and a flag that drops their queued calls; the calls
wait in this process's queue, one per worker at a time, handed out in priority order.

Dask is optional (``pip install 'vimcert[dask]'``): :func:`require_dask` names the extra
in one line when it is missing. Joining a scheduler is bounded by
:data:`CONNECT_TIMEOUT_S` for the TCP connection and again for Dask's handshake (an
``identity`` call the scheduler must answer), so a server that accepts and never answers
fails in one line instead of hanging. A local cluster has no dashboard (its HTTP server
on a free port, so a busy 8787 prints nothing), its workers write nothing to the
terminal and ignore SIGINT once started (Ctrl-C is this process's: it closes the cluster
and reports one line), and Dask's logging is kept to errors.

Examples
--------
>>> import numpy as np
>>> task = lambda lo, hi: (lo.sum(axis=1), hi - lo, hi.sum(axis=1))
>>> out = SerialExecutor().run(task, [(np.zeros((2, 1)), np.ones((2, 1)))])
>>> out[0][2].tolist()
[1.0, 1.0]
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import math
import re
import socket
import threading
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.bnb.blas_threads import set_blas_threads
from vimcert.bounds.bnb.dask_cluster import (
    CLUSTER_CONFIG,
    abandon_clusters,
    dask_config,
    quiet_dask_logging,
    silent_dask_logging,
    workers_stderr_silenced,
)
from vimcert.bounds.bnb.dispatch import KEEP_TASKS, SUBMIT_PRIORITY, ChunkRunner, Dispatcher
from vimcert.bounds.bnb.heap import keep_heap
from vimcert.errors import InputError, SolverError

__all__ = [
    "CONNECT_TIMEOUT_S",
    "LOCAL_US",
    "TASK_US",
    "WARM_MODULES",
    "BoxExecutor",
    "Cancelled",
    "ChunkTask",
    "DaskExecutor",
    "Done",
    "SerialExecutor",
    "check_scheduler",
    "group_chunks",
    "handshake",
    "require_dask",
]

#: How long each step of joining a scheduler may take, in seconds: the TCP connection,
#: then Dask's handshake (the scheduler answers an ``identity`` call). A bad address, or a
#: server that accepts and never answers, fails in this time with one line.
CONNECT_TIMEOUT_S = 10.0

#: Reference microseconds of work per Dask task (:mod:`vimcert.bounds.workspace.cost_model`): about
#: 0.1 s, against the scheduler's few milliseconds of overhead per task.
TASK_US = 100_000.0

#: A single chunk of fewer reference microseconds than this is evaluated in this process
#: even for a round computed ahead: a Dask task costs a few milliseconds of CPU between
#: the client, the scheduler and the worker, and the first generations of every round
#: are single chunks of a few boxes.
LOCAL_US = 10_000.0


class Cancelled(Exception):
    """Work no longer wanted (a round computed ahead that the schedule will not take)."""


_ADDRESS = re.compile(r"(?:(tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):([0-9]{1,5})")

Arr = NDArray[np.float64]
#: ``task(lo, hi) -> (upper bounds, split scores, values at the box centres)``.
ChunkTask = Callable[[Arr, Arr], tuple[Arr, Arr, Arr]]


class BoxExecutor(Protocol):
    """Evaluates a chunk task on a list of chunks, returning the results in order."""

    #: Number of workers (1 for serial).
    workers: int

    def run(
        self, task: ChunkTask, chunks: Sequence[tuple[Arr, Arr]], cost_us: float = 0.0
    ) -> list[tuple[Arr, Arr, Arr]]:
        """``[task(lo, hi) for lo, hi in chunks]``, possibly in parallel.

        ``cost_us`` is the task's static cost per box (reference microseconds), which
        sizes the batches sent to workers; it never changes a result.
        """
        ...

    def submit(self, fn: Callable[..., Any], task: Any, *args: Any) -> Any:
        """``fn(task, *args)``, possibly started elsewhere; ``.result()`` waits for it."""
        ...


class Done:
    """An already computed result with the ``.result()`` of a future."""

    def __init__(self, value: Any) -> None:
        self.value = value

    def result(self) -> Any:
        """The value."""
        return self.value


class SerialExecutor:
    """Evaluate chunks one after the other in this process."""

    workers = 1

    def run(
        self, task: ChunkTask, chunks: Sequence[tuple[Arr, Arr]], cost_us: float = 0.0
    ) -> list[tuple[Arr, Arr, Arr]]:
        """``[task(lo, hi) for lo, hi in chunks]``."""
        return [task(lo, hi) for lo, hi in chunks]

    def submit(self, fn: Callable[..., Any], task: Any, *args: Any) -> Done:
        """``fn(task, *args)``, now."""
        return Done(fn(task, *args))


#: Modules each worker imports as soon as it joins (before the first task arrives).
WARM_MODULES = ("vimcert.bounds.workspace.driver",)


def _import(modules: Sequence[str]) -> int:
    import importlib

    for name in modules:
        importlib.import_module(name)
    return len(modules)


def group_chunks(sizes: Sequence[int], cost_us: float, workers: int) -> list[range]:
    """Consecutive runs of chunks, one per task: about :data:`TASK_US` of work each, at
    least ``workers`` tasks when there are that many chunks, and near-equal runs.

    Examples
    --------
    >>> group_chunks([512] * 8, 65.0, 2)  # 33 ms per chunk: 3 chunks a task, 3 tasks
    [range(0, 3), range(3, 6), range(6, 8)]
    >>> group_chunks([512] * 8, 750.0, 2)  # 384 ms per chunk: one each
    [range(0, 1), range(1, 2), range(2, 3), range(3, 4), range(4, 5), range(5, 6), range(6, 7), range(7, 8)]
    >>> group_chunks([512, 100], 65.0, 2)
    [range(0, 1), range(1, 2)]
    """
    n = len(sizes)
    if n == 0:
        return []
    work = float(sum(sizes)) * max(float(cost_us), 0.0)
    tasks = max(min(n, max(int(workers), 1)), min(n, math.ceil(work / TASK_US)))
    per = math.ceil(n / tasks)
    return [range(s, min(s + per, n)) for s in range(0, n, per)]


def require_dask() -> Any:
    """Import ``dask.distributed``, or say in one line which extra installs it.

    Raises
    ------
    InputError
        When Dask is not installed (``--workers`` and ``--scheduler`` need it).
    """
    try:
        import dask.distributed as distributed
    except ImportError as exc:
        raise InputError(
            "--workers and --scheduler need Dask, which is not installed: "
            "pip install 'vimcert[dask]'"
        ) from exc
    return distributed


def handshake(address: str, timeout_s: float | None = None) -> dict[str, Any]:
    """Ask the scheduler at ``address`` who it is, within ``timeout_s`` seconds.

    ``timeout_s`` defaults to :data:`CONNECT_TIMEOUT_S`.

    Raises
    ------
    SolverError
        When it does not answer in time, or answers as something else.
    """
    from distributed.core import rpc

    if timeout_s is None:
        timeout_s = _timeout()

    async def ask() -> Any:
        remote = rpc(address)
        try:
            return await asyncio.wait_for(remote.identity(), timeout_s)
        finally:
            await remote.close_rpc()

    try:
        info = asyncio.run(asyncio.wait_for(ask(), timeout_s))
    except TimeoutError as exc:
        raise SolverError(
            "dask",
            f"the scheduler address {address} accepted the connection but did not answer Dask's "
            f"handshake within {timeout_s:g} s",
            "connecting",
        ) from exc
    except (OSError, ValueError, TypeError, MemoryError, KeyError) as exc:
        raise SolverError(
            "dask",
            f"the server at {address} did not answer as a Dask scheduler "
            f"({type(exc).__name__}: {exc})",
            "connecting",
        ) from exc
    if not isinstance(info, dict) or info.get("type") != "Scheduler":
        raise SolverError("dask", f"the server at {address} is not a Dask scheduler", "connecting")
    return info


def _timeout() -> float:
    return float(CONNECT_TIMEOUT_S)  # read at call time (tests shorten it)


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
        with socket.create_connection((host, port), timeout=_timeout()):
            pass
    except OSError as exc:
        reason = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise SolverError(
            "dask", f"cannot reach a scheduler at {address}: {reason}", "connecting"
        ) from exc


class _Remote:
    """A Dask future whose failure is one line."""

    def __init__(self, future: Any) -> None:
        self._future = future

    def result(self) -> Any:
        try:
            return self._future.result()
        except Exception as exc:
            raise SolverError("dask", f"{type(exc).__name__}: {exc}", "searching") from exc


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
        distributed = require_dask()
        quiet_dask_logging()
        self._cluster: Any = None
        self._client: Any = None
        # id -> (task, its key on the actors); the task is held so its id stays unique
        self._shared: dict[int, tuple[Any, int]] = {}
        self._keys = itertools.count(1)
        self._lock = threading.Lock()
        self._local = threading.Lock()
        self._dispatch: Any = None
        #: BLAS threads of this process before a local cluster (restored at close; 0: none)
        self._blas = 0
        if address is not None:
            check_scheduler(address)
            handshake(address)
        try:
            if address is not None:
                self._client = distributed.Client(address, timeout=f"{_timeout():g}s")
            else:
                assert workers is not None
                # the workers take the cores: this process coordinates on one BLAS thread
                # (the workers, forked from it, set theirs in worker_setup as well)
                self._blas = set_blas_threads(1)
                keep_heap()  # inherited by the forked workers (vimcert.bounds.bnb.heap)
                with workers_stderr_silenced(), dask_config().set(CLUSTER_CONFIG):
                    self._cluster = distributed.LocalCluster(
                        n_workers=int(workers),
                        threads_per_worker=1,
                        processes=processes,
                        dashboard_address=":0",  # no fixed port: a busy 8787 prints nothing
                        worker_dashboard_address=None,
                        preload=["vimcert.bounds.bnb.worker_setup"],
                    )
                self._client = distributed.Client(self._cluster)
        except (OSError, TimeoutError) as exc:
            self.close()
            raise SolverError("dask", f"{type(exc).__name__}: {exc}", "connecting") from exc
        except BaseException as exc:
            self.close()
            if address is None and self._cluster is None:
                # under the cluster's settings (its nannies may still be starting workers,
                # by fork) and without Dask's logging (their failures are the interrupt's)
                with silent_dask_logging(), dask_config().set(CLUSTER_CONFIG):
                    abandon_clusters()
            if address is None:
                if isinstance(exc, ValueError):
                    raise SolverError("dask", f"ValueError: {exc}", "starting a cluster") from exc
                raise
            if not isinstance(exc, Exception):
                raise
            raise SolverError(
                "dask",
                f"the server at {address} did not answer as a Dask scheduler "
                f"({type(exc).__name__}: {exc})",
                "connecting",
            ) from exc
        info = self._client.scheduler_info().get("workers", {})
        if not info:  # the chunks go to the actors of the workers present now
            where = address if address is not None else "the local cluster"
            self.close()
            raise SolverError(
                "dask", f"{where} has no workers (start dask worker processes first)", "connecting"
            )
        self.workers = max(len(info), 1)
        #: With two workers or more, the workspace scheduler keeps the next round of
        #: every quantity in flight (:mod:`vimcert.bounds.bnb.lookahead`).
        self.lookahead = self.workers >= 2
        # each worker imports the bounds now, while this process builds the model, and
        # holds the actor that evaluates its chunks (vimcert.bounds.bnb.dispatch)
        self._warm = [
            self._client.submit(_import, WARM_MODULES, workers=[addr], pure=False) for addr in info
        ]
        actors = [
            self._client.submit(ChunkRunner, actor=True, workers=[addr], pure=False)
            for addr in info
        ]
        self._dispatch = Dispatcher(actors, Cancelled)

    def _key(self, task: Any) -> int:
        """The task's key on the actors (each loads it the first time it runs it)."""
        with self._lock:  # rounds computed ahead call this from several threads
            if id(task) not in self._shared:
                if len(self._shared) >= KEEP_TASKS:
                    self._shared.clear()
                # a fresh key, never an id: a task freed and another at its address must
                # not find the first one's model on an actor
                self._shared[id(task)] = (task, next(self._keys))
            return self._shared[id(task)][1]

    def run(
        self,
        task: ChunkTask,
        chunks: Sequence[tuple[Arr, Arr]],
        cost_us: float = 0.0,
        *,
        priority: int = 0,
        remote: bool = False,
        cancel: threading.Event | None = None,
    ) -> list[tuple[Arr, Arr, Arr]]:
        """Send the chunks in groups (:func:`group_chunks`) to the workers, results in order.

        A single chunk is evaluated here unless ``remote`` (then this process only
        coordinates, :mod:`vimcert.bounds.bnb.lookahead`) and its static cost is
        :data:`LOCAL_US` or more; ``priority`` orders the queue (higher first). Neither
        changes a result. When ``cancel`` is set (and :meth:`cancel` called with it)
        while the groups wait, they are dropped and :class:`Cancelled` is raised.
        """
        if len(chunks) == 0 or (
            len(chunks) == 1 and (not remote or chunks[0][0].shape[0] * cost_us < LOCAL_US)
        ):
            with self._local:  # one chunk at a time here (the compiled kernels are shared)
                return [task(lo, hi) for lo, hi in chunks]
        key = self._key(task)
        groups = group_chunks([lo.shape[0] for lo, _ in chunks], cost_us, self.workers)
        futures = [
            self._dispatch.put(priority, key, task, "run", [chunks[i] for i in g], cancel)
            for g in groups
        ]
        if cancel is not None and cancel.is_set():  # set before they were queued
            self.cancel(cancel)
        try:
            parts: list[list[tuple[Arr, Arr, Arr]]] = [f.result() for f in futures]
        except Cancelled:
            raise
        except Exception as exc:  # a worker died or the task failed remotely
            if cancel is not None and cancel.is_set():
                raise Cancelled from exc
            raise SolverError("dask", f"{type(exc).__name__}: {exc}", "evaluating boxes") from exc
        return [r for part in parts for r in part]

    def cancel(self, flag: threading.Event) -> None:
        """Drop the queued groups of the :meth:`run` calls waiting with ``cancel=flag``."""
        self._dispatch.drop(flag)

    def raise_priority(self, flag: threading.Event, priority: int) -> None:
        """Give the queued groups of the runs with ``cancel=flag`` at least ``priority``."""
        self._dispatch.raise_priority(flag, priority)

    def submit(self, fn: Callable[..., Any], task: Any, *args: Any) -> Any:
        """Start ``fn(task, *args)`` on a worker (``task`` sent once); a future."""
        future = self._dispatch.put(SUBMIT_PRIORITY, self._key(task), task, "call", (fn, args))
        return _Remote(future)

    def close(self) -> None:
        """Close the client and any cluster this executor started."""
        if self._dispatch is not None:
            self._dispatch.close()
        with silent_dask_logging():
            with contextlib.suppress(Exception):
                if self._client is not None:
                    self._client.close()
            with contextlib.suppress(Exception):
                if self._cluster is not None:
                    self._cluster.close()
        self._client = self._cluster = None
        if self._blas:
            set_blas_threads(self._blas)
            self._blas = 0

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
