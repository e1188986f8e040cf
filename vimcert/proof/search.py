"""Counterexample search: exact rational instances that satisfy a theorem's assumptions.

Every instance is built from small rationals (so no rationalisation error can creep in),
completed with the dynamics solved exactly, checked against every assumption exactly
(PD: positive leading pivots; PSD: nonnegative principal minors) and evaluated in exact
``Fraction`` arithmetic. The search is random at n = 1, 2, 3, then a local descent on the
most promising instances. Only an exactly re-evaluated violation is reported.
"""

from __future__ import annotations

import random
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.proof.kernel.declared import ScalarRange
from vimcert.proof.kernel.evaluate import (
    Mat,
    evaluate,
    fraction_inverse,
    is_pd,
    is_psd,
    satisfies,
    scalar_value,
)
from vimcert.proof.kernel.symbols import n
from vimcert.proof.results import Counterexample
from vimcert.proof.scope import Scope

__all__ = ["Sampler", "SearchOutcome", "find_counterexample", "shown_value"]

_GRID = [Fraction(k, 2) for k in range(-4, 5)]


def _sym(m: Mat) -> Mat:
    return [[(m[i][j] + m[j][i]) / 2 for j in range(len(m))] for i in range(len(m))]


def _scalar_choices(rng: ScalarRange) -> list[Fraction]:
    lo, hi = rng.lo, rng.hi
    if lo is not None and hi is not None:
        steps = [
            Fraction(k, 8) for k in range(0 if rng.lo_closed else 1, 9 if rng.hi_closed else 8)
        ]
        return [lo + (hi - lo) * s for s in steps]
    offsets = [
        Fraction(1, 16),
        Fraction(1, 4),
        Fraction(1, 2),
        Fraction(1),
        Fraction(2),
        Fraction(3),
    ]
    if lo is not None:
        return ([lo] if rng.lo_closed else []) + [lo + o for o in offsets]
    if hi is not None:
        return ([hi] if rng.hi_closed else []) + [hi - o for o in offsets]
    return list(_GRID)


class Sampler:
    """Random exact instances of a theorem's objects that satisfy its assumptions."""

    def __init__(self, scope: Scope, seed: str) -> None:
        self.scope = scope
        self.rng = random.Random(zlib.crc32(seed.encode()))
        self.eliminated = {s.var for s in scope.solved}

    def _matrix(self, info: Any, dim: int, scale: Fraction) -> Mat:
        r = self.rng
        if info.kind == "vector":
            while True:
                v = [[r.choice(_GRID) * scale] for _ in range(dim)]
                if not info.nonzero or any(x[0] != 0 for x in v):
                    return v
        if info.definite:
            b = [[Fraction(r.choice([-2, -1, 0, 1, 2]), 2) for _ in range(dim)] for _ in range(dim)]
            shift = Fraction(r.choice([1, 2, 4]), 4) if info.definite == "pd" else Fraction(0)
            return [
                [
                    sum((b[i][k] * b[j][k] for k in range(dim)), Fraction(0))
                    + (shift if i == j else 0)
                    for j in range(dim)
                ]
                for i in range(dim)
            ]
        m = [[r.choice(_GRID) * scale for _ in range(dim)] for _ in range(dim)]
        return _sym(m) if info.symmetric else m

    def complete(
        self,
        values: dict[sp.Basic, Any],
        dim: int,
        check: bool = True,
        skip: sp.MatrixSymbol | None = None,
    ) -> bool:
        """Fill in the norms and the dynamics' solved variables; check every declaration.

        ``skip`` names one object whose declaration is not required (the consistency
        check of the dynamics looks for a value that breaks it).
        """
        der = self.scope.derivation

        def norms() -> bool:
            for nu, v in der.norms.items():
                if v in values:
                    values[nu] = sum((x[0] * x[0] for x in values[v]), Fraction(0))
                    if values[nu] == 0:
                        return False
            return True

        if not norms():
            return False
        try:
            for s in self.scope.solved:
                values[s.var] = self.value(s.value, values, dim)
        except ZeroDivisionError:
            return False
        if not norms():
            return False
        if not check:
            return True
        return self.satisfies(values, dim, skip)

    def satisfies(
        self, values: dict[sp.Basic, Any], dim: int, skip: sp.MatrixSymbol | None = None
    ) -> bool:
        """Exact: every declaration of the theorem holds (see :func:`satisfies`)."""
        return satisfies(self.scope.theorem, values, dim, skip)

    def instance(self, dim: int, tries: int = 20, check: bool = True) -> dict[sp.Basic, Any] | None:
        """A random instance at dimension ``dim``, or None when none satisfied the assumptions."""
        der, th = self.scope.derivation, self.scope.theorem
        derivs = {i.derivative for i in der.objects.values() if i.derivative is not None}
        missed: list[dict[sp.Basic, Any]] = []
        for attempt in range(tries):
            scale = Fraction(1, 2 ** (attempt // 10))
            values: dict[sp.Basic, Any] = {
                s: self.rng.choice(_scalar_choices(th.range(s))) for s in der.scalars
            }
            for sym, info in der.objects.items():
                if sym not in self.eliminated:
                    # derivative matrices (Hdot, Kdot) start small so rate conditions can hold
                    small = sym in derivs and info.kind == "matrix"
                    values[sym] = self._matrix(info, dim, scale / (2 if small else 1))
            if self.complete(values, dim, check):
                return values
            missed.append(values)
        # only when every draw missed: the draws (and so every instance found) are the
        # same as by rejection alone whenever rejection succeeds
        for values in missed if check else ():
            if (repaired := self._shifted(values, dim)) is not None:
                return repaired
        return None

    def _shifted(self, values: dict[sp.Basic, Any], dim: int) -> dict[sp.Basic, Any] | None:
        """Move a draw inside the assumptions by construction: one matrix of a failing
        assumption shifted by ``t I`` (``t = +-1, 2, 4, 16, 64``), which satisfies a block
        (Schur complement) assumption ``[[A, B], [B^T, C]] > 0`` through its free diagonal
        block, and ``X - Y >= 0`` through either side. Rejection alone almost never met
        such assumptions (every batch of draws violated them, so no counterexample of a
        false Schur step was found). The result is checked like any draw."""
        der, th = self.scope.derivation, self.scope.theorem
        failing: list[sp.MatrixSymbol] = []
        for a in th.assumptions:
            try:
                m = self.value(a.expr, values, dim)
                holds = is_pd(m) if a.strict else is_psd(m)
            except (KeyError, ZeroDivisionError):
                holds = False
            if not holds:
                failing += [
                    s
                    for s in sorted(a.expr.free_symbols, key=str)
                    if isinstance(s, sp.MatrixSymbol)
                    and s in values
                    and s not in self.eliminated
                    and der.objects[s].kind == "matrix"
                    and s not in failing
                ]
        for sym in failing:
            for t in (1, 2, 4, 16, 64, -1, -2, -4, -16, -64):
                new = {
                    k: ([list(r) for r in v] if isinstance(v, list) else v)
                    for k, v in values.items()
                }
                new[sym] = [
                    [x + (Fraction(t) if i == j else 0) for j, x in enumerate(row)]
                    for i, row in enumerate(new[sym])
                ]
                if self.complete(new, dim, True):
                    return new
        return None

    def value(self, expr: MatrixExpr, values: dict[sp.Basic, Any], dim: int) -> Mat:
        """Exact value of a matrix expression at an instance."""

        def scalar(c: sp.Expr) -> Fraction:
            return Fraction(scalar_value(c, values, lambda r: Fraction(int(r.p), int(r.q))))

        return evaluate(expr, values, scalar, dim, Fraction(0), Fraction(1), fraction_inverse)

    def simplify(
        self,
        values: dict[sp.Basic, Any],
        dim: int,
        still_bad: Callable[[dict[sp.Basic, Any]], bool],
        keep: set[sp.Basic],
    ) -> dict[sp.Basic, Any]:
        """Replace entries by simpler numbers while the instance stays a counterexample."""
        der = self.scope.derivation
        simple = [Fraction(0), Fraction(1), Fraction(-1), Fraction(1, 2), Fraction(2)]
        cur = values
        slots: list[tuple[sp.Basic, int | None, int | None]] = []
        for s in sorted(keep, key=str):
            if s in self.eliminated or s in der.norms:
                continue
            if s in der.scalars:
                slots.append((s, None, None))
            elif s in der.objects and der.objects[s].kind == "vector":
                slots += [(s, i, 0) for i in range(dim)]
            elif s in der.objects and not der.objects[s].symmetric and not der.objects[s].definite:
                slots += [(s, i, j) for i in range(dim) for j in range(dim)]
            elif s in der.objects and dim == 1:
                slots.append((s, 0, 0))
        for key, i, j in slots:
            for val in simple:
                new = {
                    k: ([list(r) for r in x] if isinstance(x, list) else x) for k, x in cur.items()
                }
                if i is None:
                    if (
                        val not in _scalar_choices(self.scope.theorem.range(key))
                        and not self.scope.theorem.range(key).is_empty()
                    ):
                        rng = self.scope.theorem.range(key)
                        if (
                            rng.lo is not None
                            and (val < rng.lo or (val == rng.lo and not rng.lo_closed))
                        ) or (
                            rng.hi is not None
                            and (val > rng.hi or (val == rng.hi and not rng.hi_closed))
                        ):
                            continue
                    new[key] = val
                else:
                    assert j is not None
                    if new[key][i][j] == val:
                        break
                    new[key][i][j] = val
                try:
                    if self.complete(new, dim) and still_bad(new):
                        cur = new
                        break
                except ZeroDivisionError:
                    continue
        return cur

    def perturb(self, values: dict[sp.Basic, Any], dim: int) -> dict[sp.Basic, Any] | None:
        """A neighbour of ``values``: one vector entry or scalar moved by a small step."""
        der, th = self.scope.derivation, self.scope.theorem
        new = {k: ([list(r) for r in v] if isinstance(v, list) else v) for k, v in values.items()}
        keys = [
            s for s, i in der.objects.items() if i.kind == "vector" and s not in self.eliminated
        ]
        keys += list(der.scalars)
        if not keys:
            return None
        k = self.rng.choice(keys)
        step = self.rng.choice([Fraction(1), Fraction(1, 2), Fraction(-1, 2), Fraction(-1)])
        if isinstance(k, sp.MatrixSymbol):
            i = self.rng.randrange(dim)
            new[k][i][0] += step
        else:
            choices = _scalar_choices(th.range(k))
            new[k] = self.rng.choice(choices)
        return new if self.complete(new, dim) else None


@dataclass(frozen=True)
class SearchOutcome:
    """A counterexample or None, and what was tried."""

    counterexample: Counterexample | None
    tried: str
    instance: dict[sp.Basic, Any] | None = None
    dim: int = 0


def shown_value(v: Any, vector: bool) -> Any:
    if isinstance(v, list):
        if vector:
            return [str(r[0]) for r in v]
        return [[str(x) for x in r] for r in v]
    return str(v)


def find_counterexample(
    scope: Scope,
    lhs: MatrixExpr,
    rhs: MatrixExpr,
    violates: Callable[[Fraction], bool],
    seed: str,
    samples: int = 40,
    descent: int = 40,
    dims: tuple[int, ...] = (1, 2, 3),
) -> SearchOutcome:
    """Search instances where ``violates(rhs - lhs)`` holds, at n = 1, 2, 3.

    Long on purpose: the search loop (samples per dimension, giving up after three rejected
    batches, descent from the best), whose order fixes which random numbers are drawn
    (docs/falsification.md).

    Parameters
    ----------
    scope
        The theorem's scope (assumptions, dynamics).
    lhs, rhs
        The two sides of the claim.
    violates
        Whether a margin ``rhs - lhs`` contradicts the claim.
    seed
        Makes the search reproducible.
    samples, descent
        Random instances per dimension, and local-descent moves from the best one.
    dims
        The dimensions searched.
    """
    sampler = Sampler(scope, seed)
    syms = set(lhs.free_symbols | rhs.free_symbols)
    for a in scope.theorem.assumptions:
        syms |= a.expr.free_symbols
    # show every object of each dynamics equation that touches the shown ones (to a fixed
    # point), so that the printed values can be checked against those equations
    grown = True
    while grown:
        grown = False
        for lhs_d, rhs_d in scope.theorem.dynamics_eqs:
            eq_syms = lhs_d.free_symbols | rhs_d.free_symbols
            if syms & eq_syms and not eq_syms <= syms:
                syms |= eq_syms
                grown = True
        for s in scope.solved:
            if syms & ({s.var} | s.subjects) and not (s.value.free_symbols | {s.var}) <= syms:
                syms |= s.value.free_symbols | {s.var}
                grown = True
    syms.discard(n)
    for nu, v in scope.derivation.norms.items():
        if nu in syms:
            syms.add(v)

    def margin(values: dict[sp.Basic, Any], dim: int) -> Fraction:
        return sampler.value(rhs, values, dim)[0][0] - sampler.value(lhs, values, dim)[0][0]

    def record(values: dict[sp.Basic, Any], dim: int, tried: int) -> SearchOutcome | None:
        values = sampler.simplify(values, dim, lambda vals: violates(margin(vals, dim)), syms)
        # re-checked exactly before anything is printed: every declaration, and the violation
        try:
            valid = sampler.satisfies(values, dim) and violates(margin(values, dim))
        except (KeyError, ZeroDivisionError):
            valid = False
        if not valid:
            return None
        objs = scope.derivation.objects
        shown = {
            str(s): shown_value(values[s], s in objs and objs[s].kind == "vector")
            for s in sorted(syms, key=str)
            if s in values and s not in scope.derivation.norms
        }
        lhs_v, rhs_v = sampler.value(lhs, values, dim)[0][0], sampler.value(rhs, values, dim)[0][0]
        return SearchOutcome(
            Counterexample(dim, shown, str(lhs_v), str(rhs_v)), f"{tried} instances", values, dim
        )

    tried = 0
    rejected = 0
    for dim in dims:
        misses = 0
        best: tuple[Fraction, dict[sp.Basic, Any]] | None = None
        for _ in range(samples):
            inst = sampler.instance(dim)
            if inst is None:
                rejected += 1
                misses += 1
                if misses >= 3:
                    break  # the assumptions are hard to meet by chance at this n; move on
                continue
            misses = 0
            tried += 1
            try:
                m = margin(inst, dim)
            except ZeroDivisionError:
                continue
            if violates(m) and (out := record(inst, dim, tried)) is not None:
                return out
            if best is None or m < best[0]:
                best = (m, inst)
        if best is not None:
            cur_m, cur = best
            for _ in range(descent):
                cand = sampler.perturb(cur, dim)
                if cand is None:
                    continue
                tried += 1
                try:
                    m = margin(cand, dim)
                except ZeroDivisionError:
                    continue
                if violates(m) and (out := record(cand, dim, tried)) is not None:
                    return out
                if m < cur_m:
                    cur_m, cur = m, cand
    note = f"; {rejected} batches of 20 draws all violated the assumptions" if rejected else ""
    return SearchOutcome(
        None,
        f"no violation in {tried} exact instances at n = {', '.join(map(str, dims))} (random + local descent){note}",
    )
