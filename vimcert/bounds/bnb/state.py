"""The state of a branch and bound between generations: active boxes, and how they change.

:class:`SearchState` holds the active boxes with their certified bounds and split scores,
the largest bound of a retired box and the best attained point; :func:`retire`,
:func:`split` and :func:`evaluate` are the steps of a generation
(:class:`~vimcert.bounds.bnb.maximise.Maximiser` runs them). Every step depends only on the
computed values (ties broken by position), never on a clock.

Examples
--------
>>> import numpy as np
>>> done_mask(np.array([1.0, 1.2]), 0.995, 0.01, 0.0).tolist()
[True, False]
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.bnb.executor import BoxExecutor
from vimcert.bounds.bnb.heap import keep_heap
from vimcert.bounds.interval.arith import require_nearest_rounding

__all__ = [
    "CHUNK",
    "MIN_SPLIT",
    "SPLIT_FRACTION",
    "BoxTask",
    "SearchState",
    "done_mask",
    "evaluate",
    "generation_size",
    "no_nan",
    "retire",
    "split",
]

#: Boxes per chunk: the unit of work shipped to an executor (fixed, so that every
#: executor evaluates exactly the same arrays).
CHUNK = 512

#: A generation bisects at most this fraction of the active boxes (those with the largest
#: bounds), and at least :data:`MIN_SPLIT`. Best first is one box a generation; bisecting
#: the whole top ``batch`` at once also splits boxes that the children of the first ones
#: would have outranked. Measured on ur5_robot.urdf, one quantity alone at equal boxes
#: (see docs/bounds-tuning.md): c_H after 28000 boxes 19.6 % with every generation 2048
#: boxes wide, 13.2 % with 256; min eig H after 16000 boxes -2.59 against -1.14.
SPLIT_FRACTION = 0.25
#: The smallest generation (while that many boxes are active): 512 bisections are two
#: chunks of children (:data:`CHUNK`), so two Dask workers always share a generation. c_H
#: of ur5_robot.urdf after 28000 boxes was the same 13.2 % with 64, 256 and 512.
MIN_SPLIT = 512

Arr = NDArray[np.float64]
BoundFn = Callable[[Arr, Arr], tuple[Arr, Arr]]
ValueFn = Callable[[Arr], Arr]


def no_nan(ub: Arr) -> Arr:
    """Certified bounds with NaN read as ``+inf``: a NaN bound says nothing about its box.

    Kept as NaN, such a box was never split (``argsort`` puts NaN last), never retired into
    ``retired_max`` and invisible to ``max(retired_max, nan)``, so the upper bound was that
    of the other boxes: a function 3 on a box whose enclosure went NaN got ``upper`` 0.5,
    converged and certified. As ``+inf`` it keeps the box's parent bound (children are
    capped by it) or makes the result uncertified.

    Examples
    --------
    >>> no_nan(np.array([1.0, np.nan])).tolist()
    [1.0, inf]
    """
    return np.where(np.isnan(ub), np.inf, ub)


def done_mask(ub: Arr, lower: float, tol: float, atol: float) -> NDArray[np.bool_]:
    # an infinite bound (or no finite sample) is no gap: its slack would be infinite too,
    # and the box retired unrefined as "within tolerance"
    slack = np.maximum(tol * np.maximum(np.abs(ub), abs(lower)), atol)
    return np.isfinite(ub) & bool(np.isfinite(lower)) & (ub - lower <= slack)


@dataclass
class SearchState:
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


def retire(st: SearchState, tol: float, atol: float, threshold: float | None) -> None:
    """Retire the boxes that are done (within tolerance, below the threshold, or too small)."""
    done = done_mask(st.a_ub, st.lower, tol, atol)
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


def generation_size(n_active: int, batch: int) -> int:
    """Boxes to bisect in the next generation: :data:`SPLIT_FRACTION` of the ``n_active``
    boxes, at least :data:`MIN_SPLIT` and at most ``batch`` (and never more than active).

    Examples
    --------
    >>> generation_size(10, 2048), generation_size(1000, 2048), generation_size(10**6, 2048)
    (10, 512, 2048)
    """
    want = max(MIN_SPLIT, int(np.ceil(n_active * SPLIT_FRACTION)))
    return int(min(batch, n_active, want))


def split(st: SearchState, k: int) -> tuple[Arr, Arr, Arr, NDArray[np.bool_]]:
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


def evaluate(
    task: Callable[[Arr, Arr], tuple[Arr, Arr, Arr]],
    executor: BoxExecutor,
    lo: Arr,
    hi: Arr,
    cost_us: float = 0.0,
) -> tuple[Arr, Arr, Arr]:
    """Bounds, scores and centre values of boxes, in chunks of :data:`CHUNK`, in order.

    ``cost_us`` (the static cost per box) only sizes the executor's batches.
    """
    chunks = [(lo[s : s + CHUNK], hi[s : s + CHUNK]) for s in range(0, lo.shape[0], CHUNK)]
    out = executor.run(task, chunks, cost_us)
    return (
        no_nan(np.concatenate([o[0] for o in out])),
        np.vstack([o[1] for o in out]),
        np.concatenate([o[2] for o in out]),
    )


class BoxTask:
    """The chunk task: certified bounds, split scores and centre values (picklable)."""

    def __init__(self, bound: BoundFn, value: ValueFn) -> None:
        self.bound, self.value = bound, value

    def __call__(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
        # checked per chunk and in the process that bounds it (a Dask worker too), where
        # the heap is also kept for the chunk's temporaries (no page fault per array)
        require_nearest_rounding()
        keep_heap()
        ub, sc = self.bound(lo, hi)
        return ub, sc, self.value(lo + 0.5 * (hi - lo))
