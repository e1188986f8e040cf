"""Vectorised branch and bound for the maximum of a function over a box.

The box is covered by sub-boxes at all times: every box is either *active* (still to be
refined) or *retired* (its certified upper bound is recorded in ``retired_max``). So
``upper = max(retired_max, max active bound)`` is a certified upper bound of the maximum
over the whole box at every moment, also when the time budget runs out. The lower bound
is the best value attained at a point (samples, box centres and local ascent), so it is
*sampled*.

Each *generation* takes the ``batch`` active boxes with the highest bounds (ties broken
by position, so the order is deterministic), bisects each along the variable with the
largest split score (the width contribution reported by the bound function), and bounds
the children in fixed-size chunks (:data:`~vimcert.bounds.bnb.state.CHUNK`) through an executor
(:mod:`vimcert.bounds.bnb.executor`: serial, or Dask). A child's bound is capped by its
parent's (the child is a subset). A box retires when its bound is within the tolerance of
the lower bound, or (with a ``threshold``) when it is proven below it.

The budget is work: ``max_boxes`` bounded boxes. Every decision depends only on computed
values, never on the clock (local ascent starts every :data:`POLISH_EVERY` generations and
its point is offered one generation later, so on a cluster it runs beside the boxes), so
the same inputs and box budget give bit-identical results on any machine and with any
number of Dask workers. ``budget_s`` is only an outer wall-clock guard; when it fires the
result says so (``stopped == "time"``).

:class:`Maximiser` is the search itself, resumable: its :meth:`~Maximiser.step` advances by
generations up to a box limit, so the workspace scheduler (:mod:`vimcert.bounds.workspace.schedule`)
can interleave several searches; :func:`maximise` runs one to its end. The active boxes
and the steps of a generation are in :mod:`vimcert.bounds.bnb.state`.

Examples
--------
>>> import numpy as np
>>> def bound(lo, hi):  # sup of -(x-0.3)^2 over a box, exactly
...     near = np.clip(0.3, lo, hi)
...     return -np.sum((near - 0.3) ** 2, axis=1), hi - lo
>>> res = maximise(bound, lambda x: -np.sum((x - 0.3) ** 2, axis=1),
...                np.zeros(2), np.ones(2), tol=0.01, atol=1e-9, budget_s=5.0)
>>> bool(res.upper >= 0.0 >= res.lower - 1e-9)
True
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.bnb.executor import BoxExecutor, SerialExecutor
from vimcert.bounds.bnb.heap import keep_heap
from vimcert.bounds.bnb.state import (
    BoxTask,
    SearchState,
    evaluate,
    generation_size,
    no_nan,
    retire,
    split,
)
from vimcert.bounds.interval.arith import require_nearest_rounding
from vimcert.bounds.search import local_ascent, sample_and_polish
from vimcert.progress import ProgressFn, report_progress

__all__ = ["BnBResult", "Maximiser", "maximise", "relative_gap"]

#: Local ascent from the best point every this many generations.
POLISH_EVERY = 8

Arr = NDArray[np.float64]
BoundFn = Callable[[Arr, Arr], tuple[Arr, Arr]]
ValueFn = Callable[[Arr], Arr]


@dataclass(frozen=True)
class BnBResult:
    """Outcome of :func:`maximise`.

    Attributes
    ----------
    lower
        Best attained value (sampled).
    argmax
        Where it was attained.
    upper
        Certified upper bound of the maximum over the whole box.
    gap
        ``relative_gap(lower, upper)``.
    converged
        Whether the gap met the tolerance (or the threshold question was decided).
    decided
        With a threshold: ``"holds"`` (max <= threshold proven), ``"violated"``
        (a point above it, re-checked by ``point_check`` when given) or None.
    boxes
        Number of boxes whose bound was computed.
    active
        Boxes still unrefined at the end.
    time_s
        Wall time.
    worst_lo, worst_hi
        The box with the largest bound at the end.
    stopped
        Why the search ended: ``"converged"``, ``"decided"``, ``"boxes"`` (the box budget
        was spent), ``"time"`` (the wall-clock guard fired; the only machine-dependent
        outcome) or ``"exhausted"`` (no box left to split).
    """

    lower: float
    argmax: Arr
    upper: float
    gap: float
    converged: bool
    decided: str | None
    boxes: int
    active: int
    time_s: float
    worst_lo: Arr
    worst_hi: Arr
    stopped: str = "converged"


def _ascend(task: BoxTask, x0: Arr, lo: Arr, hi: Arr) -> Any:
    """:func:`~vimcert.bounds.search.local_ascent` of the task's value from ``x0``."""
    return local_ascent(task.value, x0, lo, hi)


def _sample_start(task: BoxTask, lo: Arr, hi: Arr, samples: int) -> Any:
    """The sampled side's start: :func:`~vimcert.bounds.search.sample_and_polish` of the
    task's value function (module level, so a Dask worker can run it)."""
    keep_heap()  # often a worker's first task
    return sample_and_polish(task.value, lo, hi, samples=samples)


def relative_gap(lower: float, upper: float) -> float:
    """``(upper - lower) / max(|upper|, |lower|)``; 0 when both are 0."""
    scale = max(abs(upper), abs(lower))
    if not np.isfinite(upper) or not np.isfinite(lower):
        return float("inf")
    return 0.0 if scale == 0.0 else (upper - lower) / scale


def _result(
    st: SearchState, decided: str | None, stopped: str, tol: float, atol: float, time_s: float
) -> BnBResult:
    upper = st.upper
    if st.a_ub.size and float(np.max(st.a_ub)) >= st.retired_max:
        w = int(np.argmax(st.a_ub))
        worst_lo, worst_hi = st.a_lo[w].copy(), st.a_hi[w].copy()
    else:
        worst_lo, worst_hi = st.r_lo, st.r_hi
    lower = st.lower
    converged = decided is not None or bool(
        np.isfinite(upper)
        and np.isfinite(lower)
        and upper - lower <= max(tol * max(abs(upper), abs(lower)), atol)
    )
    if converged and stopped not in ("decided",):
        stopped = "converged"
    return BnBResult(
        lower=lower,
        argmax=st.argmax,
        upper=upper,
        gap=relative_gap(lower, upper),
        converged=converged,
        decided=decided,
        boxes=st.boxes,
        active=int(st.a_ub.size),
        time_s=time_s,
        worst_lo=worst_lo,
        worst_hi=worst_hi,
        stopped=stopped,
    )


class Maximiser:
    """A resumable branch and bound of ``max_{x in [lo, hi]} g(x)``: the heap between steps.

    The constructor starts sampling the box (the sampled side: Halton points and local
    ascent, on the executor, so the searches of a workspace sample in parallel on a
    cluster; the result is awaited the first time the search is read) and bounds it once
    (one box);
    :meth:`step` advances by generations until a box limit, a deadline or the end; its
    decisions depend only on computed values, so any sequence of steps with the same box
    limits gives the same state. :func:`maximise` is one step to the end; the workspace
    scheduler (:mod:`vimcert.bounds.workspace.schedule`) interleaves the steps of several searches.

    Parameters are those of :func:`maximise` without the budgets.
    """

    def __init__(
        self,
        bound: BoundFn,
        value: ValueFn,
        lo: Arr,
        hi: Arr,
        *,
        tol: float = 0.01,
        atol: float = 1e-12,
        batch: int = 2048,
        samples: int = 1024,
        threshold: float | None = None,
        point_check: ValueFn | None = None,
        label: str = "bound",
        executor: BoxExecutor | None = None,
    ) -> None:
        require_nearest_rounding()
        keep_heap()  # before the first chunk's temporaries (and before workers fork)
        t0 = time.perf_counter()
        self.tol, self.atol, self.batch, self.label = tol, atol, batch, label
        self.threshold, self.point_check, self.value = threshold, point_check, value
        self.executor = executor or SerialExecutor()
        lo = np.asarray(lo, dtype=np.float64).ravel()
        hi = np.asarray(hi, dtype=np.float64).ravel()
        self.task = BoxTask(bound, value)
        #: Static cost per box in reference microseconds (sizes the executor's batches).
        self.cost_us = 0.0
        self._start: Any = self.executor.submit(_sample_start, self.task, lo, hi, samples)
        self._polish: Any = None  # a local ascent under way (offered one generation later)
        a_ub, a_sc = bound(lo[None, :].copy(), hi[None, :].copy())
        a_ub = no_nan(np.asarray(a_ub, dtype=np.float64))
        self.st = SearchState(
            lo=lo,
            hi=hi,
            scale=np.where(hi > lo, hi - lo, 1.0),
            a_lo=lo[None, :].copy(),
            a_hi=hi[None, :].copy(),
            a_ub=a_ub,
            a_sc=a_sc,
            lower=-np.inf,
            argmax=lo + 0.5 * (hi - lo),
            r_lo=lo.copy(),
            r_hi=hi.copy(),
        )
        self.decided: str | None = None
        #: Why the last :meth:`step` ended (see :attr:`BnBResult.stopped`).
        self.stopped = "boxes"
        #: Wall time spent in this search (reported, never used for a decision).
        self.time_s = time.perf_counter() - t0
        if threshold is not None:
            self._settle()  # a threshold question may be refuted by the samples already

    def _settle(self) -> None:
        """Take the sampled start (before any other point is offered, as if computed here)
        and any local ascent under way; at the same points of the search on every executor."""
        if self._start is None and self._polish is None:
            return
        t0 = time.perf_counter()
        if self._start is not None:
            best = self._start.result()
            self._start = None
            self.st.lower, self.st.argmax = best.value, best.x
        self._take_polish()
        if self.decided is None and self._refuted():
            self.decided, self.stopped = "violated", "decided"
        self.time_s += time.perf_counter() - t0

    def _take_polish(self) -> None:
        if self._polish is not None:
            cand = self._polish.result()
            self._polish = None
            self.st.offer(np.array([cand.value]), cand.x[None, :])

    @property
    def boxes(self) -> int:
        """Boxes bounded so far."""
        return self.st.boxes

    @property
    def finished(self) -> bool:
        """Decided, or no active box left (then converged or every box too small)."""
        self._settle()
        return self.decided is not None or self.st.a_ub.size == 0

    @property
    def gap(self) -> float:
        """The current relative gap (:func:`relative_gap`)."""
        self._settle()
        return relative_gap(self.st.lower, self.st.upper)

    def _refuted(self) -> bool:
        st = self.st
        if self.threshold is None or not st.lower > self.threshold:
            return False
        if self.point_check is None:
            return True
        return bool(self.point_check(st.argmax[None, :])[0] > self.threshold)

    def step(
        self,
        limit: int | None = None,
        deadline: float | None = None,
        report: Callable[[str], None] | None = None,
    ) -> str:
        """Run generations until ``limit`` boxes in all, ``deadline`` (perf_counter) or the end.

        Returns (and keeps in :attr:`stopped`) why it stopped: ``"boxes"``, ``"time"``,
        ``"exhausted"`` or ``"decided"``. ``report(description)`` is called before each
        generation.
        """
        self._settle()
        t0 = time.perf_counter()
        st, tol, atol = self.st, self.tol, self.atol
        while self.decided is None:
            retire(st, tol, atol, self.threshold)
            if st.a_ub.size == 0:
                self.stopped = "exhausted"
                break
            if report is not None:
                report(f"{self.label}: gap {self.gap:.2%}, {st.a_ub.size} boxes")
            k = generation_size(st.a_ub.size, self.batch)
            if limit is not None:
                k = min(k, (limit - st.boxes) // 2)
                if k <= 0:
                    self.stopped = "boxes"
                    break
            if deadline is not None and time.perf_counter() >= deadline:
                self.stopped = "time"
                break
            c_lo, c_hi, parent_ub, rest = split(st, k)
            c_ub, c_sc, vals = evaluate(self.task, self.executor, c_lo, c_hi, self.cost_us)
            c_ub = np.minimum(c_ub, parent_ub)
            st.boxes += 2 * k
            st.generation += 1
            st.offer(vals, c_lo + 0.5 * (c_hi - c_lo))
            # the ascent started a generation ago (on a worker, beside this generation's
            # boxes) is offered now, on every executor, so the numbers do not depend on it
            self._take_polish()
            if st.generation % POLISH_EVERY == 0:
                args = (self.task, st.argmax.copy(), st.lo, st.hi)
                self._polish = self.executor.submit(_ascend, *args)
            if self._refuted():
                self.decided, self.stopped = "violated", "decided"
            st.a_lo = np.vstack([st.a_lo[rest], c_lo])
            st.a_hi = np.vstack([st.a_hi[rest], c_hi])
            st.a_ub = np.concatenate([st.a_ub[rest], c_ub])
            st.a_sc = np.vstack([st.a_sc[rest], c_sc])
        self.time_s += time.perf_counter() - t0
        return self.stopped

    def run(
        self,
        budget_s: float,
        max_boxes: int | None = None,
        progress: ProgressFn | None = None,
        t0: float | None = None,
    ) -> BnBResult:
        """Step to the end: ``max_boxes`` in all, or ``budget_s`` seconds after ``t0``.

        ``t0`` (perf_counter) defaults to when this search was created; progress is the
        larger of the time and box fractions spent.
        """
        start = time.perf_counter() - self.time_s if t0 is None else t0
        budget_s = max(float(budget_s), 1e-9)  # a zero budget still bounds the box once

        def report(description: str) -> None:
            done = (time.perf_counter() - start) / budget_s
            if max_boxes is not None:
                done = max(done, self.boxes / max(max_boxes, 1))
            report_progress(progress, min(done, 0.99), 1.0, description)

        self.step(max_boxes, start + budget_s, report)
        return self.result()

    def result(self) -> BnBResult:
        """The sandwich now (certified at every moment), and why the last step stopped."""
        self._settle()
        decided, stopped = self.decided, self.stopped
        if self.threshold is not None and decided is None and self.st.upper <= self.threshold:
            decided, stopped = "holds", "decided"
        return _result(self.st, decided, stopped, self.tol, self.atol, self.time_s)


def maximise(
    bound: BoundFn,
    value: ValueFn,
    lo: Arr,
    hi: Arr,
    *,
    tol: float = 0.01,
    atol: float = 1e-12,
    budget_s: float = 60.0,
    max_boxes: int | None = None,
    batch: int = 2048,
    samples: int = 1024,
    threshold: float | None = None,
    point_check: ValueFn | None = None,
    progress: ProgressFn | None = None,
    label: str = "bound",
    executor: BoxExecutor | None = None,
) -> BnBResult:
    """Sandwich ``max_{x in [lo, hi]} g(x)`` by branch and bound.

    Parameters
    ----------
    bound
        ``bound(lo, hi) -> (ub, score)``: certified upper bounds of ``g`` over boxes
        (shape ``(N,)``) and per-variable split scores (shape ``(N, n)``). Row ``i`` of
        the result must depend on row ``i`` of the input only.
    value
        ``value(x) -> g(x)`` at the rows of ``x`` (floats; sampled).
    lo, hi
        The box.
    tol, atol
        Stop when ``upper - lower <= max(tol * max(|upper|, |lower|), atol)``.
    budget_s
        Outer wall-clock guard in seconds (``stopped == "time"`` when it fires).
    max_boxes
        Work budget: the number of boxes to bound (None: no limit but ``budget_s``).
    batch
        Boxes bisected per generation.
    samples
        Initial Halton samples for the lower bound.
    threshold
        Decide ``max g <= threshold`` instead: stop as soon as it is proven or refuted.
    point_check
        ``point_check(x)``: certified lower bounds of ``g`` at points, used to confirm a
        refutation of the threshold (without it a sampled value refutes).
    progress
        Progress callback.
    label
        Name shown in progress messages.
    executor
        Where boxes are evaluated (default: serially in this process).

    Returns
    -------
    BnBResult
        The sandwich and how it was obtained.
    """
    t0 = time.perf_counter()
    search = Maximiser(
        bound,
        value,
        lo,
        hi,
        tol=tol,
        atol=atol,
        batch=batch,
        samples=samples,
        threshold=threshold,
        point_check=point_check,
        label=label,
        executor=executor,
    )

    return search.run(budget_s, max_boxes, progress, t0)
