"""Certified lower bound of ``min_{q in box} lambda_min(M(q))`` for a CasADi matrix function.

This is the primitive the design stage uses to certify LMIs over the workspace. Branch
and bound (:mod:`vimcert.bounds.bnb.maximise`) maximises ``-lambda_min(M(q))``: the certified side
is the lower bound of ``lambda_min`` (centred interval enclosures of ``M`` over sub-boxes,
then Weyl plus rigorous float eigenvalue bounds, see :mod:`vimcert.bounds.interval.linalg`); the
sampled side is the smallest ``lambda_min`` found at a point.

With ``threshold=t`` it answers "is ``lambda_min(M(q)) >= t`` for every ``q`` in the box?"
and stops as soon as that is decided: every sub-box proven ``>= t`` (``holds=True``), or a
point where a rigorous enclosure shows ``lambda_min < t`` (``holds=False``, the point is
``argmin``).

Examples
--------
>>> import casadi as ca, numpy as np
>>> q = ca.SX.sym("q", 1)
>>> M = ca.Function("M", [q], [ca.diag(ca.vertcat(2.0 + ca.cos(q), 3.0))])
>>> res = certified_lambda_min(M, [0.0], [np.pi], tol=1e-3, budget_s=10.0)
>>> bool(res.lower <= 1.0 <= res.sampled_min and res.certified)
True
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.bnb.executor import BoxExecutor
from vimcert.bounds.bnb.maximise import BnBResult, Maximiser
from vimcert.bounds.interval.arith import rup
from vimcert.bounds.interval.cholesky import cholesky_lmin_lower
from vimcert.bounds.interval.linalg import interval_sym_eig_bounds, interval_sym_eig_enclosure
from vimcert.bounds.sx.program import as_sx_function
from vimcert.bounds.sx.stack import StackEnclosure
from vimcert.bounds.sx.symmetric import SymStackEnclosure
from vimcert.bounds.taylor.linear import lmax_upper
from vimcert.bounds.workspace.c_h_zeta import signed_parts
from vimcert.bounds.workspace.model_order import by_width
from vimcert.errors import SolverError, WorkspaceError
from vimcert.progress import ProgressFn

__all__ = [
    "LambdaMinResult",
    "certified_lambda_min",
    "lambda_min_result",
    "lambda_min_search",
    "matrix_enclosure",
    "stack_lambda_min_lower",
]

Arr = NDArray[np.float64]


@dataclass(frozen=True)
class LambdaMinResult:
    """Sandwich of ``min_q lambda_min(M(q))`` over a box.

    Attributes
    ----------
    lower
        Certified: ``lambda_min(M(q)) >= lower`` for every ``q`` in the box.
    sampled_min
        Smallest ``lambda_min`` found at a point (sampled).
    argmin
        That point.
    certified
        Whether ``lower`` is a rigorous bound over the whole box (false only when the
        enclosure became non-finite).
    converged
        Whether the gap met ``tol`` or the threshold question was decided.
    gap
        Relative gap between ``lower`` and ``sampled_min``.
    threshold
        The threshold asked about, or None.
    holds
        With a threshold: True when proven everywhere, False when refuted at ``argmin``
        (re-checked with a rigorous point enclosure), None when undecided.
    worst_lo, worst_hi
        The sub-box with the smallest certified bound at the end.
    boxes
        Sub-boxes bounded.
    time_s
        Wall time.
    stopped
        Why the search ended (:attr:`vimcert.bounds.bnb.maximise.BnBResult.stopped`).
    """

    lower: float
    sampled_min: float
    argmin: Arr
    certified: bool
    converged: bool
    gap: float
    threshold: float | None
    holds: bool | None
    worst_lo: Arr
    worst_hi: Arr
    boxes: int
    time_s: float
    stopped: str = "converged"

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary."""
        return {
            "lower": self.lower,
            "sampled_min": self.sampled_min,
            "argmin": self.argmin.tolist(),
            "certified": self.certified,
            "converged": self.converged,
            "gap": self.gap,
            "threshold": self.threshold,
            "holds": self.holds,
            "worst_box": {"lo": self.worst_lo.tolist(), "hi": self.worst_hi.tolist()},
            "boxes": self.boxes,
            "time_s": self.time_s,
            "stopped": self.stopped,
        }


def _box(box_lo: Sequence[float] | Arr, box_hi: Sequence[float] | Arr, n: int) -> tuple[Arr, Arr]:
    lo = np.asarray(box_lo, dtype=np.float64).ravel()
    hi = np.asarray(box_hi, dtype=np.float64).ravel()
    if lo.size != n or hi.size != n:
        raise WorkspaceError(f"box has {lo.size}/{hi.size} bounds but the function takes {n}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise WorkspaceError("box bounds must be finite")
    if np.any(lo > hi):
        raise WorkspaceError("box lower bound exceeds upper bound")
    return lo, hi


def matrix_enclosure(M_fn: ca.Function) -> SymStackEnclosure:
    """A :class:`SymStackEnclosure` of the single matrix output of ``M_fn(q)``."""
    fn = as_sx_function(M_fn)
    if fn.n_in() != 1 or fn.n_out() != 1:
        raise SolverError("casadi", "M_fn must take one vector q and return one matrix", "")
    q = ca.SX.sym("q", int(fn.nnz_in(0)))
    mat = fn(ca.reshape(q, fn.size_in(0)))
    if mat.size1() != mat.size2():
        raise SolverError("casadi", f"M_fn returns a {mat.size1()}x{mat.size2()} matrix", "")
    return SymStackEnclosure([mat], q)


def _with_cholesky(mlo: Arr, mhi: Arr, lmin: Arr) -> Arr:
    """``max(lmin, interval Cholesky bound)`` per matrix (:mod:`vimcert.bounds.interval.cholesky`).

    Measured on the UR5's H (smallest eigenvalue 1.3e-4, a wrist rotor): on boxes of
    half-width 0.05 rad Weyl's bound is -0.11, the Cholesky bound 1.3097e-4 (0.3 % below
    the sampled minimum).
    """
    n_box, m, k = mlo.shape[0], mlo.shape[1], mlo.shape[-1]
    flo, fhi = mlo.reshape(-1, k, k), mhi.reshape(-1, k, k)
    mid = np.where(np.isfinite(flo) & np.isfinite(fhi), flo + 0.5 * (fhi - flo), 0.0)
    mid = 0.5 * (mid + np.swapaxes(mid, -1, -2))
    try:
        top = np.asarray(np.linalg.eigvalsh(mid)[:, 0], dtype=np.float64)
    except np.linalg.LinAlgError:
        return lmin
    chol = cholesky_lmin_lower(flo, fhi, lmin.reshape(-1), top)
    return np.maximum(lmin, chol.reshape(n_box, m))


def stack_lambda_min_lower(enc: StackEnclosure, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
    """Certified lower bounds of ``lambda_min(A_i(q))`` over each box, for every matrix.

    Wide boxes: centred interval matrices with Weyl and verified float eigenvalues; narrow
    boxes: the second-order bound of ``lambda_max(-A_i)`` (:mod:`vimcert.bounds.taylor.linear`);
    on both, the interval Cholesky bound (:mod:`vimcert.bounds.interval.cholesky`) when larger. An
    enclosure with its own ``lambda_min_lower(lo, hi, fallback)`` (the congruence bound of
    :class:`~vimcert.bounds.congruence.bound.CongruenceEnclosure`) is asked instead, with these
    interval bounds as its fallback.

    Parameters
    ----------
    enc
        Enclosure of the stack ``A_1, ..., A_m``.
    lo, hi
        Boxes ``(N, n)``.

    Returns
    -------
    tuple
        ``(lower, score)``: shape ``(N, m)`` and split scores ``(N, n)``.
    """

    def first(blo: Arr, bhi: Arr) -> tuple[Arr, Arr]:
        mlo, mhi, score = enc.enclose(blo, bhi)
        lmin, _ = interval_sym_eig_bounds(mlo, mhi)
        return _with_cholesky(mlo, mhi, lmin), score

    def second(blo: Arr, bhi: Arr) -> tuple[Arr, Arr]:
        lin = enc.linearise(blo, bhi)
        _, minus, _ = signed_parts(lin)  # lambda_max(-A) = -lambda_min(A)
        r_rep = np.repeat(lin.half, enc.m, axis=0)
        lmin = -lmax_upper(minus, r_rep).reshape(-1, enc.m)
        mlo, mhi, _ = enc.enclose(blo, bhi)
        return _with_cholesky(mlo, mhi, lmin), lin.score

    def interval(blo: Arr, bhi: Arr) -> tuple[Arr, Arr]:
        return by_width(blo, bhi, first, second, enc.relevant, getattr(enc, "wide", None))

    own = getattr(enc, "lambda_min_lower", None)
    if own is not None:  # e.g. the congruence bound (vimcert.bounds.congruence.bound)
        lower, score = own(lo, hi, interval)
        return np.asarray(lower), np.asarray(score)
    return interval(lo, hi)


def certified_lambda_min(
    M_fn: ca.Function | None,
    box_lo: Sequence[float] | Arr,
    box_hi: Sequence[float] | Arr,
    *,
    tol: float = 0.01,
    budget_s: float = 30.0,
    threshold: float | None = None,
    progress: ProgressFn | None = None,
    atol: float = 1e-12,
    batch: int = 2048,
    label: str = "lambda_min",
    max_boxes: int | None = None,
    executor: BoxExecutor | None = None,
    enclosure: StackEnclosure | None = None,
) -> LambdaMinResult:
    """Certified lower bound of the smallest eigenvalue of ``M(q)`` over a box.

    Parameters
    ----------
    M_fn
        CasADi function (SX, or expandable MX) of one vector ``q`` returning a square
        matrix; its symmetric part is used.
    box_lo, box_hi
        The box of ``q``.
    tol
        Relative gap at which to stop (``(sampled - lower) / max(|sampled|, |lower|)``).
    budget_s
        Wall-clock guard; on expiry the bound is still certified, just looser.
    threshold
        Decide ``lambda_min >= threshold`` over the box and stop once decided.
    progress
        Progress callback.
    atol
        Absolute gap at which to stop.
    batch
        Sub-boxes bisected per branch-and-bound step.
    label
        Name shown in progress messages.
    max_boxes
        Work budget in boxes (:func:`~vimcert.bounds.bnb.maximise.maximise`).
    executor
        Where boxes are evaluated (serial by default; :mod:`vimcert.bounds.bnb.executor`).
    enclosure
        A prebuilt enclosure of the single matrix (then ``M_fn`` may be None), e.g. a
        :class:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure`.

    Returns
    -------
    LambdaMinResult
        The certified lower bound, the sampled minimum and where it is attained.

    Examples
    --------
    >>> import casadi as ca
    >>> q = ca.SX.sym("q", 2)
    >>> M = ca.Function("M", [q], [ca.vertcat(ca.horzcat(2, ca.sin(q[0])),
    ...                                       ca.horzcat(ca.sin(q[0]), 2 + q[1]))])
    >>> res = certified_lambda_min(M, [-1, 0], [1, 1], threshold=0.5, budget_s=10)
    >>> res.holds
    True
    """
    t0 = time.perf_counter()
    search = lambda_min_search(
        M_fn,
        box_lo,
        box_hi,
        tol=tol,
        atol=atol,
        batch=batch,
        threshold=threshold,
        label=label,
        executor=executor,
        enclosure=enclosure,
    )
    return lambda_min_result(search.run(budget_s, max_boxes, progress, t0), threshold)


def lambda_min_search(
    M_fn: ca.Function | None,
    box_lo: Sequence[float] | Arr,
    box_hi: Sequence[float] | Arr,
    *,
    tol: float = 0.01,
    atol: float = 1e-12,
    batch: int = 2048,
    threshold: float | None = None,
    label: str = "lambda_min",
    executor: BoxExecutor | None = None,
    enclosure: StackEnclosure | None = None,
) -> Maximiser:
    """The resumable search behind :func:`certified_lambda_min` (it maximises ``-lambda_min``).

    Parameters are those of :func:`certified_lambda_min`; :func:`lambda_min_result` reads
    a :meth:`~vimcert.bounds.bnb.maximise.Maximiser.result` of it.
    """
    if enclosure is None:
        if M_fn is None:
            raise SolverError("casadi", "give M_fn or an enclosure", "bounding lambda_min")
        enc: StackEnclosure = matrix_enclosure(M_fn)
    else:
        enc = enclosure
    lo, hi = _box(box_lo, box_hi, enc.n)
    reduce = getattr(enc, "reduce_box", None)
    if reduce is not None:
        lo, hi = reduce(lo, hi)
    # eigenvalues are invariant under H -> S H S: the box folds by H's symmetries
    fold = getattr(enc, "fold_box", None)
    slack = 0.0
    if fold is not None:
        folded = fold(lo, hi)
        lo, hi, slack = folded.lo, folded.hi, folded.slack

    def bound(blo: Arr, bhi: Arr) -> tuple[Arr, Arr]:
        lower, score = stack_lambda_min_lower(enc, blo, bhi)
        if slack == 0.0:
            return -lower[:, 0], score
        return rup(slack - lower[:, 0]), score

    def value(x: Arr) -> Arr:
        mats = enc.points(x)[:, 0]
        ok = np.all(np.isfinite(mats), axis=(-2, -1))
        lam = np.full(x.shape[0], np.nan)
        if np.any(ok):
            lam[ok] = np.linalg.eigvalsh(mats[ok])[:, 0]
        return -lam

    def point_check(x: Arr) -> Arr:
        mlo, mhi = enc.enclose_points(x)
        (_, lmin_hi), _ = interval_sym_eig_enclosure(mlo[:, 0], mhi[:, 0])
        return -lmin_hi

    return Maximiser(
        bound,
        value,
        lo,
        hi,
        tol=tol,
        atol=atol,
        batch=batch,
        threshold=None if threshold is None else -float(threshold),
        point_check=point_check,
        label=label,
        executor=executor,
    )


def lambda_min_result(res: BnBResult, threshold: float | None = None) -> LambdaMinResult:
    """The :class:`LambdaMinResult` of a :func:`lambda_min_search`'s branch-and-bound result."""
    holds = None if res.decided is None else res.decided == "holds"
    return LambdaMinResult(
        lower=-res.upper,
        sampled_min=-res.lower,
        argmin=res.argmax,
        certified=bool(np.isfinite(res.upper)),
        converged=res.converged,
        gap=res.gap,
        threshold=None if threshold is None else float(threshold),
        holds=holds,
        worst_lo=res.worst_lo,
        worst_hi=res.worst_hi,
        boxes=res.boxes,
        time_s=res.time_s,
        stopped=res.stopped,
    )
