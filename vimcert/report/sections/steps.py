"""Section 2, The steps: the paper's numbered equations as printed, each next to what the
proof kernel checked.

A derivation that declares the paper it audits (``declare_report(paper={...})``) gets a walk
through the paper's numbered equations in order: the printed form, what it is (a claim with
the verdict of the step that checks it, or a definition, hypothesis, assumption: not a
claim), how the kernel's form relates to it, the kernel's steps with their verdicts
(typeset from the kernel's own SymPy sides, never retyped), the premises they start from,
and where the relation is an identity the kernel's verdict on it
(:mod:`vimcert.report.equivalences`). Any other derivation is shown theorem by theorem, step
by step, as its author wrote it.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from vimcert.proof import audit
from vimcert.proof.loader import resolve
from vimcert.report.context import BuildContext
from vimcert.report.equivalences import CHECKS
from vimcert.report.jobs import Job
from vimcert.report.model import (
    Block,
    Heading,
    Section,
    Strong,
    paragraph,
)
from vimcert.report.paper import equations_from_spec
from vimcert.report.sections._guard import guarded
from vimcert.report.sections.paper_walk import equivalences_job, paper_walk, sampled_job
from vimcert.report.sections.step_display import (
    own_errors,
    premise_list,
    step_blocks,
    step_facts,
    theorem_head,
)

__all__ = [
    "SEED_RULE",
    "audit_job",
    "build_steps",
    "run_audit",
    "steps_jobs",
]


#: How the kernel seeds its counterexample search (reported under Reproducibility).
SEED_RULE = "crc32 of '<derivation>/<step id>' (deterministic)"


def audit_job(ctx: BuildContext, derivation: str | None = None, section: str = "steps") -> Job:
    """The job of the proof kernel's audit of a derivation (the build's own when None)."""
    target = derivation if derivation is not None else str(ctx.derivation_path or ctx.derivation)
    path = Path(resolve(target)).resolve()
    return Job(
        section,
        "audit",
        {"derivation": path.name},
        ("proof", path),
        functools.partial(audit, str(path)),
        weight=5.0,
    )


def steps_jobs(ctx: BuildContext) -> list[Job]:
    """The audit, and the report-side checks the declared paper's equations name."""
    jobs = [audit_job(ctx)]
    if ctx.spec.has("paper"):
        equations = equations_from_spec(ctx.spec.section("paper"))
        if any(eq.check in CHECKS for eq in equations):
            jobs.append(equivalences_job())
        if ctx.spec.has("robot") and any(eq.check == "hdot-sampled" for eq in equations):
            jobs.append(sampled_job(str(ctx.spec.get("robot"))))
    return jobs


def run_audit(ctx: BuildContext, derivation: str | None = None) -> Any:
    """The proof kernel's :class:`~vimcert.proof.AuditResult` for a derivation (cached).

    The cache key covers the derivation file's content and the kernel's sources, so an
    edited derivation or kernel is re-audited.

    Parameters
    ----------
    ctx
        The build context (its derivation is used when ``derivation`` is None).
    derivation
        A shipped name or path.
    """
    return audit_job(ctx, derivation).get(ctx.cache)


def _section_content(ctx: BuildContext) -> tuple[tuple[Block, ...], dict[str, Any]]:
    result = run_audit(ctx)
    blocks: list[Block] = [
        paragraph(
            f"The proof kernel audited {len(result.steps)} steps of {result.title or result.derivation}. ",
            "An identity is verified by exact symbolic expansion; an inequality only by a ",
            "certificate the kernel checks itself; a refutation is an exact counterexample ",
            "that satisfies every assumption. A valid step after a refuted one is verified ",
            "but its chain is broken. ",
            (
                "Shaded: the equation as the paper prints it, with the paper's number; below "
                "it, what it is (a claim and its verdict, or a definition or hypothesis), and "
                "the kernel's steps, tagged with their ids."
                if ctx.spec.has("paper")
                else "Each theorem's premises as its author declared them, then its steps, "
                "tagged with their ids."
            ),
        )
    ]
    blocks.append(
        paragraph(
            Strong("What is trusted, and why a small n suffices"),
            ": the verdicts rest on SymPy's exact rational and polynomial arithmetic (no ",
            "floating point), on the kernel's own check of each certificate (a sum of terms ",
            "c w^T M w with c >= 0 and M >= 0 proved, not assumed), and on Python. No numerical ",
            "solver decides a verdict here. An identity between matrix expressions of symbolic ",
            "size n is expanded at a fixed n = N: expanded, every monomial of matrix entries ",
            "has at most N summation indices, and renaming its index values into {1..N} maps ",
            "its occurrences at any larger n one-to-one onto those at n = N, so the identity ",
            "holds for every n exactly when it holds at n = N (the evidence of each step says ",
            "which N it used; vimcert/proof/kernel/dimension.py). A counterexample is a ",
            "concrete rational instance, re-checked against every declared assumption.",
        )
    )
    facts = step_facts(result)
    facts["own_errors"] = {t.id: [s.id for s in own_errors(result, t.id)] for t in result.theorems}
    if ctx.spec.ranges:
        blocks.append(paragraph("Scalars: ", "; ".join(ctx.spec.ranges), "."))
    if ctx.spec.has("paper"):
        blocks.extend(paper_walk(ctx, result, facts))
    else:
        by_theorem: dict[str, list[Any]] = {}
        for s in result.steps:
            by_theorem.setdefault(s.theorem, []).append(s)
        shown: set[str] = set()
        for thm in result.theorems:
            blocks.append(Heading(f"theorem-{thm.id}", thm.title or thm.id))
            blocks.append(theorem_head(result, thm))
            blocks.extend(premise_list(ctx.spec, thm))
            for step in by_theorem.get(thm.id, []):
                blocks.extend(step_blocks(step, shown))
    facts["seeds"] = {"counterexample search": SEED_RULE}
    symmetry_id = ctx.spec.get("symmetry_step")
    symmetry = next((s for s in result.steps if s.id == symmetry_id), None)
    if symmetry is not None:
        word = {
            "refuted": "not symmetric",
            "verified": "symmetric",
            "inconsistent": "not symmetric (the dynamics contradict K = K^T)",
        }.get(symmetry.verdict, symmetry.verdict)
        example = symmetry.counterexample or getattr(symmetry, "witness", None)
        facts["rule_symmetry"] = {
            "step": symmetry.id,
            "verdict": word,
            "kernel_verdict": symmetry.verdict,
            "evidence": symmetry.evidence,
            "counterexample": example.to_dict() if example else None,
        }
    return tuple(blocks), facts


def build_steps(ctx: BuildContext) -> Section:
    """Section 2 from the proof kernel.

    Parameters
    ----------
    ctx
        The build context.
    """
    return guarded("steps", "The steps", f"vimcert derive {ctx.derivation}", ctx, _section_content)
