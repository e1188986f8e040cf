"""Dynamics that contradict a declaration: searched for, and reported only with an exact witness.

A derivation may declare ``Kdot`` symmetric and then give it by a rule whose value is not
symmetric; every step that uses the declaration is then built on an impossible object. The
search below looks for such a conflict at exact rational instances (built by
:class:`vimcert.proof.search.Sampler`), so the kernel can report ``inconsistent`` with the
instance that shows it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from vimcert.proof.kernel.evaluate import declaration_holds
from vimcert.proof.results import Witness
from vimcert.proof.scope import Scope
from vimcert.proof.search import Sampler, shown_value

__all__ = ["Conflict", "find_conflicts"]


@dataclass(frozen=True)
class Conflict:
    """The dynamics give an object a value that breaks its declaration, at an exact witness."""

    var: sp.MatrixSymbol
    subjects: frozenset[sp.MatrixSymbol]
    witness: Witness
    instance: dict[sp.Basic, Any]
    dim: int


def _declaration_text(info: Any) -> str:
    name = info.symbol.name
    if info.kind == "vector":
        return f"{name} != 0"
    if info.definite:
        return f"{name} {'>' if info.definite == 'pd' else '>='} 0 (symmetric)"
    return f"{name} = {name}^T"


def find_conflicts(scope: Scope, seed: str, samples: int = 20) -> list[Conflict]:
    """Dynamics equations whose solved value contradicts its variable's declaration.

    A conflict is reported only with an exact witness: an instance that satisfies every
    other declaration, assumption and dynamics equation, at which the solved value breaks
    the declaration (a declared-symmetric ``Kdot`` that comes out non-symmetric).
    """
    der = scope.derivation
    out: list[Conflict] = []
    for s in scope.solved:
        info = der.objects[s.var]
        declared = info.nonzero or info.symmetric or info.definite
        if not declared:
            continue
        if (
            info.symmetric
            and not info.definite
            and scope.matrix_equal(s.value, sp.Transpose(s.value).doit())
        ):
            continue  # symmetric for every value: no conflict possible
        sampler = Sampler(scope, seed + "/consistency/" + s.var.name)
        found = None
        for dim in (1, 2, 3):
            for _ in range(samples):
                inst = sampler.instance(dim, tries=5, check=False)
                if inst is None or not sampler.satisfies(inst, dim, skip=s.var):
                    continue
                if not declaration_holds(info, inst[s.var]):
                    found = (dim, inst)
                    break
            if found:
                break
        if found is None:
            continue
        dim, inst = found
        syms = {s.var} | s.value.free_symbols
        shown = {
            str(k): shown_value(inst[k], k in der.objects and der.objects[k].kind == "vector")
            for k in sorted(syms, key=str)
            if k in inst and k not in der.norms
        }
        witness = Witness(dim, shown, _declaration_text(info), s.text)
        out.append(Conflict(s.var, s.subjects, witness, inst, dim))
    return out
