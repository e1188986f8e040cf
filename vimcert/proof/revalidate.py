"""Re-check a whole derivation just before the audit, as the declarations would.

Declarations are checked when they are made, but their objects are ordinary mutable Python
(a derivation could set ``step.relation = ">="`` or append a float to an expression after
declaring it). The audit therefore re-checks, right before deciding: every relation is one
of :data:`~vimcert.proof.declarations.RELATIONS`, step ids are unique, every ``ref`` and
``uses`` names an *earlier* step (so no citation cycle), and every expression, assumption,
dynamics equation and certificate part passes the same symbol and well-formedness checks,
and every object, scalar and norm is still as its declaring method made it (a matrix
re-declared ``definite="indefinite"`` would count as PSD in a certificate).

Examples
--------
>>> from vimcert.proof import Derivation
>>> P = Derivation("demo"); x = P.vector("x"); T = P.theorem("t")
>>> T.start("a", x.T * x); T.step("b", "=", x.T * x)
>>> revalidate(P)
>>> T.steps[1].relation = ">="
>>> revalidate(P)
Traceback (most recent call last):
...
vimcert.errors.DerivationError: derivation demo: step b: unknown relation '>='
"""

from __future__ import annotations

from fractions import Fraction

import sympy as sp

from vimcert.errors import DerivationError
from vimcert.proof.declarations import RELATIONS, Derivation, Step, Theorem
from vimcert.proof.facts import Definite, Square, SumOfSquares
from vimcert.proof.kernel.declared import MatrixInfo, ScalarRange
from vimcert.proof.kernel.symbols import n

__all__ = ["revalidate"]


def revalidate(derivation: Derivation) -> None:
    """Raise :class:`DerivationError` on anything the declarations would have refused."""
    name = derivation.name
    _declarations(derivation)
    ids = [s.id for t in derivation.theorems for s in t.steps]
    if len(set(ids)) != len(ids):
        raise DerivationError(name, "duplicate step ids")
    premises: dict[str, list[str]] = {}
    for t in derivation.theorems:
        for a in t.assumptions:
            if not isinstance(a, Definite):
                raise DerivationError(name, f"theorem {t.id}: assumption {a!r} is not pd/psd")
            derivation.check_symbols(a.expr, f"theorem {t.id}: assumption")
        for lhs, rhs in t.dynamics_eqs:
            derivation.check_symbols(lhs, f"theorem {t.id}: dynamics")
            derivation.check_symbols(rhs, f"theorem {t.id}: dynamics")
        for i, s in enumerate(t.steps):
            where = f"step {s.id}"
            t._scalar(s.id, s.expr)
            derivation.check_symbols(s.expr, where)
            if s.relation is None:
                continue
            if s.relation not in RELATIONS:
                raise DerivationError(name, f"{where}: unknown relation {s.relation!r}")
            if i == 0 and s.ref is None:
                raise DerivationError(name, f"{where}: the chain has no start")
            premises[s.id] = [s.ref or t.steps[i - 1].id, *s.uses]
            for r in premises[s.id]:
                if r not in ids:
                    raise DerivationError(name, f"{where} refers to unknown step {r!r}")
            if s.hint is not None and not isinstance(s.hint, SumOfSquares):
                raise DerivationError(name, f"{where}: hint must be a certificate(...)")
            for term in s.hint.terms if s.hint is not None else ():
                for part in (term.coeff, term.w, term.M, *(x for p in term.psd_by for x in p)):
                    if part is not None:
                        derivation.check_symbols(part, f"{where}: certificate term")
    _acyclic(name, premises)


#: The attributes each declaration class has; anything else could shadow a method.
_FIELDS: dict[type, set[str]] = {
    Derivation: {"name", "title", "objects", "scalars", "norms", "tex", "theorems", "report_spec"},
    Theorem: {
        "derivation",
        "id",
        "title",
        "constant",
        "assumptions",
        "dynamics_eqs",
        "ranges",
        "steps",
        "conclusion",
    },
    Step: {"id", "relation", "expr", "ref", "uses", "hint", "note", "label"},
    MatrixInfo: {
        "symbol",
        "kind",
        "symmetric",
        "definite",
        "derivative",
        "constant",
        "nonzero",
        "tex",
    },
    ScalarRange: {"lo", "hi", "lo_closed", "hi_closed"},
    Definite: {"expr", "strict", "label"},
    SumOfSquares: {"terms", "note"},
    Square: {"coeff", "w", "M", "psd_by"},
}


def _plain(obj: object, cls: type, name: str) -> None:
    """``obj`` is exactly a ``cls`` with its own fields (no subclass, no shadowed method)."""
    if type(obj) is not cls or set(vars(obj)) != _FIELDS[cls]:
        raise DerivationError(
            name,
            f"a {type(obj).__name__} that is not a plain {cls.__name__} (subclassed or patched)",
        )


def _declarations(derivation: Derivation) -> None:
    """Objects, scalars and norms as the declaring methods make them."""
    name = derivation.name
    _plain(derivation, Derivation, name)
    for t in derivation.theorems:
        _plain(t, Theorem, name)
        if t.derivation is not derivation:
            raise DerivationError(name, f"theorem {t.id} belongs to another derivation")
        for a in t.assumptions:
            _plain(a, Definite, name)
        for r in t.ranges.values():
            _plain(r, ScalarRange, name)
        for st in t.steps:
            _plain(st, Step, name)
            if st.hint is not None:
                _plain(st.hint, SumOfSquares, name)
                for term in st.hint.terms:
                    _plain(term, Square, name)
    for info in derivation.objects.values():
        _plain(info, MatrixInfo, name)
    for rng in derivation.scalars.values():
        _plain(rng, ScalarRange, name)
    for sym, info in derivation.objects.items():
        shape = (n, 1) if info.kind == "vector" else (n, n)
        ok = (
            info.kind in ("vector", "matrix")
            and info.symbol == sym
            and sym == sp.MatrixSymbol(sym.name, *shape)
            and info.definite in (None, "pd", "psd")
            and (info.definite is None or info.symmetric)
            and (info.derivative is None or info.derivative in derivation.objects)
            and (info.derivative is None or info.derivative.shape == shape)
        )
        if not ok:
            raise DerivationError(name, f"the declaration of {sym} was changed ({info})")
    for s, rng in derivation.scalars.items():
        bounds_ok = all(b is None or isinstance(b, Fraction) for b in (rng.lo, rng.hi))
        if s != sp.Symbol(s.name, real=True) or not bounds_ok or rng.is_empty():
            raise DerivationError(name, f"the declaration of scalar {s} was changed")
    for nu, v in derivation.norms.items():
        vec = derivation.objects.get(v)
        if (
            vec is None
            or vec.kind != "vector"
            or not vec.nonzero
            or nu != sp.Symbol(f"|{v.name}|^2", positive=True)
        ):
            raise DerivationError(name, f"the norm {nu} was changed")
    for t in derivation.theorems:
        for s, rng in t.ranges.items():
            if s not in derivation.scalars or rng.is_empty():
                raise DerivationError(name, f"theorem {t.id}: the range of {s} was changed")


def _acyclic(name: str, premises: dict[str, list[str]]) -> None:
    """A step may not depend on itself through its premises."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    for root in premises:
        if state.get(root) == 2:
            continue
        state[root] = 1
        stack = [(root, iter(premises.get(root, [])))]
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                state[node] = 2
                stack.pop()
            elif state.get(nxt) == 1:
                raise DerivationError(name, f"step {nxt} depends on itself (a citation cycle)")
            elif state.get(nxt) != 2:
                state[nxt] = 1
                stack.append((nxt, iter(premises.get(nxt, []))))
