"""The report's expensive computations as independent, content-addressed jobs, run in parallel.

A section declares its expensive parts as :class:`Job` s (a cache entry: name, inputs, the
sources it depends on, and the function that computes it). :func:`run_jobs` computes every
job whose entry is not cached yet, in up to ``workers`` forked processes, longest first,
and hands each value to the parent's cache (in memory, and on disk when the cache is
enabled). The sections are then built one after another in the parent, in reading order,
and find every value in the cache; so the report's bytes do not depend on how many workers
ran or in which order they finished. A job's value is the same in any process: the engines
take no state from the process but their inputs.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vimcert.report.cache import ReportCache

__all__ = ["Job", "LogFn", "default_workers", "run_jobs"]

#: Called once per finished job: (section id, job name, seconds, how it was obtained).
LogFn = Callable[[str, str, float, str], None]


@dataclass(frozen=True)
class Job:
    """One cache entry a section needs.

    Attributes
    ----------
    section
        The section id it belongs to (for the log).
    name, inputs, depends
        The cache entry (:meth:`vimcert.report.cache.ReportCache.get_or_compute`).
    compute
        Computes the value (called in a worker process or in this one).
    weight
        Expected work, relative: heavier jobs start first.
    """

    section: str
    name: str
    inputs: dict[str, Any]
    depends: tuple[str | Path, ...]
    compute: Callable[[], Any] = field(compare=False)
    weight: float = 1.0

    def get(self, cache: ReportCache) -> Any:
        """The value through ``cache`` (computed here when no worker computed it)."""
        return cache.get_or_compute(self.name, self.inputs, self.depends, self.compute)


def default_workers() -> int:
    """``$VIMCERT_REPORT_JOBS`` when set, else the number of usable cores, at most 2."""
    explicit = os.environ.get("VIMCERT_REPORT_JOBS")
    if explicit and explicit.isdigit() and int(explicit) > 0:
        return int(explicit)
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    return max(1, min(2, cores))


#: The jobs of the running :func:`run_jobs` (inherited by forked workers, indexed by them).
_PENDING: list[Job] = []


def _work(index: int) -> tuple[int, Any, float]:
    job = _PENDING[index]
    start = time.perf_counter()
    return index, job.compute(), time.perf_counter() - start


def _fork_available() -> bool:
    return sys.platform != "win32" and "fork" in multiprocessing.get_all_start_methods()


def run_jobs(
    jobs: Sequence[Job], cache: ReportCache, workers: int, log: LogFn | None = None
) -> None:
    """Compute every job not yet cached; its value goes into ``cache``.

    Parameters
    ----------
    jobs
        The jobs of all sections (duplicates by cache key are computed once).
    cache
        The build's cache: values are stored on disk (when enabled) and in memory.
    workers
        Worker processes; 1 (or no ``fork`` on this platform) computes them here in turn.
    log
        Called as each job finishes.

    Notes
    -----
    An exception in a job is not raised here: the job is left uncomputed and the section
    that needs it computes it again in the parent, where its error is handled the way the
    section handles it (a "not available" block, or a bug).
    """
    pending: list[tuple[str, Job]] = []
    seen: set[str] = set()
    for job in jobs:
        # the key as the sources are now: a source edited while the jobs run does not move it
        key = cache.key(job.name, job.inputs, job.depends)
        if key in seen:
            continue
        seen.add(key)
        found, _ = cache.lookup(job.name, job.inputs, job.depends)
        if found:
            if log is not None:
                log(job.section, job.name, 0.0, "cached")
            continue
        pending.append((key, job))
    if not pending:
        return
    pending.sort(key=lambda kj: -kj[1].weight)
    if workers <= 1 or len(pending) == 1 or not _fork_available():
        for key, job in pending:
            start = time.perf_counter()
            try:
                value = job.compute()
            except Exception:  # the section recomputes it and handles the error itself
                continue
            _keep(cache, key, job, value)
            if log is not None:
                log(job.section, job.name, time.perf_counter() - start, "computed")
        return
    _PENDING[:] = [job for _, job in pending]
    try:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures: set[Future[tuple[int, Any, float]]] = {
                pool.submit(_work, i) for i in range(len(pending))
            }
            while futures:
                done, futures = wait(futures, return_when=FIRST_COMPLETED)
                for future in done:
                    try:
                        index, value, seconds = future.result()
                    except Exception:  # recomputed by its section in the parent
                        continue
                    key, job = pending[index]
                    _keep(cache, key, job, value)
                    if log is not None:
                        log(job.section, job.name, seconds, "computed")
    finally:
        _PENDING.clear()


def _keep(cache: ReportCache, key: str, job: Job, value: Any) -> None:
    cache.memory[key] = value
    cache.store(job.name, job.inputs, job.depends, value, key)
    cache.misses += 1
