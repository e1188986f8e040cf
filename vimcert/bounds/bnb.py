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
the children in fixed-size chunks (:data:`CHUNK`) through an executor
(:mod:`vimcert.bounds.executor`: serial, or Dask). A child's bound is capped by its
parent's (the child is a subset). A box retires when its bound is within the tolerance of
the lower bound, or (with a ``threshold``) when it is proven below it.

The budget is work: ``max_boxes`` bounded boxes. Every decision depends only on computed
values, never on the clock (local ascent runs every :data:`POLISH_EVERY` generations), so
the same inputs and box budget give bit-identical results on any machine and with any
number of Dask workers. ``budget_s`` is only an outer wall-clock guard; when it fires the
result says so (``stopped == "time"``).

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
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.executor import BoxExecutor, SerialExecutor
from vimcert.bounds.search import local_ascent, sample_and_polish
from vimcert.progress import ProgressFn, report_progress

__all__ = ["BnBResult", "Maximiser", "maximise", "relative_gap"]

#: Boxes per chunk: the unit of work shipped to an executor (fixed, so that every
#: executor evaluates exactly the same arrays).
CHUNK = 512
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


def relative_gap(lower: float, upper: float) -> float:
    """``(upper - lower) / max(|upper|, |lower|)``; 0 when both are 0."""
    scale = max(abs(upper), abs(lower))
    if not np.isfinite(upper) or not np.isfinite(lower):
        return float("inf")
    return 0.0 if scale == 0.0 else (upper - lower) / scale


def _done(ub: Arr, lower: float, tol: float, atol: float) -> NDArray[np.bool_]:
    slack = np.maximum(tol * np.maximum(np.abs(ub), abs(lower)), atol)
    return ub - lower <= slack


@dataclass
class _Search:
    """The mutable state of one branch and bound: active boxes and the best point."""

    lo: Arr
    hi: Arr
    scale: Arr
    a_lo: Arr
    a_hi: Arr
    a_ub: Arr
    a_sc: Arr
    lower: float
    argmax: Arr
    boxes: int = 1
    generation: int = 0
    retired_max: float = -np.inf
    r_lo: Arr = field(default_factory=lambda: np.zeros(0))
    r_hi: Arr = field(default_factory=lambda: np.zeros(0))

    @property
    def upper(self) -> float:
        """Certified upper bound: the largest bound of any retired or active box."""
        return max(self.retired_max, float(np.max(self.a_ub)) if self.a_ub.size else -np.inf)

    def offer(self, vals: Arr, pts: Arr) -> None:
        """Take the best of attained values ``vals`` at ``pts`` if it beats the lower bound."""
        vals = np.where(np.isfinite(vals), vals, -np.inf)
        if vals.size == 0:
            return
        j = int(np.argmax(vals))
        if vals[j] > self.lower:
            self.lower, self.argmax = float(vals[j]), pts[j].copy()


def _retire(st: _Search, tol: float, atol: float, threshold: float | None) -> None:
    """Retire the boxes that are done (within tolerance, below the threshold, or too small)."""
    done = _done(st.a_ub, st.lower, tol, atol)
    if threshold is not None:
        done |= st.a_ub <= threshold
    done |= np.max((st.a_hi - st.a_lo) / st.scale, axis=1) <= 1e-13
    if not np.any(done):
        return
    r = int(np.argmax(np.where(done, st.a_ub, -np.inf)))
    if st.a_ub[r] > st.retired_max:
        st.retired_max = float(st.a_ub[r])
        st.r_lo, st.r_hi = st.a_lo[r].copy(), st.a_hi[r].copy()
    keep = ~done
    st.a_lo, st.a_hi, st.a_ub, st.a_sc = st.a_lo[keep], st.a_hi[keep], st.a_ub[keep], st.a_sc[keep]


def _split(st: _Search, k: int) -> tuple[Arr, Arr, Arr, NDArray[np.bool_]]:
    """Bisect the ``k`` active boxes with the largest bounds: children and their parents' bounds.

    Returns the children ``(lo, hi)``, the parent bound of each child and the mask of the
    active boxes not split.
    """
    order = np.argsort(-st.a_ub, kind="stable")
    pick = np.sort(order[:k])
    p_lo, p_hi, p_ub, p_sc = st.a_lo[pick], st.a_hi[pick], st.a_ub[pick], st.a_sc[pick]
    rest = np.ones(st.a_ub.size, dtype=bool)
    rest[pick] = False
    width = (p_hi - p_lo) / st.scale
    sc = np.where(np.isfinite(p_sc), p_sc, np.finfo(np.float64).max)
    sc = np.where(width > 0, sc, -1.0)
    dim = np.argmax(sc, axis=1)
    flat = np.max(sc, axis=1) <= 0.0  # no information: split the widest variable
    dim = np.where(flat, np.argmax(width, axis=1), dim)
    rows = np.arange(k)
    mid = p_lo[rows, dim] + 0.5 * (p_hi[rows, dim] - p_lo[rows, dim])
    c_lo = np.vstack([p_lo, p_lo])
    c_hi = np.vstack([p_hi, p_hi])
    c_hi[rows, dim] = mid
    c_lo[k + rows, dim] = mid
    return c_lo, c_hi, np.concatenate([p_ub, p_ub]), rest


def _evaluate(
    task: Callable[[Arr, Arr], tuple[Arr, Arr, Arr]],
    executor: BoxExecutor,
    lo: Arr,
    hi: Arr,
) -> tuple[Arr, Arr, Arr]:
    """Bounds, scores and centre values of boxes, in chunks of :data:`CHUNK`, in order."""
    chunks = [(lo[s : s + CHUNK], hi[s : s + CHUNK]) for s in range(0, lo.shape[0], CHUNK)]
    out = executor.run(task, chunks)
    return (
        np.concatenate([o[0] for o in out]),
        np.vstack([o[1] for o in out]),
        np.concatenate([o[2] for o in out]),
    )


class _BoxTask:
    """The chunk task: certified bounds, split scores and centre values (picklable)."""

    def __init__(self, bound: BoundFn, value: ValueFn) -> None:
        self.bound, self.value = bound, value

    def __call__(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
        ub, sc = self.bound(lo, hi)
        return ub, sc, self.value(lo + 0.5 * (hi - lo))


def _result(
    st: _Search, decided: str | None, stopped: str, tol: float, atol: float, time_s: float
) -> BnBResult:
    upper = st.upper
    if st.a_ub.size and float(np.max(st.a_ub)) >= st.retired_max:
        w = int(np.argmax(st.a_ub))
        worst_lo, worst_hi = st.a_lo[w].copy(), st.a_hi[w].copy()
    else:
        worst_lo, worst_hi = st.r_lo, st.r_hi
    lower = st.lower
    converged = decided is not None or bool(
        upper - lower <= max(tol * max(abs(upper), abs(lower)), atol)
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

    The constructor samples the box (the sampled side) and bounds it once (one box);
    :meth:`step` advances by generations until a box limit, a deadline or the end; its
    decisions depend only on computed values, so any sequence of steps with the same box
    limits gives the same state. :func:`maximise` is one step to the end; the workspace
    scheduler (:mod:`vimcert.bounds.schedule`) interleaves the steps of several searches.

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
        t0 = time.perf_counter()
        self.tol, self.atol, self.batch, self.label = tol, atol, batch, label
        self.threshold, self.point_check, self.value = threshold, point_check, value
        self.executor = executor or SerialExecutor()
        lo = np.asarray(lo, dtype=np.float64).ravel()
        hi = np.asarray(hi, dtype=np.float64).ravel()
        best = sample_and_polish(value, lo, hi, samples=samples)
        self.task = _BoxTask(bound, value)
        a_ub, a_sc = bound(lo[None, :].copy(), hi[None, :].copy())
        self.st = _Search(
            lo=lo,
            hi=hi,
            scale=np.where(hi > lo, hi - lo, 1.0),
            a_lo=lo[None, :].copy(),
            a_hi=hi[None, :].copy(),
            a_ub=a_ub,
            a_sc=a_sc,
            lower=best.value,
            argmax=best.x,
            r_lo=lo.copy(),
            r_hi=hi.copy(),
        )
        self.decided: str | None = "violated" if self._refuted() else None
        #: Why the last :meth:`step` ended (see :attr:`BnBResult.stopped`).
        self.stopped = "decided" if self.decided else "boxes"
        #: Wall time spent in this search (reported, never used for a decision).
        self.time_s = time.perf_counter() - t0

    @property
    def boxes(self) -> int:
        """Boxes bounded so far."""
        return self.st.boxes

    @property
    def finished(self) -> bool:
        """Decided, or no active box left (then converged or every box too small)."""
        return self.decided is not None or self.st.a_ub.size == 0

    @property
    def gap(self) -> float:
        """The current relative gap (:func:`relative_gap`)."""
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
        t0 = time.perf_counter()
        st, tol, atol = self.st, self.tol, self.atol
        while self.decided is None:
            _retire(st, tol, atol, self.threshold)
            if st.a_ub.size == 0:
                self.stopped = "exhausted"
                break
            if report is not None:
                report(f"{self.label}: gap {self.gap:.2%}, {st.a_ub.size} boxes")
            k = min(self.batch, st.a_ub.size)
            if limit is not None:
                k = min(k, (limit - st.boxes) // 2)
                if k <= 0:
                    self.stopped = "boxes"
                    break
            if deadline is not None and time.perf_counter() >= deadline:
                self.stopped = "time"
                break
            c_lo, c_hi, parent_ub, rest = _split(st, k)
            c_ub, c_sc, vals = _evaluate(self.task, self.executor, c_lo, c_hi)
            c_ub = np.minimum(c_ub, parent_ub)
            st.boxes += 2 * k
            st.generation += 1
            st.offer(vals, c_lo + 0.5 * (c_hi - c_lo))
            if st.generation % POLISH_EVERY == 0:
                cand = local_ascent(self.value, st.argmax, st.lo, st.hi)
                st.offer(np.array([cand.value]), cand.x[None, :])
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
