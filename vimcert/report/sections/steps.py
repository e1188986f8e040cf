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

import ast
import functools
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from vimcert.proof import audit
from vimcert.proof.loader import resolve
from vimcert.report.context import BuildContext
from vimcert.report.equivalences import CHECKS, check_summary, equivalence_audit
from vimcert.report.evidence import evidence_parts, value_tex
from vimcert.report.jobs import Job
from vimcert.report.model import (
    Block,
    Code,
    Display,
    Equation,
    Heading,
    Inline,
    Link,
    Paragraph,
    Section,
    Strong,
    Table,
    Tex,
    Verdict,
    paragraph,
)
from vimcert.report.paper import PaperEquation, equations_from_spec
from vimcert.report.sections._guard import guarded
from vimcert.report.tex import equation_rows, sympy_tex
from vimcert.report.witness import witness_facts

__all__ = [
    "SEED_RULE",
    "audit_job",
    "build_steps",
    "own_errors",
    "premise_block",
    "premise_list",
    "run_audit",
    "step_blocks",
    "step_facts",
    "steps_jobs",
]

#: How the kernel seeds its counterexample search (reported under Reproducibility).
SEED_RULE = "crc32 of '<derivation>/<step id>' (deterministic)"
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


def _equivalences_job() -> Job:
    return Job(
        "steps",
        "equivalences",
        {"checks": sorted(CHECKS)},
        ("proof", "report"),
        equivalence_audit,
        weight=2.0,
    )


def _sampled_job(robot: str) -> Job:
    return Job(
        "steps",
        "hdot-sampled",
        {"robot": robot, "samples": 500},
        ("dynamics", "robot"),
        functools.partial(_sampled_hdot, robot),
    )


def steps_jobs(ctx: BuildContext) -> list[Job]:
    """The audit, and the report-side checks the declared paper's equations name."""
    jobs = [audit_job(ctx)]
    if ctx.spec.has("paper"):
        equations = equations_from_spec(ctx.spec.section("paper"))
        if any(eq.check in CHECKS for eq in equations):
            jobs.append(_equivalences_job())
        if ctx.spec.has("robot") and any(eq.check == "hdot-sampled" for eq in equations):
            jobs.append(_sampled_job(str(ctx.spec.get("robot"))))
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


def _theorem_head(result: Any, thm: Any) -> Paragraph:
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


_ARITH_NODES = (
    ast.Expression,
    ast.BinOp,
    ast.UnaryOp,
    ast.Constant,
    ast.Add,
    ast.Sub,
    ast.Mult,
    ast.Div,
    ast.USub,
    ast.UAdd,
)


def exact_value(text: str) -> Fraction:
    """The exact value of an arithmetic expression of numbers, + - * / and parentheses.

    Raises
    ------
    ReportInputError
        On anything else (names, calls, powers): a declared claim is data, never code.
    """
    from vimcert.errors import ReportInputError

    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ReportInputError(f"report entry 'paper': not arithmetic: {text!r}") from exc
    for node in ast.walk(tree):
        if not isinstance(node, _ARITH_NODES) or (
            isinstance(node, ast.Constant) and not isinstance(node.value, int | float)
        ):
            raise ReportInputError(f"report entry 'paper': not arithmetic: {text!r}")

    def value(node: ast.AST) -> Fraction:
        if isinstance(node, ast.Expression):
            return value(node.body)
        if isinstance(node, ast.Constant):
            return Fraction(str(node.value))
        if isinstance(node, ast.UnaryOp):
            return -value(node.operand) if isinstance(node.op, ast.USub) else value(node.operand)
        assert isinstance(node, ast.BinOp)
        left, right = value(node.left), value(node.right)
        if isinstance(node.op, ast.Add):
            return left + right
        if isinstance(node.op, ast.Sub):
            return left - right
        if isinstance(node.op, ast.Mult):
            return left * right
        if right == 0:
            raise ReportInputError(f"report entry 'paper': division by zero in {text!r}")
        return left / right

    return value(tree)


def arithmetic_verdict(claims: Any) -> tuple[str, list[tuple[str, str, str]]]:
    """``verified`` when every ``[tex, expression, value]`` claim holds exactly, else ``refuted``."""
    rows = [(str(t), str(e), str(v)) for t, e, v in claims]
    ok = bool(rows) and all(exact_value(e) == exact_value(v) for _, e, v in rows)
    return ("verified" if ok else "refuted"), rows


def _sampled_block(ctx: BuildContext, facts: dict[str, Any]) -> Block:
    robot = str(ctx.spec.get("robot", ""))
    if "hdot_sampled" not in facts:
        facts["hdot_sampled"] = _sampled_job(robot).get(ctx.cache)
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


def _arithmetic_block(eq: PaperEquation) -> Block:
    verdict, rows = arithmetic_verdict(eq.arithmetic)
    parts: list[Inline] = [Strong("Arithmetic"), ": "]
    for i, (tex, _, _) in enumerate(rows):
        parts.extend(([" and "] if i else []) + [Tex(tex)])
    parts.extend([": ", Verdict(verdict), " (exact fractions)."])
    return Paragraph(tuple(parts))


def _paper_walk(ctx: BuildContext, result: Any, facts: dict[str, Any]) -> list[Block]:
    equations = equations_from_spec(ctx.spec.section("paper"))
    wanted = sorted({eq.check for eq in equations if eq.check in CHECKS})
    equiv = None
    checks: dict[str, str] = {}
    if wanted:
        equiv = _equivalences_job().get(ctx.cache)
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
            blocks.append(_theorem_head(result, thm))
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
            blocks.append(_arithmetic_block(eq))
        blocks.extend(_special_blocks(ctx, eq, facts))
    rest = [s for s in result.steps if s.id not in shown]
    if rest:
        blocks.append(Heading("other-steps", "Other steps of the derivation"))
        for step in rest:
            blocks.extend(step_blocks(step, shown))
    return blocks


def _body(ctx: BuildContext) -> tuple[tuple[Block, ...], dict[str, Any]]:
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
        blocks.extend(_paper_walk(ctx, result, facts))
    else:
        by_theorem: dict[str, list[Any]] = {}
        for s in result.steps:
            by_theorem.setdefault(s.theorem, []).append(s)
        shown: set[str] = set()
        for thm in result.theorems:
            blocks.append(Heading(f"theorem-{thm.id}", thm.title or thm.id))
            blocks.append(_theorem_head(result, thm))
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
    return guarded("steps", "The steps", f"vimcert derive {ctx.derivation}", ctx, _body)
