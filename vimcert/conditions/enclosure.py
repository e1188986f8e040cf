"""The workspace check shared by the state-dependent conditions, on top of the bounds primitive.

A condition that depends on the state reduces to a *family* of symmetric matrix functions
``M_j(q)`` (one per velocity-box vertex, since every condition is affine in ``qdot``) and a
required margin ``t``: it holds over the region iff ``lambda_min(M_j(q)) >= t`` for every
``j`` and every ``q`` in the joint box.

:func:`certify_family` runs *one* branch and bound for the whole family: the function
bounded is ``min_j lambda_min(M_j(q))``, each sub-box is enclosed for all members at once
(:class:`vimcert.bounds.sx.symmetric.SymStackEnclosure`, whose shared subexpressions such as
``dH/dq_i`` are enclosed once), and each member's interval matrix gets the rigorous
eigenvalue bound of :func:`vimcert.bounds.interval.linalg.interval_sym_eig_bounds`. This is the
stack form of :func:`vimcert.bounds.lambda_min.certified_lambda_min`, built from the same primitives;
only sub-boxes where some member is near the threshold are refined, instead of one search
per velocity vertex.

Rounding outside the enclosure: a member's constant part (``K_lo + eps D`` and the like) is
folded in floating point when the SX matrix is built, so the enclosure bounds the float
matrix, not the exact one of the gains. Each member carries ``rounding``, a proven upper
bound of that difference's 2-norm (:func:`vimcert.conditions.rounding.constant_error_bound`);
by Weyl's inequality the family's certified lower bound is lowered by the largest one, and
the branch and bound is asked to prove ``threshold + rounding`` (rounded up).

Work budget: inside ``with box_allowance(counter)`` every branch and bound draws its boxes
from ``counter`` (a :class:`BoxCounter`) and stops when it is empty, so how far a check got
depends on the work done, not on the machine's speed; the wall-clock ``budget_s`` is then
only an outer guard.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from vimcert.conditions.affine_family import AffineFamily, AffineForm, basis_enclosure
from vimcert.conditions.linalg import lambda_min
from vimcert.errors import SolverError, VimcertError

__all__ = [
    "BoxCounter",
    "FamilyMember",
    "FamilyResult",
    "box_allowance",
    "capped_allowance",
    "certify_family",
    "member_function",
]


class BoxCounter:
    """A work budget counted in boxes bounded, shared by the checks of one call.

    Examples
    --------
    >>> c = BoxCounter(100)
    >>> c.charge(30); c.left
    70
    >>> c.charge(200); c.left, c.spent
    (0, True)
    """

    def __init__(self, boxes: int, parent: BoxCounter | None = None) -> None:
        self.total = int(boxes)
        self.used = 0
        self.parent = parent

    @property
    def left(self) -> int:
        """Boxes left (never negative)."""
        return max(self.total - self.used, 0)

    @property
    def spent(self) -> bool:
        """Whether no box is left."""
        return self.left <= 0

    def charge(self, boxes: int) -> None:
        """Record ``boxes`` bounded (here and in the counter this one was carved from)."""
        self.used += int(boxes)
        if self.parent is not None:
            self.parent.charge(boxes)


_ALLOWANCE: contextvars.ContextVar[BoxCounter | None] = contextvars.ContextVar(
    "vimcert_box_allowance", default=None
)


@contextlib.contextmanager
def capped_allowance(boxes: int) -> Iterator[BoxCounter]:
    """A sub-allowance of at most ``boxes``, charged to the current one (if any)."""
    parent = _ALLOWANCE.get()
    cap = boxes if parent is None else max(min(boxes, parent.left), 1)
    with box_allowance(BoxCounter(cap, parent=parent)) as counter:
        assert counter is not None
        yield counter


@contextlib.contextmanager
def box_allowance(counter: BoxCounter | None) -> Iterator[BoxCounter | None]:
    """Make every :func:`certify_family` inside the block draw its boxes from ``counter``."""
    token = _ALLOWANCE.set(counter)
    try:
        yield counter
    finally:
        _ALLOWANCE.reset(token)


@dataclass(frozen=True)
class FamilyMember:
    """One matrix function of ``q`` in a family, tagged with the velocity it was built at.

    ``rounding`` bounds ``||M_float(q) - M_exact(q)||_2`` from folding the constant part in
    floats (0 when the matrix has no folded constants). ``affine``: the exact form
    ``M = C + L_H(H) + L_D(Hdot(q, qd))`` of the same matrix, when the condition provides
    it (:mod:`vimcert.conditions.affine_family`; its own rounding bounds, ``rounding``
    is then not used).
    """

    fn: ca.Function
    qd: np.ndarray
    label: str
    rounding: float = 0.0
    affine: AffineForm | None = None


@dataclass(frozen=True)
class FamilyResult:
    """Outcome of :func:`certify_family`.

    Attributes
    ----------
    holds
        Every member's certified lower bound reached the threshold.
    certified
        Every bound used is rigorous (and ``holds``).
    lower
        The smallest certified lower bound among the members checked (rounding deducted).
    worst_q, worst_qd
        The worst state found (smallest sampled eigenvalue), or None.
    worst_value
        ``lambda_min`` of the worst member at the worst state.
    checked
        How many members were checked.
    elapsed_s
        Wall time.
    worst_box
        ``(lo, hi)`` of the box whose certified bound is the smallest at the end: where the
        enclosure's slack binds when the family is not proved (None when not known).
    boxes
        Boxes the branch and bound bounded.
    """

    holds: bool
    certified: bool
    lower: float
    worst_q: np.ndarray | None
    worst_qd: np.ndarray | None
    worst_value: float | None
    checked: int
    elapsed_s: float
    worst_box: tuple[np.ndarray, np.ndarray] | None = None
    boxes: int = 0


def member_function(name: str, q: ca.SX, expr: ca.SX) -> ca.Function:
    """A CasADi function ``q -> expr`` (one matrix of a family)."""
    return ca.Function(name, [q], [expr])


Bound = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def _maximise_neg_lambda_min(
    bound: Bound,
    points: Callable[[np.ndarray], np.ndarray],
    point_check: Callable[[np.ndarray], np.ndarray],
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    tol: float,
    budget_s: float,
    threshold: float | None,
    max_boxes: int | None,
    backend: str,
    batch: int = 2048,
) -> Any:
    """Branch and bound of ``max_q max_j -lambda_min(M_j(q))``, sampled side from ``points``.

    ``bound`` encloses ``-min_j lambda_min`` per box (with split scores), ``points`` gives the
    members' float matrices at states ``(N, m, k, k)``; a backend failure inside either is
    reported as a :class:`SolverError` of ``backend``.
    """
    from vimcert.bounds.bnb.maximise import maximise

    def value(x: np.ndarray) -> np.ndarray:
        mats = points(x)
        ok = np.all(np.isfinite(mats), axis=(-3, -2, -1))
        out = np.full(x.shape[0], np.nan)
        if np.any(ok):
            out[ok] = -np.min(np.linalg.eigvalsh(mats[ok])[..., 0], axis=1)
        return out

    try:
        return maximise(
            bound,
            value,
            lo,
            hi,
            tol=tol,
            budget_s=budget_s,
            threshold=None if threshold is None else -float(threshold),
            point_check=point_check,
            label="lambda_min",
            max_boxes=max_boxes,
            batch=batch,
        )
    except VimcertError:
        raise
    except Exception as exc:  # a backend failure inside the enclosure
        raise SolverError(backend, f"{type(exc).__name__}: {exc}", "bounding lambda_min") from exc


def _stack_bound(
    mats: list[ca.SX],
    q: ca.SX,
    lo: np.ndarray,
    hi: np.ndarray,
    tol: float,
    budget_s: float,
    threshold: float | None,
    max_boxes: int | None = None,
) -> Any:
    """The graph path: interval replay of the members, interval eigenvalue bounds."""
    try:
        from vimcert.bounds.interval.linalg import (
            interval_sym_eig_bounds,
            interval_sym_eig_enclosure,
        )
        from vimcert.bounds.sx.symmetric import SymStackEnclosure
    except ImportError as exc:  # the bounds stage is a hard dependency of certification
        raise SolverError(
            "bounds", f"enclosure primitives unavailable ({exc})", "certifying"
        ) from exc
    enc = SymStackEnclosure(mats, q)

    def bound(blo: np.ndarray, bhi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mlo, mhi, score = enc.enclose(blo, bhi)
        lmin, _ = interval_sym_eig_bounds(mlo, mhi)  # (N, m)
        return -np.min(lmin, axis=1), score

    def point_check(x: np.ndarray) -> np.ndarray:
        mlo, mhi = enc.enclose_points(x)
        (_, lmin_hi), _ = interval_sym_eig_enclosure(mlo, mhi)
        return -np.min(lmin_hi, axis=1)

    return _maximise_neg_lambda_min(
        bound,
        enc.points,
        point_check,
        lo,
        hi,
        tol=tol,
        budget_s=budget_s,
        threshold=threshold,
        max_boxes=max_boxes,
        backend="casadi",
    )


#: Boxes bisected per generation on the affine path (its boxes are dearer, its bound tighter).
AFFINE_BATCH = 64


def _affine_bound(
    family: AffineFamily,
    lo: np.ndarray,
    hi: np.ndarray,
    tol: float,
    budget_s: float,
    threshold: float | None,
    max_boxes: int | None,
) -> Any:
    """The affine path: basis enclosed once per box, members composed exactly."""

    def bound(blo: np.ndarray, bhi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lower, score = family.lambda_min_lower(blo, bhi, threshold)
        return -np.min(lower, axis=1), score

    return _maximise_neg_lambda_min(
        bound,
        family.points,
        lambda x: bound(x, x)[0],
        lo,
        hi,
        tol=tol,
        budget_s=budget_s,
        threshold=threshold,
        max_boxes=max_boxes,
        backend="numpy",
        batch=AFFINE_BATCH,
    )


def certify_family(
    members: list[FamilyMember],
    q_lo: np.ndarray,
    q_hi: np.ndarray,
    threshold: float | None,
    *,
    tol: float,
    budget_s: float,
    seed: int = 0,
    dyn: Any = None,
    engine: str = "graph",
) -> FamilyResult:
    """Certify ``lambda_min(M_j(q)) >= threshold`` for every member over the joint box.

    Parameters
    ----------
    members
        The family (see :class:`FamilyMember`).
    q_lo, q_hi
        The joint box.
    threshold
        The required margin, or None for the tightest lower bound within ``tol``.
    tol
        Relative gap tolerance of the branch and bound (with a threshold it stops earlier,
        once the question is decided).
    budget_s
        Wall-time budget.
    seed
        Unused (kept for call compatibility).
    dyn
        The dynamics, when every member has an ``affine`` form: then the family is
        bounded on the affine path (one basis enclosure per box, second-order bounds;
        :mod:`vimcert.conditions.affine_family`), else member by member on its graph.
    engine
        The basis enclosure of the affine path (:func:`.affine_family.basis_enclosure`):
        ``"graph"`` or ``"trig"`` (H's certified trigonometric polynomial, tighter on wide
        boxes; the graph where H is not one).

    Returns
    -------
    FamilyResult
    """
    start = time.perf_counter()
    affine = dyn is not None and all(m.affine is not None for m in members)
    basis = basis_enclosure(dyn, engine) if affine else None
    if basis is not None and not np.any(basis.relevant):
        affine = False  # H constant: the affine path has no joint to expand in; the graph's
    rounding = 0.0 if affine else max((float(m.rounding) for m in members), default=0.0)
    # the float matrices must clear the threshold by the rounding; round the sum up
    target = None if threshold is None else math.nextafter(threshold + rounding, math.inf)
    if threshold is not None and rounding == 0.0:
        target = threshold
    counter = _ALLOWANCE.get()
    # an empty allowance still bounds the whole box once (one batch): rigorous, cheap
    max_boxes = None if counter is None else max(counter.left, 1)
    lo, hi = np.asarray(q_lo, float), np.asarray(q_hi, float)
    if affine:
        forms = [(m.affine, m.qd) for m in members]
        family = AffineFamily(forms, basis)  # type: ignore[arg-type]
        res = _affine_bound(family, lo, hi, tol, budget_s, target, max_boxes)
    else:
        q = ca.SX.sym("q", q_lo.size)
        res = _stack_bound([m.fn(q) for m in members], q, lo, hi, tol, budget_s, target, max_boxes)
    if counter is not None:
        counter.charge(res.boxes)
    # rounded down: a lower bound of the exact family's lambda_min
    lower = -float(res.upper)
    if rounding > 0.0:
        lower = math.nextafter(lower - rounding, -math.inf)
    rigorous = bool(np.isfinite(res.upper))
    if threshold is None:
        holds = rigorous
    else:
        holds = rigorous and (res.decided == "holds" or lower >= threshold)
    wq = np.asarray(res.argmax, dtype=float).reshape(-1)
    values = [float(lambda_min(np.array(m.fn(wq)).astype(float))) for m in members]
    j = int(np.argmin(values))
    return FamilyResult(
        holds=holds,
        certified=holds,
        lower=lower,
        worst_q=wq,
        worst_qd=members[j].qd,
        worst_value=float(values[j]),
        checked=len(members),
        elapsed_s=time.perf_counter() - start,
        worst_box=(
            np.asarray(res.worst_lo, dtype=float).reshape(-1),
            np.asarray(res.worst_hi, dtype=float).reshape(-1),
        ),
        boxes=int(res.boxes),
    )
