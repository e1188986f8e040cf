"""The steps section's walk through the paper: each printed equation, what it is, its evidence.

For every equation the derivation declares (``paper.equations``): the equation as the paper
prints it, a status line with its computed verdict (a claim checked by a kernel step, a
definition or hypothesis, an arithmetic claim), the kernel's steps, the declared checks at a
counterexample, and the report-side checks it names (the kernel's equivalence of the
paper's form, a sampled model property).
"""

from __future__ import annotations

import ast
import functools
from typing import Any

import numpy as np
import sympy as sp

from vimcert.report.context import BuildContext
from vimcert.report.equivalences import CHECKS, check_summary, equivalence_audit
from vimcert.report.evidence import value_tex
from vimcert.report.jobs import Job
from vimcert.report.model import (
    Block,
    Code,
    Display,
    Heading,
    Inline,
    Link,
    Paragraph,
    Strong,
    Tex,
    Verdict,
    paragraph,
)
from vimcert.report.paper import PaperEquation, equations_from_spec
from vimcert.report.sections.claim_arithmetic import arithmetic_block, arithmetic_verdict
from vimcert.report.sections.step_display import premise_block, step_blocks, theorem_head
from vimcert.report.tex import sympy_tex
from vimcert.report.witness import witness_facts

__all__ = [
    "ROLES",
    "equivalences_job",
    "paper_walk",
    "sampled_job",
]


#: What an equation that is not a claim is, as the status line says it.
ROLES: dict[str, str] = {
    "definition": "a definition, not a claim: nothing to verify",
    "hypothesis": "a hypothesis, assumed by the theorem, not a claim",
    "assumption": "an assumption (a property taken as given), not a claim",
    "model property": "a property of the rigid-body model, not a step of the proof",
    "data": "data (gains), not a claim; checked where they are used",
    "conclusion": "the theorem's conclusion",
    "arithmetic": "an arithmetic claim",
}


def equivalences_job() -> Job:
    """The job of the kernel's equivalence checks between the paper's forms and the kernel's."""
    return Job(
        "steps",
        "equivalences",
        {"checks": sorted(CHECKS)},
        ("proof", "report"),
        equivalence_audit,
        weight=2.0,
    )


def sampled_job(robot: str) -> Job:
    """The job of the sampled model check ``Hdot = C + C^T`` on ``robot``."""
    return Job(
        "steps",
        "hdot-sampled",
        {"robot": robot, "samples": 500},
        ("dynamics", "robot"),
        functools.partial(_sampled_hdot, robot),
    )


def _sampled_hdot(robot: str) -> dict[str, Any]:
    """max |Hdot - (C + C^T)| over seeded samples of ``robot`` (sampled, not certified)."""
    from vimcert.dynamics import build_dynamics
    from vimcert.robot import load_robot

    dyn = build_dynamics(load_robot(name=robot))
    rng = np.random.default_rng(0)
    count = 500
    q = rng.uniform(-np.pi, np.pi, size=(count, dyn.n))
    qd = rng.uniform(-5.0, 5.0, size=(count, dyn.n))
    hdot = dyn.Hdot_batch(q, qd)
    c = dyn.C_batch(q, qd)
    residual = float(np.max(np.abs(hdot - c - np.swapaxes(c, 1, 2))))
    scale = float(np.max(np.abs(hdot)))
    return {"robot": robot, "samples": count, "max_residual": residual, "max_Hdot": scale}


def _check_blocks(equiv: Any, check: str, cex_step: Any | None) -> list[Block]:
    summary = check_summary(equiv, check)
    blocks: list[Block] = [
        paragraph(
            Strong("Equivalence checked by the kernel"),
            f": {summary['claim']}: ",
            Verdict(summary["verdict"]),
            ".",
        )
    ]
    shown: set[str] = set()
    for step in summary["steps"]:
        blocks.extend(step_blocks(step, shown))
    if check == "key-identity" and cex_step is not None and cex_step.counterexample is not None:
        blocks.append(_key_at_counterexample(cex_step.counterexample))
    return blocks


def _matrix(value: Any) -> sp.Matrix:
    rows = value if isinstance(value[0], list) else [[v] for v in value]
    return sp.Matrix([[sp.Rational(str(v)) for v in row] for row in rows])


def _key_at_counterexample(cex: Any) -> Block:
    """(alpha - 1)/2 (x1 - x2)^T K (x1 - x2) evaluated exactly at the eq18 counterexample."""
    values = cex.values
    alpha = sp.Rational(str(values["alpha"]))
    w = _matrix(values["x1"]) - _matrix(values["x2"])
    key = ((alpha - 1) / 2 * (w.T * _matrix(values["K"]) * w))[0, 0]
    diff = sp.Rational(str(cex.rhs)) - sp.Rational(str(cex.lhs))
    same = "equals" if key == diff else "differs from"
    return paragraph(
        "At the counterexample: ",
        Tex(r"\frac{\alpha - 1}{2} (x_1 - x_2)^T K (x_1 - x_2) = " + value_tex(str(key))),
        f", which {same} right side minus left side = ",
        Tex(
            value_tex(str(cex.rhs))
            + " - ("
            + value_tex(str(cex.lhs))
            + ") = "
            + value_tex(str(diff))
        ),
        " (exact rational arithmetic).",
    )


def _sampled_block(ctx: BuildContext, facts: dict[str, Any]) -> Block:
    robot = str(ctx.spec.get("robot", ""))
    if "hdot_sampled" not in facts:
        facts["hdot_sampled"] = sampled_job(robot).get(ctx.cache)
    r = facts["hdot_sampled"]
    return paragraph(
        Strong("Sampled check"),
        f" ({r['samples']} seeded states of {r['robot']}, q uniform in [-π, π] rad, q̇ in "
        "[-5, 5] rad/s): max entry of ",
        Tex(r"\dot{H} - (C + C^T)"),
        f" = {r['max_residual']:.2e} (max |Ḣ| entry {r['max_Hdot']:.3g} kg m²/s); ",
        Verdict(
            "supported (sampled)"
            if r["max_residual"] <= 1e-9 * max(1.0, r["max_Hdot"])
            else "refuted"
        ),
        ", not a proof.",
    )


def _special_blocks(ctx: BuildContext, eq: PaperEquation, facts: dict[str, Any]) -> list[Block]:
    if eq.check == "hdot-sampled" and ctx.spec.has("robot"):
        return [_sampled_block(ctx, facts)]
    return []


def _status(
    ctx: BuildContext,
    eq: PaperEquation,
    steps: dict[str, Any],
    theorems: dict[str, Any],
    checks: dict[str, str],
) -> Paragraph:
    """What the equation is, with its computed verdict, linked to the evidence."""
    parts: list[Inline] = [Strong("Status"), ": "]
    role = eq.role
    checked = [sid for sid in eq.steps if sid in steps]
    if role:
        parts.append(ROLES.get(role, role))
        if role == "hypothesis" and eq.theorem:
            parts[-1] = f"a hypothesis of {eq.theorem}, assumed, not a claim"
        if role == "conclusion" and eq.theorem:
            thm = theorems.get(eq.theorem)
            verdict = thm.verdict if thm is not None else "not available"
            parts.extend([f" of {eq.theorem}; its proof is ", Verdict(verdict)])
            if ctx.spec.has("refute") and str(
                ctx.spec.section("refute").get("target", "")
            ).endswith("/" + eq.theorem):
                parts.extend(
                    [
                        "; the statement itself is tested in ",
                        Link("the refutation section", "theorem2"),
                    ]
                )
        if role == "arithmetic" and eq.arithmetic:
            verdict, _ = arithmetic_verdict(eq.arithmetic)
            parts.extend([": ", Verdict(verdict), " (exact fractions, below)"])
    elif checked:
        last = steps[checked[-1]]
        parts.extend(
            ["a claim; checked by step ", Link(last.id, last.id), ": ", Verdict(last.verdict)]
        )
        if last.chain and last.chain != "intact":
            parts.extend([", chain ", Verdict(last.chain)])
    elif eq.check in checks:
        parts.extend(
            ["a claim; checked by the kernel as an identity (below): ", Verdict(checks[eq.check])]
        )
    else:
        parts.append("not checked by a kernel step")
    if eq.check in checks and (role or checked):
        parts.extend(["; equivalence with the kernel's form: ", Verdict(checks[eq.check])])
    parts.append(".")
    return Paragraph(tuple(parts))


def _witness_blocks(ctx: BuildContext, step: Any, facts: dict[str, Any]) -> list[Block]:
    """The declared checks at this step's counterexample (``witness_checks``), computed."""
    cex = step.counterexample
    if cex is None:
        return []
    blocks: list[Block] = []
    for entry in ctx.spec.get("witness_checks", []) or []:
        if entry.get("step") != step.id:
            continue
        found = witness_facts(entry, cex.values)
        facts.setdefault("witness_checks", {}).setdefault(step.id, []).append(found)
        parts: list[Inline] = [
            Strong(f"At the counterexample of {step.id}"),
            f": {found['label']}: the least eigenvalue of the symmetric part of ",
            Tex(sympy_tex(_expr(found["matrix"]), dict(ctx.spec.names))),
            " is ",
            Tex(value_tex(found["least_eigenvalue"])),
            ": ",
            Verdict("holds" if found["holds"] else "violated"),
            ".",
        ]
        for name, same in found["rule"].items():
            parts.extend(
                [
                    f" The declared rule gives these values of {name}: ",
                    Verdict("yes" if same else "no"),
                    ".",
                ]
            )
        if not found["holds"] and all(found["rule"].values()) and entry.get("then"):
            parts.extend([" ", str(entry["then"])])
        blocks.append(Paragraph(tuple(parts)))
    return blocks


def _expr(text: str) -> Any:
    """A declared expression as SymPy, for display only (names as symbols)."""
    tree = ast.parse(text, mode="eval")
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    symbols = {n: sp.Symbol(n) for n in names if n != "nsq"}
    try:
        return sp.sympify(text.replace(".T", ""), locals=symbols, evaluate=False)
    except (sp.SympifyError, SyntaxError, TypeError):
        return sp.Symbol(text)


def paper_walk(ctx: BuildContext, result: Any, facts: dict[str, Any]) -> list[Block]:
    """Every declared paper equation in order, with its status, steps and checks; ``facts`` is
    filled with what the walk computed (equivalences, checks at counterexamples)."""
    equations = equations_from_spec(ctx.spec.section("paper"))
    wanted = sorted({eq.check for eq in equations if eq.check in CHECKS})
    equiv = None
    checks: dict[str, str] = {}
    if wanted:
        equiv = equivalences_job().get(ctx.cache)
        checks = {c: check_summary(equiv, c)["verdict"] for c in wanted}
    facts["equivalences"] = checks
    steps = {s.id: s for s in result.steps}
    theorems = {t.id: t for t in result.theorems}
    starts = {s.ref: s for s in result.steps if s.ref not in steps}
    shown: set[str] = set()
    blocks: list[Block] = []
    current = None
    for eq in equations:
        if eq.theorem and eq.theorem != current and eq.theorem in theorems:
            current = eq.theorem
            thm = theorems[current]
            blocks.append(Heading(f"theorem-{thm.id}", thm.title or thm.id))
            blocks.append(theorem_head(result, thm))
        blocks.append(Heading(f"paper-{eq.number}", f"Eq. ({eq.number})"))
        blocks.append(paragraph("As the paper prints it:"))
        blocks.append(Display(f"paper-{eq.number}-printed", eq.rows, f"({eq.number})"))
        blocks.append(_status(ctx, eq, steps, theorems, checks))
        if eq.reading:
            blocks.append(paragraph("What vimcert checks: ", eq.reading))
        for sid in eq.steps:
            if sid in steps:
                blocks.extend(step_blocks(steps[sid], shown))
                blocks.extend(_witness_blocks(ctx, steps[sid], facts))
            elif sid in starts and sid not in shown:
                blocks.append(paragraph("Premise ", Code(sid), ":"))
                blocks.append(premise_block(starts[sid]))
                shown.add(sid)
        if equiv is not None and eq.check in CHECKS:
            last = steps.get(eq.steps[-1]) if eq.steps else None
            blocks.extend(_check_blocks(equiv, eq.check, last))
        if eq.arithmetic:
            blocks.append(arithmetic_block(eq))
        blocks.extend(_special_blocks(ctx, eq, facts))
    rest = [s for s in result.steps if s.id not in shown]
    if rest:
        blocks.append(Heading("other-steps", "Other steps of the derivation"))
        for step in rest:
            blocks.extend(step_blocks(step, shown))
    return blocks
