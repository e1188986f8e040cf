"""Re-check a whole derivation just before the audit, as the declarations would.

Declarations are checked when they are made, but their objects are ordinary mutable Python
(a derivation could set ``step.relation = ">="`` or append a float to an expression after
declaring it). The audit therefore re-checks, right before deciding: every relation is one
of :data:`~vimcert.proof.declarations.RELATIONS`, step ids are unique, every ``ref`` and
``uses`` names an *earlier* step (so no citation cycle), and every expression, assumption,
dynamics equation and certificate part passes the same symbol and well-formedness checks.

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

from vimcert.errors import DerivationError
from vimcert.proof.declarations import RELATIONS, Derivation
from vimcert.proof.facts import Definite, SumOfSquares

__all__ = ["revalidate"]


def revalidate(derivation: Derivation) -> None:
    """Raise :class:`DerivationError` on anything the declarations would have refused."""
    name = derivation.name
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
