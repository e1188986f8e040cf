"""The audit: every step of a derivation decided by the kernel, chains, theorems.

The decisions are the kernel's (:mod:`vimcert.proof.kernel.decide`); this module runs
them step by step, with the counterexample search (:mod:`vimcert.proof.search`) as the
source of candidates the kernel re-checks, and assembles the results.
"""

from __future__ import annotations

import time
from typing import Any

from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.errors import DerivationError, VimcertError
from vimcert.progress import ProgressFn, report_progress
from vimcert.proof.declarations import Derivation, Step, Theorem
from vimcert.proof.document import encode_derivation, sha256, statement
from vimcert.proof.facts import SumOfSquares
from vimcert.proof.kernel.decide import chain_status, decide_step, theorem_verdict, undecidable
from vimcert.proof.kernel.verdict import Counterexample, Decision, Verdict, Witness
from vimcert.proof.results import AuditResult, StepResult, TheoremResult
from vimcert.proof.revalidate import revalidate
from vimcert.proof.scope import Scope
from vimcert.proof.search import Sampler
from vimcert.proof.searcher import Searcher

__all__ = ["CONSISTENT", "assumptions_consistency", "audit_derivation", "decide"]

#: How :func:`assumptions_consistency` begins when an exact instance satisfies them all.
CONSISTENT = "assumptions consistent"


def decide(
    scope: Scope,
    lhs: MatrixExpr,
    relation: str,
    rhs: MatrixExpr,
    *,
    hint: SumOfSquares | None = None,
    seed: str = "",
) -> tuple[Verdict, str, Counterexample | Witness | None]:
    """Decide ``lhs RELATION rhs`` in a theorem's scope (the kernel, with the search).

    Returns
    -------
    tuple
        ``(verdict, evidence, counterexample, or for an inconsistent step the witness)``.

    Examples
    --------
    >>> from vimcert.proof import Derivation
    >>> P = Derivation("demo"); x = P.vector("x"); K = P.matrix("K", pd=True)
    >>> T = P.theorem("t")
    >>> decide(Scope(T), x.T * K * x, "<=", 2 * x.T * K * x)[0]
    'inconclusive'
    """
    d = _decision(scope, lhs, relation, rhs, hint, seed)
    return d.verdict, d.evidence, d.counterexample or d.witness


def _decision(
    scope: Scope,
    lhs: MatrixExpr,
    relation: str,
    rhs: MatrixExpr,
    hint: SumOfSquares | None,
    seed: str,
) -> Decision:
    search = getattr(scope, "_searcher", None)
    if search is None:
        search = Searcher(scope)
        scope._searcher = search  # type: ignore[attr-defined]
    return decide_step(scope, lhs, relation, rhs, search, hint=hint, seed=seed)


def assumptions_consistency(scope: Scope, seed: str) -> str:
    """Whether one exact instance satisfies every declaration, assumption and dynamics
    equation of the theorem (so its assumptions are consistent), as a sentence."""
    sampler = Sampler(scope, seed + "/consistency")
    for dim in (1, 2, 3):
        for _ in range(3):
            if sampler.instance(dim, tries=10) is not None:
                return (
                    f"assumptions consistent: an exact instance at n = {dim} satisfies every "
                    "declaration, assumption and dynamics equation"
                )
    return "assumptions not shown consistent: no exact instance satisfying them all was found"


def _premises(theorem: Theorem, step: Step) -> list[str]:
    return [theorem.reference(step).id, *step.uses]


def audit_derivation(
    derivation: Derivation,
    source: str = "",
    only: str | None = None,
    progress: ProgressFn | None = None,
    *,
    document: dict[str, Any] | None = None,
) -> AuditResult:
    """Decide every step of ``derivation`` (or ``only`` one step and its premises).

    Long on purpose: the audit's one pass over theorems and steps (scope, consistency, each
    step's decision, chains, theorem verdicts), as docs/verdicts.md describes it, read in
    one piece by a reviewer of the trusted base.

    Examples
    --------
    >>> from vimcert.proof import Derivation
    >>> P = Derivation("demo"); x = P.vector("x"); K = P.matrix("K", pd=True)
    >>> T = P.theorem("t"); T.start("a", 2 * x.T * K * x); T.step("b", "=", x.T * (K + K) * x)
    >>> audit_derivation(P).ok
    True
    """
    t0 = time.perf_counter()
    revalidate(derivation)  # declarations are mutable Python: check them again, now
    if document is None:
        document = encode_derivation(derivation)
    doc_hash = sha256(document)
    pairs = [(t, s) for t in derivation.theorems for s in t.steps]
    wanted: set[str] | None = None
    if only is not None:
        by_id = {s.id: (t, s) for t, s in pairs}
        if only not in by_id or by_id[only][1].relation is None:
            raise DerivationError(
                derivation.name,
                f"no step {only!r}; steps are: {', '.join(s.id for _, s in pairs if s.relation)}",
            )
        wanted, todo = set(), [only]
        while todo:
            sid = todo.pop()
            if sid in wanted:
                continue
            wanted.add(sid)
            t, s = by_id[sid]
            if s.relation:
                todo.extend(_premises(t, s))
    total = sum(1 for _, s in pairs if s.relation and (wanted is None or s.id in wanted))
    decided: dict[str, tuple[Theorem, Step, Step, Decision, float]] = {}
    consistency: dict[str, str] = {}
    owner = {s.id: t for t, s in pairs}
    done = 0
    for theorem in derivation.theorems:
        steps_here = [s for s in theorem.steps if s.relation and (wanted is None or s.id in wanted)]
        if not steps_here and wanted is not None:
            continue
        try:
            scope = Scope(theorem)
        except VimcertError:
            raise
        except Exception as exc:  # a user's construct the kernel does not handle
            raise DerivationError(
                derivation.name,
                f"theorem {theorem.id} cannot be set up: {type(exc).__name__}: {exc}",
            ) from exc
        if wanted is None:
            consistency[theorem.id] = assumptions_consistency(
                scope, f"{derivation.name}/{theorem.id}"
            )
        for step in steps_here:
            report_progress(progress, done, total, f"{theorem.id}: {step.id}")
            ref = theorem.reference(step)
            ts = time.perf_counter()
            try:
                d = _decision(
                    scope,
                    ref.expr,
                    step.relation or "=",
                    step.expr,
                    step.hint,
                    f"{derivation.name}/{step.id}",
                )
            except DerivationError as exc:
                raise DerivationError(exc.source, f"step {step.id}: {exc.reason}") from exc
            except VimcertError:
                raise
            except Exception as exc:  # never a verdict: an unexpected construct is undecided
                d = undecidable(f"{type(exc).__name__}: {exc}")
            decided[step.id] = (theorem, step, ref, d, time.perf_counter() - ts)
            done += 1

    # Chain status after every verdict is known, so the order in which theorems are
    # declared does not matter.
    verdicts = {sid: x[3].verdict for sid, x in decided.items()}
    memo: dict[tuple[str, str], bool] = {}

    def premises(sid: str) -> list[str]:
        theorem, step = decided[sid][0], decided[sid][1]
        return _premises(theorem, step)

    results: list[StepResult] = []
    for theorem, step in pairs:
        if step.id not in decided:
            continue
        _, _, ref, d, seconds = decided[step.id]
        results.append(
            StepResult(
                id=step.id,
                theorem=theorem.id,
                relation=step.relation or "=",
                ref=ref.id,
                verdict=d.verdict,
                chain=chain_status(step.id, theorem, verdicts, premises, owner, memo),
                evidence=" ".join(d.evidence.split()),
                note=step.note,
                counterexample=d.counterexample,
                witness=d.witness,
                record=d.record,
                lhs_sympy=ref.expr,
                rhs_sympy=step.expr,
                lhs_label=ref.label,
                tex_names=derivation.tex,
                seconds=seconds,
                derivation_sha256=doc_hash,
                statement_sha256=sha256(statement(document, step.id)),
            )
        )
    theorems: list[TheoremResult] = []
    if wanted is None:
        for theorem in derivation.theorems:
            ids = [s.id for s in theorem.steps if s.relation]
            mine = [r for r in results if r.theorem == theorem.id]
            first = next((r.id for r in mine if r.chain == "broken"), None)
            theorems.append(
                TheoremResult(
                    theorem.id,
                    theorem.title,
                    theorem_verdict(
                        [r.chain for r in mine],
                        consistency.get(theorem.id, "").startswith(CONSISTENT),
                    ),
                    first,
                    tuple(ids),
                    theorem.conclusion,
                    consistency.get(theorem.id, ""),
                )
            )
    report_progress(progress, total, total, "audit done")
    return AuditResult(
        derivation.name,
        derivation.title,
        source,
        tuple(results),
        tuple(theorems),
        time.perf_counter() - t0,
        declarations(derivation),
        doc_hash,
    )


def declarations(derivation: Derivation) -> dict[str, Any]:
    """What the derivation declares, as data a replaying checker needs (``--json``)."""

    def rng(r: Any) -> dict[str, Any]:
        return {
            "lo": None if r.lo is None else str(r.lo),
            "hi": None if r.hi is None else str(r.hi),
            "lo_closed": r.lo_closed,
            "hi_closed": r.hi_closed,
        }

    return {
        "n": "n",
        "objects": {
            s.name: {
                "kind": i.kind,
                "rows": str(s.shape[0]),
                "cols": str(s.shape[1]),
                "symmetric": i.symmetric,
                "definite": i.definite,
                "nonzero": i.nonzero,
            }
            for s, i in derivation.objects.items()
        },
        "scalars": {s.name: rng(r) for s, r in derivation.scalars.items()},
        "norms": {s.name: v.name for s, v in derivation.norms.items()},
        "theorems": {
            t.id: {
                "assumptions": [[a.expr, a.strict] for a in t.assumptions],
                "ranges": {s.name: rng(t.range(s)) for s in derivation.scalars},
                "dynamics": [[lhs, rhs] for lhs, rhs in t.dynamics_eqs],
            }
            for t in derivation.theorems
        },
    }
