"""Rounds of several branch and bounds in flight at once, taken in the serial order.

The workspace scheduler (:mod:`vimcert.bounds.workspace.schedule`) gives one round at a time to the
quantity of highest priority, and each round is a chain of generations, each waiting for
the last. On a cluster a round of one quantity rarely has the chunks to keep every worker
busy (its first generations have one chunk each, later ones four), and the workers wait
while this process splits the boxes between generations. The four searches are
independent, though: a quantity's state changes only through its own rounds, so its next
round computes the same boxes whenever it runs, as long as its box limit is the same.

:class:`Lookahead` therefore keeps the next round of every unfinished quantity in flight,
each on a copy of its search (:func:`fork`) in a thread of this process, its chunks on
the cluster. The scheduler still chooses exactly as in serial, from the committed states
only; the round it chooses is taken from the copy computed ahead (:meth:`Lookahead.take`,
which waits for it) and committed into the search; a copy whose limit is not the one the
scheduler chose (the last round, cut by the box budget) is discarded and the round run
again with the right limit. The results are therefore bit-identical to the serial
schedule's with any number of workers; only the idle time changes. What a look-ahead
costs is at most one round per quantity that the schedule never takes (at the end of
the budget), and the round the scheduler waits for has its chunks sent first (a priority,
raised for its chunks already queued when it is taken), so rounds computed ahead take
only the workers' idle time.

Examples
--------
>>> from vimcert.bounds.bnb.maximise import Maximiser
>>> import numpy as np
>>> def bound(lo, hi):
...     return np.max(np.abs(lo), axis=1) + np.max(hi - lo, axis=1), hi - lo
>>> m = Maximiser(bound, lambda x: np.max(np.abs(x), axis=1), -np.ones(2), np.ones(2))
>>> c = fork(m)
>>> c.step(40), m.boxes, c.boxes
('boxes', 1, 39)
>>> commit(m, c); m.boxes
39
"""

from __future__ import annotations

import copy
import threading
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from vimcert.bounds.bnb.executor import BoxExecutor, Cancelled, ChunkTask
from vimcert.bounds.bnb.maximise import Maximiser

__all__ = ["AHEAD_PRIORITY", "NEEDED_PRIORITY", "Lookahead", "commit", "fork", "parallel"]

#: Priority of the chunks of a round the scheduler waits for, and of a round
#: computed ahead (higher runs first on the cluster).
NEEDED_PRIORITY = 1
AHEAD_PRIORITY = 0


def parallel(quantities: Sequence[Any]) -> bool:
    """Whether every search evaluates on an executor that asks for look-ahead.

    Examples
    --------
    >>> parallel([])
    False
    """
    executors = [getattr(getattr(q, "search", None), "executor", None) for q in quantities]
    return bool(executors) and all(bool(getattr(e, "lookahead", False)) for e in executors)


def fork(search: Maximiser) -> Maximiser:
    """A copy of ``search`` that can step without touching it.

    A step replaces the arrays of its :class:`~vimcert.bounds.bnb.state.SearchState`
    (never writes into them), so a shallow copy of the search and of its state is enough.
    """
    twin = copy.copy(search)
    twin.st = copy.copy(search.st)
    return twin


def commit(search: Maximiser, twin: Maximiser) -> None:
    """Make ``search`` the state ``twin`` stepped to (its own executor kept)."""
    state = dict(twin.__dict__)
    state["executor"] = search.executor
    search.__dict__.update(state)


class _Tagged:
    """The executor of one round computed ahead: its chunks carry the round's priority,
    a single chunk goes to the cluster too unless it is cheap (this process coordinates),
    and a cancelled round stops at once, its chunks on the cluster cancelled."""

    def __init__(self, inner: BoxExecutor, ahead: _Ahead) -> None:
        self.inner, self.ahead = inner, ahead
        self.workers = inner.workers

    def run(self, task: ChunkTask, chunks: Sequence[Any], cost_us: float = 0.0) -> Any:
        if self.ahead.cancelled.is_set():
            raise Cancelled
        run: Any = self.inner.run
        if not getattr(self.inner, "lookahead", False):  # an executor without the keywords
            return run(task, chunks, cost_us)
        return run(
            task,
            chunks,
            cost_us,
            priority=self.ahead.priority,
            remote=True,
            cancel=self.ahead.cancelled,
        )

    def submit(self, fn: Any, task: Any, *args: Any) -> Any:
        return self.inner.submit(fn, task, *args)


class _Ahead:
    """One quantity's next round, stepping on a fork of its search in a thread."""

    def __init__(
        self,
        search: Maximiser,
        limit: int,
        deadline: float,
        pool: ThreadPoolExecutor,
        priority: int,
    ) -> None:
        self.limit, self.priority = limit, priority
        self.cancelled = threading.Event()
        self.twin = fork(search)
        self.inner = search.executor
        self.twin.executor = _Tagged(search.executor, self)  # type: ignore[assignment]
        self.future: Future[str] = pool.submit(self.twin.step, limit, deadline)

    def cancel(self) -> None:
        """Stop this round: before its next generation, and its chunks on the cluster now."""
        self.cancelled.set()
        cancel = getattr(self.inner, "cancel", None)
        if cancel is not None:
            cancel(self.cancelled)


class Lookahead:
    """The next round of every unfinished quantity, in flight; a context manager.

    Parameters
    ----------
    deadline
        The wall-clock guard (perf_counter) every round stops at.
    """

    def __init__(self, deadline: float) -> None:
        self.deadline = deadline
        self._pool = ThreadPoolExecutor(max_workers=8, thread_name_prefix="vimcert-round")
        self._ahead: dict[int, _Ahead] = {}
        #: Rounds taken from a look-ahead, and rounds run when chosen (none computed
        #: ahead, or one whose limit was not the one chosen).
        self.taken_ahead = 0
        self.run_when_chosen = 0

    def launch(self, search: Maximiser, limit: int, priority: int = AHEAD_PRIORITY) -> None:
        """Start the round of ``search`` up to ``limit`` boxes unless one is in flight."""
        if id(search) not in self._ahead:
            self._ahead[id(search)] = _Ahead(search, limit, self.deadline, self._pool, priority)

    def take(self, search: Maximiser, limit: int) -> str:
        """The round of ``search`` up to ``limit`` boxes, committed into it: the one
        computed ahead when it had this limit, else run now. Returns why it stopped."""
        ahead = self._ahead.pop(id(search), None)
        if ahead is not None and ahead.limit != limit:
            ahead.cancel()
            ahead = None
        if ahead is None:
            ahead = _Ahead(search, limit, self.deadline, self._pool, NEEDED_PRIORITY)
            self.run_when_chosen += 1
        else:
            self.taken_ahead += 1
        ahead.priority = NEEDED_PRIORITY  # its next generations go first
        raise_priority = getattr(ahead.inner, "raise_priority", None)
        if raise_priority is not None:  # and its groups already queued
            raise_priority(ahead.cancelled, NEEDED_PRIORITY)
        try:
            stopped = ahead.future.result()
        except BaseException:  # interrupted (Ctrl-C) or failed: stop this round's work too
            ahead.cancel()
            raise
        commit(search, ahead.twin)
        return stopped

    def close(self) -> None:
        """Cancel the rounds still in flight and wait for their threads."""
        for ahead in self._ahead.values():
            ahead.cancel()
        self._ahead.clear()
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> Lookahead:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
