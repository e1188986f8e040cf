"""How the report shows one kernel step, a theorem's head and its premises, and their facts.

Shared by the steps section and the corrected-certificate section: each step as the kernel
checked it (its equation, verdict and evidence), a theorem's verdict with the errors of its
own, and a theorem's premises as its author declared them.
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from vimcert.report.evidence import evidence_parts, value_tex
from vimcert.report.model import (
    Block,
    Code,
    Display,
    Equation,
    Inline,
    Link,
    Paragraph,
    Strong,
    Table,
    Tex,
    Verdict,
    paragraph,
)
from vimcert.report.tex import equation_rows, sympy_tex

__all__ = [
    "own_errors",
    "premise_block",
    "premise_list",
    "step_blocks",
    "step_facts",
    "theorem_head",
]


def _names(step: Any) -> dict[str, str]:
    return dict(getattr(step, "tex_names", {}) or {})


def premise_block(step: Any) -> Block:
    """The premise a step relates to (a chain's start: ``eq20a``, ``case1-vdot``...)."""
    names = _names(step)
    rows = list(equation_rows(None, "", step.lhs_sympy, names))
    if step.lhs_label:
        rows[0] = (step.lhs_label, "=", rows[0][2])
    return Display(step.ref, tuple(rows), f"({step.ref})", kind="kernel")


def step_blocks(step: Any, known: set[str] | None = None) -> list[Block]:
    """The blocks that show one :class:`~vimcert.proof.StepResult`.

    Long on purpose: one branch per kind of evidence a step carries (identity, certificate,
    counterexample, witness), in the order the report prints them.

    Parameters
    ----------
    step
        The kernel's result.
    known
        Ids already shown; a premise (a chain's start) not among them is shown first,
        and added.
    """
    names = _names(step)
    blocks: list[Block] = []
    if known is not None and step.ref not in known and step.lhs_sympy is not None:
        blocks.append(paragraph("Premise ", Code(step.ref), " (the chain's start):"))
        blocks.append(premise_block(step))
        known.add(step.ref)
    head: list[Inline] = [
        Strong(step.id),
        f": relation {step.relation} to ",
        Link(step.ref, step.ref),
        ". Verdict ",
        Verdict(step.verdict),
        ", chain ",
        Verdict(step.chain),
        ".",
    ]
    blocks.append(Paragraph(tuple(head)))
    if step.lhs_sympy is not None and step.rhs_sympy is not None:
        if step.relation == "=" and sympy_tex(step.lhs_sympy, names) == sympy_tex(
            step.rhs_sympy, names
        ):
            # SymPy's normal form undoes the author's regrouping: show the line once
            blocks.append(
                paragraph(
                    "Both sides print alike in SymPy's normal form (the step regroups ",
                    Link(step.ref, step.ref),
                    " as the author wrote it; the kernel checks the regrouping exactly):",
                )
            )
            blocks.append(
                Display(
                    step.id,
                    equation_rows(None, "", step.rhs_sympy, names),
                    f"({step.id})",
                    kind="kernel",
                )
            )
        else:
            blocks.append(
                Equation(
                    step.id, step.lhs_sympy, step.relation, step.rhs_sympy, tuple(names.items())
                )
            )
    blocks.append(Paragraph(("Evidence: ", *evidence_parts(step.evidence, names))))
    if step.note:
        blocks.append(paragraph("Note: ", step.note))
    wit = getattr(step, "witness", None)
    if wit is not None:
        rows_w: list[tuple[Inline, Inline]] = [(Tex("n"), Tex(str(wit.n)))]
        rows_w.extend((Tex(names.get(k, k)), Tex(value_tex(v))) for k, v in wit.values.items())
        blocks.append(
            Table(
                ("object", "exact value"),
                tuple(rows_w),
                caption=f"Exact witness: the dynamics break {wit.broken} "
                "(every other declaration holds, re-checked in rational arithmetic)",
            )
        )
    cex = step.counterexample
    if cex is not None:
        rows: list[tuple[Inline, Inline]] = [(Tex("n"), Tex(str(cex.n)))]
        rows.extend((Tex(names.get(k, k)), Tex(value_tex(v))) for k, v in cex.values.items())
        rows.append(("left side (the premise)", Tex(value_tex(cex.lhs))))
        rows.append(("right side (this step)", Tex(value_tex(cex.rhs))))
        blocks.append(
            Table(
                ("object", "exact value"),
                tuple(rows),
                caption=f"Exact counterexample to {step.id} (re-checked in rational arithmetic)",
            )
        )
    if known is not None:
        known.add(step.id)
    return blocks


def step_facts(result: Any) -> dict[str, Any]:
    """JSON-safe facts of an audit: verdicts per step, steps, theorems."""
    steps = [
        {
            "id": s.id,
            "theorem": s.theorem,
            "relation": s.relation,
            "ref": s.ref,
            "verdict": s.verdict,
            "chain": s.chain,
            "evidence": s.evidence,
            "counterexample": s.counterexample.to_dict() if s.counterexample else None,
        }
        for s in result.steps
    ]
    theorems = [
        {
            "id": t.id,
            "title": t.title,
            "verdict": t.verdict,
            "first_broken_step": t.first_broken_step,
        }
        for t in result.theorems
    ]
    return {
        "derivation": result.derivation,
        "verdicts": {s["id"]: s["verdict"] for s in steps},
        "theorem_verdicts": {t["id"]: t["verdict"] for t in theorems},
        "steps": steps,
        "theorems": theorems,
    }


def own_errors(result: Any, theorem_id: str) -> list[Any]:
    """Steps of a theorem whose own verdict is not ``verified`` (its errors, not inherited)."""
    thm = result.theorem(theorem_id)
    return [result.step(s) for s in thm.steps if result.step(s).verdict != "verified"]


def theorem_head(result: Any, thm: Any) -> Paragraph:
    """A theorem's verdict with the errors of its own (not those it inherits)."""
    parts: list[Inline] = [Strong(thm.title or thm.id), ": ", Verdict(thm.verdict), "."]
    errors = own_errors(result, thm.id)
    first = thm.first_broken_step
    if first and errors and first != errors[0].id:
        parts.append(
            f" Its first broken step {first} is itself verified and inherits an error of another "
            "theorem's steps; the errors of its own are "
        )
    elif errors:
        parts.append(" Errors of its own: ")
    for i, step in enumerate(errors):
        parts.extend(((", " if i else ""), Code(step.id), " (", Verdict(step.verdict), ")"))
    if errors:
        parts.append(".")
    return Paragraph(tuple(parts))


def premise_list(spec: Any, thm: Any) -> list[Block]:
    """A theorem's declared premises (dynamics, hypotheses) and claim, as its author wrote them.

    Parameters
    ----------
    spec
        The :class:`~vimcert.report.spec.ReportSpec` of the theorem's derivation.
    thm
        The kernel's :class:`~vimcert.proof.TheoremResult`.
    """
    declared = spec.premises.get(thm.id) or {}
    names = tuple(spec.names.items())
    out: list[Block] = []
    dynamics = declared.get("dynamics", [])
    if dynamics:
        out.append(paragraph("Dynamics (premises of every step):"))
        for i, (lhs, rhs) in enumerate(dynamics):
            out.append(Equation(f"{thm.id}-dynamics-{i + 1}", lhs, "=", rhs, names))
    assumptions = declared.get("assumptions", [])
    if assumptions:
        out.append(paragraph("Hypotheses:"))
        for i, (label, expr, strict) in enumerate(assumptions):
            rel = r"\succ" if strict else r"\succeq"
            tag = f"{thm.id}-hypothesis-{i + 1}"
            out.append(Equation(tag, expr, rel, sp.Integer(0), names))
            if label:
                out.append(paragraph("(", label, ")"))
    conclusion = declared.get("conclusion") or getattr(thm, "conclusion", "")
    if conclusion:
        out.append(paragraph(Strong("Claim"), ": ", str(conclusion), "."))
    return out
