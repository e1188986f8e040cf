"""How vimcert starts a Dask ``LocalCluster``: its configuration, a quiet start, its clean-up.

:data:`CLUSTER_CONFIG` is the Dask configuration a local cluster is created under (worker
environment, queuing, no profiler, slow periodic checks); :func:`workers_stderr_silenced`
starts the worker processes with their stderr on the null device;
:func:`abandon_clusters` closes what an interrupted start left; :func:`quiet_dask_logging`
keeps Dask's logging to errors. :class:`~vimcert.bounds.bnb.executor.DaskExecutor` uses them.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
from collections.abc import Iterator
from typing import Any

__all__ = [
    "CLUSTER_CONFIG",
    "abandon_clusters",
    "dask_config",
    "quiet_dask_logging",
    "silent_dask_logging",
    "workers_stderr_silenced",
]


#: Dask configuration of a local cluster. Its workers start without Dask's default
#: ``MALLOC_TRIM_THRESHOLD_=65536`` (setting it turns off glibc's adaptive mmap threshold,
#: so every temporary array over 128 KiB is mapped and unmapped: measured, one 512-box
#: chunk of min eig H on the UR5 took 0.70-1.0 s of CPU with it and 0.22-0.26 s without,
#: in a worker as in a plain process).
CLUSTER_CONFIG: dict[str, Any] = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    # Dask's statistical profiler samples every worker's task thread every 10 ms: CPU
    # that grows with the wall time and serves only the dashboard, which is off
    "distributed.worker.profile.enabled": False,
    # workers forked from this process, which has imported NumPy, CasADi, Dask and the
    # bounds by then: a spawned worker imports them again, about 1 s of CPU each on the
    # two cores the run shares (fork is safe here: the cluster starts while the main
    # thread waits for it; macOS and Windows keep spawn)
    "distributed.worker.multiprocessing-method": (
        "fork" if sys.platform.startswith("linux") else "spawn"
    ),
    # one task per worker thread, the rest queued at the scheduler (the chunks themselves go
    # to the workers' actors through vimcert's own queue, vimcert.bounds.bnb.dispatch)
    "distributed.scheduler.worker-saturation": 1.0,
    # the periodic checks of an idle cluster took 12 % of a core (client and workers,
    # measured); slower ticks and monitors cost a fraction of that
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
}


def dask_config() -> Any:
    """``dask.config`` (imported when needed: Dask is optional)."""
    import dask

    return dask.config


@contextlib.contextmanager
def workers_stderr_silenced() -> Iterator[None]:
    """Start child processes with their stderr on the null device; this process keeps its own.

    A terminal's Ctrl-C goes to its whole process group, the workers included, and a
    worker taking it while Python starts prints a traceback no handler can stop (the
    signal mask is reset by the spawn). The workers report their failures through Dask
    (a failed task is a :class:`~vimcert.errors.SolverError` here), so their own stderr
    carries nothing the user needs; after start they ignore SIGINT
    (:mod:`vimcert.bounds.bnb.worker_setup`) and this process ends them. A Ctrl-C while they
    start interrupts the cluster's construction here: what it left is closed at once
    (:func:`abandon_clusters`).
    """
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no fd 2: nothing to protect
        yield
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


def abandon_clusters() -> None:
    """Close what a LocalCluster interrupted half-way left (Dask would try at exit and print
    a traceback for each worker that never started)."""
    with contextlib.suppress(Exception):
        from distributed.deploy.spec import SpecCluster

        for cluster in list(SpecCluster._instances):
            with contextlib.suppress(BaseException):
                cluster.close(timeout=5)
        SpecCluster._instances.clear()


_LOGGERS = ("distributed", "distributed.nanny", "distributed.worker", "distributed.scheduler")


@contextlib.contextmanager
def silent_dask_logging() -> Iterator[None]:
    """Dask's logging off while a cluster closes (levels restored after).

    A cluster closed while a worker's call is in flight (Ctrl-C) makes the scheduler log
    failed broadcasts to the workers it is ending: errors of the shutdown itself, not the
    user's, which would break the one line an interrupt prints.
    """
    loggers = [logging.getLogger(name) for name in _LOGGERS]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


def quiet_dask_logging() -> None:
    """Dask's own logging at errors only, here and in the workers it starts."""
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "error")
    for name in _LOGGERS:
        logging.getLogger(name).setLevel(logging.ERROR)
    # a worker killed while it starts leaves a never-retrieved task exception in the loop
    logging.getLogger("asyncio").setLevel(logging.CRITICAL)
