"""Frozen result objects of an audit, each with a JSON-safe ``to_dict()``."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import sympy as sp

from vimcert.proof.kernel.verdict import Counterexample, Verdict, Witness

__all__ = ["AuditResult", "Counterexample", "StepResult", "TheoremResult", "Witness"]


def _jsonable(x: Any) -> Any:
    """A record with its SymPy objects printed (``str``) and containers made JSON-safe."""
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if x is None or isinstance(x, bool | int | float | str):
        return x
    return sp.srepr(x) if isinstance(x, sp.Basic) else str(x)


@dataclass(frozen=True)
class StepResult:
    """The kernel's verdict on one step ``reference RELATION expression``.

    Attributes
    ----------
    id, theorem
        The step and its theorem.
    relation
        ``=``, ``<=`` or ``<``.
    ref
        The id of the step it relates to.
    verdict
        ``verified``, ``refuted``, ``inconsistent`` (the dynamics the step needs contradict
        a declaration; see ``witness``) or ``inconclusive``.
    chain
        ``intact``, or ``broken`` when this step or a premise is not verified.
    evidence
        One line: how the verdict was reached.
    record
        The replayable evidence of a verified step (dimension and why, substitutions,
        changes of variables, the reduced form; for a certificate each term's ``c``, ``w``,
        ``M``, sign argument and PSD reason).
    note
        The derivation author's note (typos, readings).
    counterexample
        For a refuted step.
    witness
        For an inconsistent step.
    lhs_sympy, rhs_sympy
        The two sides as SymPy matrix expressions (for typesetting); ``lhs_latex`` and
        ``rhs_latex`` give LaTeX with the derivation's display names (``lhs_label`` when
        the reference is a start with a label such as ``\\dot{V}``).
    derivation_sha256, statement_sha256
        What the evidence is bound to: the SHA-256 of the derivation's document and of this
        step's statement (:func:`vimcert.proof.document.statement`); ``to_dict`` puts both
        into the record, where ``vimcert replay`` checks them.
    """

    id: str
    theorem: str
    relation: str
    ref: str
    verdict: Verdict
    chain: Verdict
    evidence: str
    note: str = ""
    counterexample: Counterexample | None = None
    witness: Witness | None = None
    record: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)
    lhs_sympy: sp.Basic | None = field(default=None, compare=False, repr=False)
    rhs_sympy: sp.Basic | None = field(default=None, compare=False, repr=False)
    lhs_label: str = ""
    tex_names: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)
    seconds: float = 0.0
    derivation_sha256: str = ""
    statement_sha256: str = ""

    def _latex(self, expr: sp.Basic | None) -> str:
        if expr is None:
            return ""
        names = {
            s: self.tex_names[s.name]
            for s in expr.free_symbols
            if getattr(s, "name", "") in self.tex_names
        }
        return sp.latex(expr, symbol_names=names)

    @property
    def lhs_latex(self) -> str:
        """LaTeX of the reference side, with the derivation's display names."""
        return self.lhs_label or self._latex(self.lhs_sympy)

    @property
    def rhs_latex(self) -> str:
        """LaTeX of this step's expression."""
        return self._latex(self.rhs_sympy)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (without the SymPy objects)."""
        return {
            "id": self.id,
            "theorem": self.theorem,
            "relation": self.relation,
            "ref": self.ref,
            "verdict": self.verdict,
            "chain": self.chain,
            "evidence": self.evidence,
            "note": self.note,
            "counterexample": self.counterexample.to_dict() if self.counterexample else None,
            "witness": self.witness.to_dict() if self.witness else None,
            "record": {
                **_jsonable(self.record),
                "derivation_sha256": self.derivation_sha256,
                "statement_sha256": self.statement_sha256,
            },
            "lhs": _jsonable(self.lhs_sympy),
            "rhs": _jsonable(self.rhs_sympy),
            "lhs_latex": self.lhs_latex,
            "rhs_latex": self.rhs_latex,
            "seconds": round(self.seconds, 4),
        }


@dataclass(frozen=True)
class TheoremResult:
    """A theorem is proven only when every step of its chain is verified.

    ``consistency`` says whether an exact instance showed its assumptions consistent (a
    theorem under contradictory assumptions would be proven vacuously).
    """

    id: str
    title: str
    verdict: Verdict
    first_broken_step: str | None
    steps: tuple[str, ...]
    conclusion: str = ""
    consistency: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return {
            "id": self.id,
            "title": self.title,
            "verdict": self.verdict,
            "first_broken_step": self.first_broken_step,
            "steps": list(self.steps),
            "conclusion": self.conclusion,
            "consistency": self.consistency,
        }


@dataclass(frozen=True)
class AuditResult:
    """Every step verdict and theorem verdict of one derivation."""

    derivation: str
    title: str
    source: str
    steps: tuple[StepResult, ...]
    theorems: tuple[TheoremResult, ...]
    seconds: float = 0.0
    declarations: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)
    derivation_sha256: str = ""

    @property
    def ok(self) -> bool:
        """Whether every audited step is verified with its chain intact and every theorem
        audited is proven (not one without steps, nor from assumptions not shown
        consistent)."""
        steps = all(s.verdict == "verified" and s.chain == "intact" for s in self.steps)
        return steps and all(t.verdict == "proven" for t in self.theorems)

    def step(self, id: str) -> StepResult:
        """The result of step ``id`` (KeyError when absent)."""
        for s in self.steps:
            if s.id == id:
                return s
        raise KeyError(id)

    def only(self, step_id: str) -> AuditResult:
        """The same audit restricted to one step (no theorem verdicts)."""
        return replace(self, steps=tuple(s for s in self.steps if s.id == step_id), theorems=())

    def theorem(self, id: str) -> TheoremResult:
        """The result of theorem ``id`` (KeyError when absent)."""
        for t in self.theorems:
            if t.id == id:
                return t
        raise KeyError(id)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (the ``vimcert derive --json`` document)."""
        return {
            "derivation": self.derivation,
            "title": self.title,
            "source": self.source,
            "ok": self.ok,
            "steps": [s.to_dict() for s in self.steps],
            "theorems": [t.to_dict() for t in self.theorems],
            "declarations": _jsonable(self.declarations),
            "derivation_sha256": self.derivation_sha256,
            "seconds": round(self.seconds, 3),
        }
