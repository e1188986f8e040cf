"""Section 1, Summary: the findings in prose, then the verdict of every step and theorem.

Each finding is a sentence whose numbers come from the facts the engines computed in the
later sections; when a section was not available, its finding says so instead.
"""

from __future__ import annotations

from typing import Any

from vimcert.report.context import BuildContext
from vimcert.report.model import (
    Block,
    Inline,
    Item,
    ItemList,
    Link,
    Section,
    Table,
    Verdict,
    paragraph,
)
from vimcert.report.paper import paper_from_spec
from vimcert.report.sections.formatting import fmt, fmt_exact

__all__ = ["build_summary", "counterexample_text", "findings", "theorem_title"]


def counterexample_text(cex: dict[str, Any] | None) -> str:
    """A counterexample dict of the proof kernel as ``n = 1, alpha = 3/4, ...; lhs = ..., rhs = ...``."""
    if not cex:
        return ""
    values = cex.get("values", {})
    parts = [f"n = {cex['n']}"] if "n" in cex else []
    for name, value in values.items():
        parts.append(f"{name} = {fmt_exact(value, ' ')}")
    tail = ""
    if "lhs" in cex and "rhs" in cex:
        tail = f"; left side = {cex['lhs']}, right side = {cex['rhs']}"
    return ", ".join(parts) + tail


def _step(facts: dict[str, Any], step_id: str) -> dict[str, Any] | None:
    for step in facts.get("steps", []):
        if step["id"] == step_id:
            return dict(step)
    return None


def _unavailable(fid: str, label: str, what: str) -> dict[str, Any]:
    return {
        "id": fid,
        "verdict": "not available",
        "sentence": f"{label}: {what} could not be built in this run.",
    }


def _step_finding(ctx: BuildContext, entry: dict[str, Any]) -> dict[str, Any]:
    """A declared finding about one step: its verdict, counterexample and why."""
    steps = ctx.facts.get("steps", {})
    sid = str(entry["step"])
    step = _step(steps, sid) if steps.get("available") else None
    text = str(entry.get("text", "Step " + sid + " is {verdict}"))
    if step is None:
        return _unavailable(sid, sid, "the proof kernel's section")
    sentence = text.replace("{verdict}", step["verdict"])
    refuted = step["verdict"] == "refuted"
    if refuted and entry.get("when_refuted"):
        sentence += f" ({entry['when_refuted']})"
    cex = counterexample_text(step.get("counterexample"))
    sentence += f"; exact counterexample {cex}." if cex else "."
    check = entry.get("check")
    checked = steps.get("equivalences", {}).get(check) if check else None
    if entry.get("because") and refuted and (check is None or checked == "proven"):
        sentence += " " + str(entry["because"])
    return {"id": sid, "verdict": step["verdict"], "sentence": sentence}


def _refute_finding(ctx: BuildContext) -> dict[str, Any]:
    t2 = ctx.facts.get("theorem2", {})
    label = str(ctx.spec.section("refute").get("title", "the refuted theorem"))
    theorem = str(ctx.spec.section("refute").get("target", "")).split("/")[-1]
    if not t2.get("available"):
        return _unavailable(theorem, label, "the refutation section")
    name = theorem_title(ctx, theorem)
    return {
        "id": theorem,
        "verdict": t2["verdict"],
        "sentence": (
            f"{name}'s statement itself is {t2['verdict']}: the scalar loop H = 1, D = "
            f"{fmt(t2['system']['D'][0][0])}, alpha = {fmt(t2['system']['alpha'])} with "
            f"stiffness {t2['K_schedule']} meets every hypothesis at every sample (worst "
            f"margin {fmt(t2['min_margin'])} >= 0), yet with d = 0 its error |e| grows "
            f"{fmt(t2['growth_factor'])}-fold in {fmt(t2['horizon_s'])} s."
        ),
    }


def _corrected_finding(ctx: BuildContext) -> dict[str, Any]:
    corrected = ctx.facts.get("corrected", {})
    if not corrected.get("available"):
        return _unavailable("corrected", "The corrected certificate", "its section")
    verdicts = corrected.get("theorem_verdicts", {})
    word = "proven" if verdicts and all(v == "proven" for v in verdicts.values()) else "not proven"
    req = corrected.get("requirements", {})
    return {
        "id": "corrected",
        "verdict": word,
        "sentence": (
            f"The fix: the corrected ISS certificate ({corrected.get('derivation')}) is {word} by "
            "the kernel step by step. It needs the damping, not the stiffness, to dominate half the "
            "inertia rate, and the stiffness to grow no faster than Kdot <= 2 mu K; for "
            f"{req.get('robot')} with the gains of {req.get('gains_file')} that allows "
            f"mu < {fmt(req.get('mu_max'))} 1/s."
        ),
    }


def theorem_title(ctx: BuildContext, theorem: str) -> str:
    """The declared title of ``theorem`` up to its first colon (its id when it has none)."""
    for t in ctx.facts.get("steps", {}).get("theorems", []):
        if t["id"] == theorem and t.get("title"):
            return str(t["title"]).split(":")[0]
    return theorem


def _theorem_finding(ctx: BuildContext, entry: dict[str, Any]) -> dict[str, Any]:
    steps = ctx.facts.get("steps", {})
    tid = str(entry["theorem"])
    name = theorem_title(ctx, tid)
    if not steps.get("available"):
        return _unavailable(tid, name, "the proof kernel's section")
    own = steps.get("own_errors", {}).get(tid, [])
    verdicts = steps.get("verdicts", {})
    thm = steps.get("theorem_verdicts", {}).get(tid, "not available")
    first = next(
        (t.get("first_broken_step") for t in steps.get("theorems", []) if t["id"] == tid), None
    )
    inherited = (
        f" (its first broken step {first} is verified and inherits an earlier error)"
        if first and first not in own
        else ""
    )
    parts = [
        f"{name} is {thm}. Its own errors: "
        + (", ".join(f"{s} ({verdicts.get(s, '?')})" for s in own) or "none")
        + inherited
        + "."
    ]
    for sid, text in (entry.get("notes") or {}).items():
        if sid in own:
            parts.append(str(text).replace("{verdict}", str(verdicts.get(sid, "?"))))
    sym = steps.get("rule_symmetry") or {}
    if sym and sym.get("step") in own:
        parts.append(
            f"The rule's Kdot is {sym.get('verdict')} ({sym.get('step')}; the term x2 d^T is an "
            "outer product of two different vectors), so K(t) leaves the symmetric matrices the "
            "proof assumes."
        )
    sim = ctx.facts.get("simulation", {})
    scenario = entry.get("scenario")
    run = sim.get("scenarios", {}).get(scenario) if (scenario and sim.get("available")) else None
    if run is not None:
        parts.append(
            f"In the run {scenario} max ||K - K^T|| = {fmt(run['max_asymmetry'])} N m/rad and "
            f"(12) is violated on {fmt(100 * run['frac_cond12_violated'], 3)}% of the samples."
        )
    return {"id": tid, "verdict": thm, "sentence": " ".join(parts)}


def findings(ctx: BuildContext) -> list[dict[str, Any]]:
    """The headline findings: ``{"id", "verdict", "sentence"}`` each, computed from facts.

    A derivation lists them with its ``findings`` report entry; without one, there is one
    finding per theorem.
    """
    declared = ctx.spec.get("findings")
    if declared is None:
        theorems = ctx.facts.get("steps", {}).get("theorems", [])
        declared = [
            *({"kind": "theorem", "theorem": t["id"]} for t in theorems),
            {"kind": "refute"},
            {"kind": "corrected"},
        ]
    out: list[dict[str, Any]] = []
    for entry in declared:
        kind = entry.get("kind")
        if kind == "step":
            out.append(_step_finding(ctx, entry))
        elif kind == "refute" and ctx.spec.has("refute"):
            out.append(_refute_finding(ctx))
        elif kind == "theorem":
            out.append(_theorem_finding(ctx, entry))
        elif kind == "corrected" and ctx.spec.has("corrected"):
            out.append(_corrected_finding(ctx))
    return out


def build_summary(ctx: BuildContext) -> Section:
    """Section 1 from the facts of sections 2-7.

    Long on purpose: the summary's text in reading order, computing nothing.

    Parameters
    ----------
    ctx
        The build context, after the other sections were built.
    """
    found = findings(ctx)
    if ctx.spec.has("paper"):
        audited = paper_from_spec(ctx.spec.section("paper")).citation
        guide = (
            "The steps section shows each numbered equation of the paper next to what the "
            "kernel checked"
            + (
                "; Claims against evidence sets every claim of the paper's text against the "
                "evidence."
                if ctx.spec.has("claims")
                else "."
            )
        )
    else:
        audited = f"the derivation {ctx.spec.name or ctx.derivation}" + (
            f" ({ctx.spec.title})" if ctx.spec.title else ""
        )
        guide = "The steps section shows every step as its author wrote it, with its evidence."
    blocks: list[Block] = [
        paragraph(
            "This report audits ",
            audited,
            ". Every verdict below was computed by vimcert's engines in this build; none was "
            "typed in. In short:",
        ),
        ItemList(tuple(Item((Verdict(f["verdict"]), " ", f["sentence"])) for f in found)),
        paragraph(guide),
    ]
    steps = ctx.facts.get("steps", {})
    rows: list[tuple[Inline, ...]] = []
    for step in steps.get("steps", []):
        rows.append(
            (
                Link(step["id"], step["id"]),
                "step",
                step["relation"],
                Verdict(step["verdict"]),
                Verdict(step["chain"]) if step.get("chain") else "-",
            )
        )
    own = steps.get("own_errors", {})
    for thm in steps.get("theorems", []):
        broken = thm.get("first_broken_step")
        errors = own.get(thm["id"], [])
        note = "-"
        if broken:
            note = f"first broken step {broken}"
            if errors and errors[0] != broken:
                note += f" (inherited); own errors {', '.join(errors)}"
        anchor = f"theorem-{thm['id']}"
        rows.append(
            (Link(thm["id"], anchor), "theorem (proof)", "-", Verdict(thm["verdict"]), note)
        )
    t2 = ctx.facts.get("theorem2", {})
    if t2.get("available"):
        refuted = str(ctx.spec.section("refute").get("target", "")).split("/")[-1]
        rows.append(
            (
                Link(refuted, "theorem2"),
                "theorem (statement)",
                "-",
                Verdict(t2["verdict"]),
                f"diverging system, growth {fmt(t2['growth_factor'])}x",
            )
        )
    if rows:
        blocks.append(
            Table(
                ("id", "kind", "relation", "verdict", "chain / evidence"),
                tuple(rows),
                caption="Verdict of every step and theorem, as computed in this build",
            )
        )
    facts = {"findings": found}
    ctx.facts["summary"] = facts
    return Section(
        "summary", "Summary", tuple(blocks), command="vimcert derive " + ctx.derivation, facts=facts
    )
