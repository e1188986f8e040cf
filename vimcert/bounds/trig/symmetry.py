"""Exact symmetries of a trigonometric matrix polynomial, and the box folds they prove.

A map ``g`` of joint space that reflects some coordinates (``q_k -> -q_k``) and shifts
some by half a period (``q_k -> q_k + pi``) sends every basis function of a
:class:`~vimcert.bounds.trig.poly.TrigPoly` to plus or minus itself: ``sin(j q)`` changes
sign under the reflection, ``cos(j q)`` and ``sin(j q)`` pick up ``(-1)^j`` under the
shift. So ``P(g q)`` is ``P(q)`` with some monomials negated, and :func:`find_symmetries`
decides exactly, from the stored monomials and the exact zeros among the coefficients,
whether ``P(g q) = S P(q) S`` for a diagonal sign matrix ``S`` (the entry ``(a, b)`` needs
every nonzero monomial to take the sign ``s_a s_b``). Nothing is sampled: the check is a
statement about the polynomial's coefficients, so it holds for every real ``q``.

Every quantity the workspace bounds is invariant under ``H -> S H S`` and ``q -> g q``
(eigenvalues, the spectral norms of ``dH/dq_i``, which become ``+-S dH/dq_i S``, and
zeta's supremum over unit ``qdot``, which flips signs of ``qdot``), so its supremum over a
box ``X`` equals its supremum over a smaller box ``X' ⊂ X`` as long as every ``q`` in
``X`` has an image in ``X'`` under the symmetries. :func:`fold_box` builds ``X'`` one
coordinate at a time (:class:`FoldStep`); each step needs the other coordinates the
symmetry moves to keep their intervals (a full period, or symmetric about 0 for a pure
reflection) and halves the folded one at a centre of the symmetry (checked with outward
rounding of the multiples of pi).

The certified function is the robot's ``f = P + E`` with ``|E| <= eps`` (the fit's
residual), which need not share ``P``'s symmetry: ``|f(q) - S f(g q) S| <= 2 eps``
entrywise. :func:`fold_slack` turns that into the amount a bound over ``X'`` is widened
by to hold over ``X`` (``2 sum_i ||Eps_i||_F``; Weyl's inequality for the eigenvalues, the
triangle inequality for the norms).

Examples
--------
>>> import numpy as np
>>> p = TrigPoly(2, np.array([0, 1]), np.array([1, 1]),
...              np.array([[0, 0], [0, 1], [1, 0]]), np.array([[2.0], [1.0], [1.0]]),
...              np.array([0.0]))  # 2 + cos q_1 + cos q_0
>>> syms = find_symmetries(p, 1)
>>> [s.describe() for s in syms]
['-q0', '-q1', '-q0 -q1']
>>> fold = fold_box(np.array([-3.0, -3.0]), np.array([3.0, 3.0]), syms)
>>> fold.lo.tolist(), fold.hi.tolist()
([0.0, 0.0], [3.0, 3.0])
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.trig.poly import TrigPoly

__all__ = [
    "FOLD_SYMMETRIES",
    "MAX_SEARCH_DIMS",
    "Fold",
    "FoldStep",
    "Symmetry",
    "find_symmetries",
    "fold_box",
    "fold_slack",
    "no_fold",
]

Arr = NDArray[np.float64]
BoolArr = NDArray[np.bool_]

#: Whether the workspace quantities fold their boxes by the proven symmetries.
FOLD_SYMMETRIES = True
#: The search enumerates ``4^d`` candidate maps; above this many variables it is skipped.
MAX_SEARCH_DIMS = 8
#: A fold is kept when it leaves at most this fraction of the coordinate's width.
KEEP = 0.9

_PI_LO = float(np.pi)  # the float below pi
_PI_HI = float(np.nextafter(np.pi, np.inf))


@dataclass(frozen=True)
class Symmetry:
    """``P(g q) = S P(q) S`` for ``g``: reflect ``q_k`` where ``reflect``, then add ``pi``
    where ``shift``.

    Attributes
    ----------
    reflect, shift
        ``(n,)`` masks over all variables of ``q``.
    signs
        ``(k,)`` the diagonal of ``S`` (+-1).
    """

    reflect: BoolArr
    shift: BoolArr
    signs: NDArray[np.int64]

    @property
    def support(self) -> list[int]:
        """The coordinates ``g`` moves."""
        return [int(j) for j in np.nonzero(self.reflect | self.shift)[0]]

    def describe(self) -> str:
        """E.g. ``"-q1 q2+pi"``."""
        parts = []
        for j in self.support:
            body = f"-q{j}" if self.reflect[j] else f"q{j}"
            parts.append(body + ("+pi" if self.shift[j] else ""))
        return " ".join(parts)

    def apply(self, q: Arr) -> Arr:
        """``g q`` in floats (for tests and reports; not used by any bound)."""
        out = np.where(self.reflect, -q, q)
        return np.where(self.shift, out + np.pi, out)


@dataclass(frozen=True)
class FoldStep:
    """Coordinate ``k`` cut to ``[lo, hi]``: a point outside has its image under
    ``symmetry`` inside (the other coordinates keep their intervals)."""

    symmetry: Symmetry
    k: int
    lo: float
    hi: float


@dataclass(frozen=True)
class Fold:
    """A box folded by symmetries: the box to search and how it was obtained.

    Attributes
    ----------
    lo, hi
        The folded box (inside the box given to :func:`fold_box`).
    steps
        The folds, in order.
    slack
        Amount to add to an upper bound over the folded box so it holds over the whole
        box (:func:`fold_slack`; 0 without folds).
    """

    lo: Arr
    hi: Arr
    steps: tuple[FoldStep, ...] = field(default=())
    slack: float = 0.0

    def describe(self) -> list[str]:
        """One line per fold, e.g. ``"q1 in [-3.1416, 0] (q1+pi)"``."""
        return [f"q{s.k} in [{s.lo:.6g}, {s.hi:.6g}] ({s.symmetry.describe()})" for s in self.steps]


def no_fold(lo: Arr, hi: Arr) -> Fold:
    """The identity fold."""
    return Fold(np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64))


def _monomial_bits(poly: TrigPoly) -> NDArray[np.int64]:
    """``(S, 2n)`` parities: column ``k`` the sign under reflecting ``q_k`` (odd in
    ``sin``), column ``n + k`` the sign under shifting ``q_k`` by pi (odd frequency)."""
    bits = np.zeros((poly.size, 2 * poly.n), dtype=np.int64)
    b = poly.index
    sin = (b > 0) & (b % 2 == 0)
    odd = ((b + 1) // 2) % 2 == 1
    bits[:, poly.dims] = sin
    bits[:, poly.n + poly.dims] = odd
    return bits


def _signs(parity: dict[tuple[int, int], int], k: int) -> NDArray[np.int64] | None:
    """``s`` with ``s_a s_b = (-1)^parity[a, b]`` for every given entry, or None."""
    label = [-1] * k
    adj: list[list[tuple[int, int]]] = [[] for _ in range(k)]
    for (a, b), p in parity.items():
        if a == b:
            if p:
                return None
            continue
        adj[a].append((b, p))
        adj[b].append((a, p))
    for root in range(k):
        if label[root] >= 0:
            continue
        label[root] = 0
        stack = [root]
        while stack:
            a = stack.pop()
            for b, p in adj[a]:
                want = label[a] ^ p
                if label[b] < 0:
                    label[b] = want
                    stack.append(b)
                elif label[b] != want:
                    return None
    return np.array([1 - 2 * v for v in label], dtype=np.int64)


_LAST: list[tuple[TrigPoly, int, list[Symmetry]]] = []


def find_symmetries(poly: TrigPoly, k: int) -> list[Symmetry]:
    """Every reflection/half-period map ``g`` with ``P(g q) = S P(q) S`` exactly.

    Parameters
    ----------
    poly
        The upper triangle of a symmetric ``k x k`` matrix (``numpy.triu_indices`` order).
    k
        The matrix size.

    Returns
    -------
    list of Symmetry
        Every such ``g`` other than the identity, with its ``S`` (empty when ``P`` depends
        on more than :data:`MAX_SEARCH_DIMS` variables: the search is not run).
    """
    if _LAST and _LAST[0][0] is poly and _LAST[0][1] == k:
        return list(_LAST[0][2])  # the robot being bounded: its enclosures share one poly
    found = _search(poly, k)
    _LAST[:] = [(poly, k, found)]
    return list(found)


def _search(poly: TrigPoly, k: int) -> list[Symmetry]:
    """:func:`find_symmetries` without the cache."""
    iu = np.triu_indices(k)
    if poly.n_out != iu[0].size:
        raise ValueError(f"{poly.n_out} outputs are not the upper triangle of a {k}x{k} matrix")
    d = int(poly.dims.size)
    if d == 0 or d > MAX_SEARCH_DIMS:
        return []
    bits = _monomial_bits(poly)
    cols = np.concatenate([poly.dims, poly.n + poly.dims])
    vb = bits[:, cols]  # (S, 2d)
    first: dict[int, int] = {}
    diffs = []
    for e in range(poly.n_out):
        rows = np.nonzero(poly.coef[:, e] != 0.0)[0]
        if rows.size == 0:
            continue
        first[e] = int(rows[0])
        diffs.append(vb[rows] ^ vb[rows[0]])
    cand = np.array(list(itertools.product((0, 1), repeat=2 * d)), dtype=np.int64)[1:]
    if diffs:
        dm = _row_basis(np.unique(np.vstack(diffs), axis=0))  # at most 2d rows
        ok = np.all((dm @ cand.T) % 2 == 0, axis=0)
        cand = cand[ok]
    found = []
    for g in cand:
        parity = {(int(iu[0][e]), int(iu[1][e])): int(vb[m] @ g % 2) for e, m in first.items()}
        s = _signs(parity, k)
        if s is None:
            continue
        reflect = np.zeros(poly.n, dtype=bool)
        shift = np.zeros(poly.n, dtype=bool)
        reflect[poly.dims] = g[:d] == 1
        shift[poly.dims] = g[d:] == 1
        found.append(Symmetry(reflect, shift, s))
    found.sort(key=lambda s: (len(s.support), s.support, s.describe()))
    return found


def _row_basis(rows: NDArray[np.int64]) -> NDArray[np.int64]:
    """A basis over GF(2) of the span of 0/1 ``rows`` (the same null space, at most as many
    rows as columns, so the candidate test stays small)."""
    width = rows.shape[1]
    basis: dict[int, int] = {}  # leading bit -> row as an integer
    for r in rows:
        v = int("".join(str(int(b)) for b in r), 2)
        while v:
            top = v.bit_length() - 1
            if top not in basis:
                basis[top] = v
                break
            v ^= basis[top]
    out = [[(v >> (width - 1 - j)) & 1 for j in range(width)] for v in basis.values()]
    return np.array(out, dtype=np.int64).reshape(len(out), width)


def _half_pi_multiple(m2: int) -> tuple[float, float]:
    """An enclosure of ``m2 * pi / 2``."""
    if m2 == 0:
        return 0.0, 0.0
    a, b = m2 * (_PI_LO / 2), m2 * (_PI_HI / 2)
    lo, hi = min(a, b), max(a, b)
    return float(iv.rdown(np.array(lo))), float(iv.rup(np.array(hi)))


def _full_period(a: float, b: float) -> bool:
    return bool(iv.rdown(np.array(b - a)) >= 2.0 * _PI_HI)


def _keeps(sym: Symmetry, j: int, a: float, b: float) -> bool:
    """Whether ``g`` maps the interval ``[a, b]`` of coordinate ``j`` into itself (mod 2 pi)."""
    if _full_period(a, b):
        return True
    return bool(sym.reflect[j] and not sym.shift[j] and a == -b)


def _fold_interval(sym: Symmetry, j: int, a: float, b: float) -> tuple[float, float] | None:
    """The narrowest part of ``[a, b]`` holding a point or its image under ``g`` (on
    coordinate ``j``) for every point of ``[a, b]``, or None."""
    if sym.shift[j] and not sym.reflect[j]:
        # q in (top, b] has q - pi in (top - pi, b - pi], inside [a, top]
        top = float(iv.rup(np.array(max(a + _PI_HI, b - _PI_LO))))
        return (a, top) if top < b else None
    # a reflection about c = m pi (pure) or (m + 1/2) pi (with the shift), up to 2 pi
    base = 1 if sym.shift[j] else 0
    best: tuple[float, float] | None = None
    lo_m = int(np.floor(a / (_PI_LO / 2))) - 1
    hi_m = int(np.ceil(b / (_PI_LO / 2))) + 1
    for m2 in range(lo_m, hi_m + 1):
        if (m2 - base) % 2:
            continue
        cl, ch = _half_pi_multiple(m2)
        if not (a < cl and ch < b):
            continue
        # [a, c] reflects into [2c - a, ...]: inside [c, b] when 2c - a <= b (exact at c = 0)
        right = -a if m2 == 0 else float(iv.rup(np.array(2.0 * ch - a)))
        left = -b if m2 == 0 else float(iv.rdown(np.array(2.0 * cl - b)))
        options = [(cl, b)] if right <= b else []
        if left >= a:  # [c, b] reflects into [a, c]
            options.append((a, ch))
        for opt in options:
            if best is None or opt[1] - opt[0] < best[1] - best[0]:
                best = opt
    return best


def fold_box(lo: Arr, hi: Arr, syms: list[Symmetry], slack: float = 0.0) -> Fold:
    """Fold the box ``[lo, hi]`` by ``syms`` (greedily, in their order, until no fold
    leaves at most :data:`KEEP` of a coordinate's width).

    A step folds coordinate ``k`` by ``g`` only when every other coordinate ``g`` moves
    keeps its interval under ``g`` (so the image of a point stays in the box), which also
    rules out coordinates folded before unless ``g`` keeps their new interval.
    """
    lo = np.array(lo, dtype=np.float64)
    hi = np.array(hi, dtype=np.float64)
    steps: list[FoldStep] = []
    changed = True
    while changed:
        changed = False
        for sym in syms:
            sup = sym.support
            for k in sup:
                if not all(_keeps(sym, j, lo[j], hi[j]) for j in sup if j != k):
                    continue
                cut = _fold_interval(sym, k, float(lo[k]), float(hi[k]))
                if cut is None or cut[1] - cut[0] > KEEP * (hi[k] - lo[k]):
                    continue
                lo[k], hi[k] = cut
                steps.append(FoldStep(sym, k, cut[0], cut[1]))
                changed = True
    return Fold(lo, hi, tuple(steps), slack if steps else 0.0)


def fold_slack(poly: TrigPoly, m: int, k: int) -> float:
    """``2 sum_i ||Eps_i||_F`` (rounded up) for the residuals of ``m`` stacked ``k x k``
    upper triangles: what a symmetry of ``P`` may miss on ``f = P + E``."""
    iu = np.triu_indices(k)
    eps = np.asarray(poly.eps, dtype=np.float64).reshape(m, iu[0].size)
    weight = np.where(iu[0] == iu[1], 1.0, 2.0)
    frob = np.sqrt(np.sum(weight[None, :] * eps**2, axis=1))
    return float(iv.rup(np.array(2.0 * float(np.sum(frob)) * (1.0 + 1e-12))))
