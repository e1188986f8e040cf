"""Chunks to the workers of a Dask cluster by direct calls: one actor per worker, a queue here.

A Dask task costs its client, scheduler and worker a dozen messages (the graph, the
transitions, ``who_has``, the data fetch, the release); measured on two local workers,
15 ms of CPU per task at load 12 against 5 ms for a call to a Dask actor, which is one
message to the worker and one back. A generation of boxes is a handful of calls of
30-300 ms each, so that difference was much of what a 2-worker run spent beyond the
serial run's CPU.

:class:`ChunkRunner` is the actor, one per worker (created through Dask on the worker Dask
places it on): it holds the chunk tasks it was given (the model travels once per worker)
and evaluates chunks, or calls a function on a task (the sampled side's searches), in the
worker's actor thread. :class:`Dispatcher` is the queue in this process: one thread per
actor takes the job of highest priority (the round the workspace scheduler waits for
first, then the order of submission) whenever its worker is free, so a worker is never
handed a second job while another idles, and a job whose round was cancelled before it
started is dropped. The results do not depend on which worker ran a job or when.

Examples
--------
>>> import numpy as np
>>> runner = ChunkRunner()
>>> runner.load(1, lambda lo, hi: (lo.sum(axis=1), hi - lo, hi.sum(axis=1)))
1
>>> runner.run(1, [(np.zeros((2, 1)), np.ones((2, 1)))])[0][2].tolist()
[1.0, 1.0]
"""

from __future__ import annotations

import contextlib
import itertools
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import Future, InvalidStateError
from dataclasses import dataclass, field
from typing import Any

from vimcert.bounds.bnb.heap import keep_heap

__all__ = ["KEEP_TASKS", "SUBMIT_PRIORITY", "ChunkRunner", "Dispatcher", "Job"]

#: Chunk tasks an actor keeps (the workspace scheduler alternates four).
KEEP_TASKS = 8

#: Priority of one-off calls (the sampled side, awaited when a search is first read).
SUBMIT_PRIORITY = 2


def _run_chunks(task: Any, chunks: Sequence[tuple[Any, Any]]) -> list[Any]:
    return [task(lo, hi) for lo, hi in chunks]


def _settle(future: Future[Any], result: Any = None, exc: BaseException | None = None) -> None:
    """Give ``future`` its result or exception unless it has one (a dropped job's)."""
    with contextlib.suppress(InvalidStateError):
        if exc is not None:
            future.set_exception(exc)
        else:
            future.set_result(result)


class ChunkRunner:
    """The actor on one worker: the chunk tasks it holds, and calls on them."""

    def __init__(self) -> None:
        keep_heap()
        self._tasks: dict[int, Any] = {}

    def load(self, key: int, task: Any) -> int:
        """Keep ``task`` under ``key`` (the oldest dropped beyond :data:`KEEP_TASKS`)."""
        while len(self._tasks) >= KEEP_TASKS:
            self._tasks.pop(next(iter(self._tasks)))
        self._tasks[key] = task
        return key

    def run(self, key: int, chunks: Sequence[tuple[Any, Any]]) -> list[Any]:
        """``[task(lo, hi) for lo, hi in chunks]`` with the task under ``key``."""
        return _run_chunks(self._tasks[key], chunks)

    def call(self, key: int, fn: Callable[..., Any], args: tuple[Any, ...]) -> Any:
        """``fn(task, *args)`` with the task under ``key``."""
        return fn(self._tasks[key], *args)


@dataclass
class Job:
    """One call waiting for a worker: ``kind`` is ``"run"`` or ``"call"``."""

    priority: int
    seq: int
    key: int
    task: Any
    kind: str
    payload: Any
    cancel: threading.Event | None
    future: Future[Any] = field(default_factory=Future)


class Dispatcher:
    """Jobs to actors, highest priority first; one job per actor at a time.

    Parameters
    ----------
    actors
        Futures of the :class:`ChunkRunner` actors (resolved by each actor's thread).
    cancelled
        The exception a dropped job's future is given.
    """

    def __init__(self, actors: Sequence[Any], cancelled: type[BaseException]) -> None:
        self._cv = threading.Condition()
        self._jobs: list[Job] = []
        self._inflight: list[Job] = []
        self._seq = itertools.count()
        self._closed = False
        self._cancelled = cancelled
        self._threads = [
            threading.Thread(
                target=self._serve, args=(a,), name=f"vimcert-dispatch-{i}", daemon=True
            )
            for i, a in enumerate(actors)
        ]
        for t in self._threads:
            t.start()

    def put(
        self,
        priority: int,
        key: int,
        task: Any,
        kind: str,
        payload: Any,
        cancel: threading.Event | None = None,
    ) -> Future[Any]:
        """Queue a job; its future has the result (or the worker's exception)."""
        with self._cv:
            if self._closed:
                raise self._cancelled
            job = Job(priority, next(self._seq), key, task, kind, payload, cancel)
            self._jobs.append(job)
            self._cv.notify()
        return job.future

    def raise_priority(self, cancel: threading.Event, priority: int) -> None:
        """Give the queued jobs of the round with flag ``cancel`` at least ``priority``."""
        with self._cv:
            for job in self._jobs:
                if job.cancel is cancel:
                    job.priority = max(job.priority, priority)

    def drop(self, cancel: threading.Event) -> None:
        """Drop the jobs of the round with flag ``cancel``: the queued ones never run, and
        the futures of those in flight are cancelled now (their results, when they come,
        are discarded), so nothing waits for work no longer wanted."""
        with self._cv:
            dropped = [j for j in self._jobs if j.cancel is cancel]
            self._jobs = [j for j in self._jobs if j.cancel is not cancel]
            dropped += [j for j in self._inflight if j.cancel is cancel]
        for job in dropped:
            _settle(job.future, exc=self._cancelled())

    def _next(self) -> Job | None:
        with self._cv:
            while not self._jobs and not self._closed:
                self._cv.wait()
            if self._closed:
                return None
            best = max(self._jobs, key=lambda j: (j.priority, -j.seq))
            self._jobs.remove(best)
            self._inflight.append(best)
            return best

    def _serve(self, actor_future: Any) -> None:
        actor: Any = None
        loaded: set[int] = set()
        while True:
            job = self._next()
            if job is None:
                return
            if job.cancel is not None and job.cancel.is_set():
                self._done(job, exc=self._cancelled())
                continue
            try:
                if actor is None:
                    actor = actor_future.result()
                if job.key not in loaded:
                    if len(loaded) >= KEEP_TASKS:
                        loaded.clear()  # the actor drops its oldest; load again when needed
                    actor.load(job.key, job.task).result()
                    loaded.add(job.key)
                if job.kind == "run":
                    result = actor.run(job.key, job.payload).result()
                else:
                    fn, args = job.payload
                    result = actor.call(job.key, fn, args).result()
            except BaseException as exc:  # a worker failed or the cluster closed
                self._done(job, exc=exc)
            else:
                self._done(job, result)

    def _done(self, job: Job, result: Any = None, exc: BaseException | None = None) -> None:
        with self._cv:
            self._inflight.remove(job)
        _settle(job.future, result, exc)

    def close(self) -> None:
        """Stop the threads (a job in flight ends with the cluster); queued jobs cancelled."""
        with self._cv:
            self._closed = True
            jobs, self._jobs = self._jobs, []
            self._cv.notify_all()
        for job in jobs:
            _settle(job.future, exc=self._cancelled())
        for t in self._threads:
            t.join(timeout=0.2)
