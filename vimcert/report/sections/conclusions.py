"""Claims against evidence: each claim of the paper's text next to what vimcert measured or
proved, and what the 6-DoF run shows.

Built from the facts of the earlier sections only (no engine runs here); a claim whose
evidence section is not available says so. The derivation's ``claims`` report entry names the
scenarios (``fig3``, ``fig5``) and the design robot the claims are measured on.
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
    Strong,
    Table,
    Verdict,
    paragraph,
)
from vimcert.report.paper import equations_from_spec
from vimcert.report.sections.formatting import fmt

__all__ = ["build_conclusions"]


def _pct(x: Any) -> str:
    return "-" if x is None else f"{fmt(100 * float(x), 3)}%"


#: The theorem and step ids the claims are measured on (the ``claims`` entry's ``ids``).
_IDS: dict[str, str] = {
    "bound_step": "",
    "rule_theorem": "",
    "guideline_theorem": "",
    "guideline_conditions": "",
    "guideline_step": "",
}


def _claim_rows(ctx: BuildContext) -> list[tuple[Inline, ...]]:
    """Each claim of the paper against the evidence: claim, evidence, verdict, where.

    Long on purpose: it is the table's rows in reading order (one entry per paragraph, table
    and plot, computing nothing), which reads best as one piece.
    """
    steps = ctx.facts.get("steps", {})
    t2 = ctx.facts.get("theorem2", {})
    sim = ctx.facts.get("simulation", {})
    design = ctx.facts.get("design", {})
    runs = sim.get("scenarios", {}) if sim.get("available") else {}
    claims = ctx.spec.section("claims")
    fig3, fig5 = runs.get(str(claims.get("fig3"))), runs.get(str(claims.get("fig5")))
    robot = str(claims.get("design_robot", ""))
    ids = {**_IDS, **(claims.get("ids") or {})}
    thm = steps.get("theorem_verdicts", {})
    own = steps.get("own_errors", {})
    verdicts = steps.get("verdicts", {})
    na = "not available in this run"
    rows: list[tuple[Inline, ...]] = []

    refuted = str(ctx.spec.section("refute").get("target", "")).split("/")[-1]
    first = next(
        (t.get("first_broken_step") for t in steps.get("theorems", []) if t["id"] == refuted),
        None,
    )
    proof = (
        f"proof {thm.get(refuted, '-')}: first error {first or '-'}"
        if steps.get("available")
        else na
    )
    statement = (
        f"statement {t2['verdict']}: a loop meeting (12) and (13) whose |e| grows "
        f"{fmt(t2['growth_factor'])}-fold (Section 3)"
        if t2.get("available")
        else na
    )
    rows.append(
        (
            "Theorem 2: (12) and (13) make the VIM ISS",
            Verdict(t2.get("verdict", "not available")),
            f"{proof}; {statement}.",
        )
    )
    if fig3:
        rows.append(
            (
                "Fig. 3b: the time derivative of V remains negative",
                Verdict("refuted" if fig3["frac_Vdot_positive"] > 0 else "holds"),
                f"the exact Vdot (actual Kdot) is > 0 on {_pct(fig3['frac_Vdot_positive'])} of "
                "the samples of the 2-link run. The paper's Fig. 3b plots the bound (21), "
                f"which rests on (18) (kernel: {verdicts.get(ids['bound_step'], '-')}); this report plots "
                "the exact Vdot.",
            )
        )
        rows.append(
            (
                "Fig. 3c,d: the sufficient conditions (12) and (13) are satisfied all the time",
                Verdict("refuted" if fig3["frac_cond12_violated"] > 0 else "holds"),
                f"(12) is violated on {_pct(fig3['frac_cond12_violated'])} of the samples "
                f"(largest eigenvalue of sym(Kdot) - (1-alpha)/alpha K up to "
                f"{fmt(fig3['max_cond12'])} N m/(rad s)); (13) holds, min margin "
                f"{fmt(fig3['min_cond13'])} N m s/rad.",
            )
        )
    else:
        rows.append(("Fig. 3: Vdot negative, (12) and (13) hold", Verdict("not available"), na))
    t3_own = own.get(ids["rule_theorem"], [])
    t3_errors = ", ".join(f"{s} ({verdicts.get(s, '-')})" for s in t3_own) or "none"
    t3_reasons = [
        text for step, text in (claims.get("rule_errors") or {}).items() if step in t3_own
    ]
    asym = (
        f"; max ||K - K^T|| = {fmt(fig3['max_asymmetry'])} N m/rad in the 2-link run"
        if fig3
        else ""
    )
    rows.append(
        (
            "Theorem 3: the update rule (26) makes the loop asymptotically stable or ISS",
            Verdict(thm.get(ids["rule_theorem"], "not available")),
            f"own errors {t3_errors}"
            + (": " + " and ".join(t3_reasons) if t3_reasons else "")
            + f"{asym}.",
        )
    )
    rule_runs = [(name, r) for name, r in (("Fig. 3", fig3), ("Fig. 5", fig5)) if r]
    if rule_runs:
        symmetric = all(r["max_asymmetry"] == 0 for _, r in rule_runs)
        positive = all(r["min_eig_K"] > 0 for _, r in rule_runs)
        rows.append(
            (
                "(implicit in Theorem 3) rule (26) keeps K(t) a symmetric positive definite "
                "stiffness",
                Verdict("holds" if symmetric and positive else "refuted"),
                "; ".join(
                    f"{name} run: max ||K - K^T|| = {fmt(r['max_asymmetry'])} N m/rad, "
                    f"eigenvalues of sym(K) in [{fmt(r['min_eig_K'])}, {fmt(r['max_eig_K'])}] "
                    "N m/rad"
                    for name, r in rule_runs
                )
                + " (the proof's (15)-(17) need K = K^T; (26) gives no bound on K)."
                if rule_runs
                else na,
            )
        )
    eq37 = (design.get(robot) or {}).get("designs", {}).get("paper-eq37")
    d37 = (design.get(robot) or {}).get("design_D", {}).get("paper-eq37")
    d_text = ""
    if d37:
        d_diag = [row[i] for i, row in enumerate(d37)]
        d_text = (
            f"; the minimal {robot} design certified by (37) has damping entries of at most "
            f"{fmt(max(d_diag))} N m s/rad"
        )
    rows.append(
        (
            "Guideline (37): gains meeting (37) guarantee Vdot < 0 in free motion (Case 1)",
            Verdict(thm.get(ids["guideline_theorem"], "not available")),
            f"(35)/(37) imply the non-strict (34): kernel {thm.get(ids['guideline_conditions'], '-')}; "
            f"(33), which turns (34) into Vdot < 0: kernel {verdicts.get(ids['guideline_step'], '-')}; "
            f"design of (37): {eq37 or '-'}{d_text}.",
        )
    )
    if fig5:
        rows.append(
            (
                "Fig. 5: the 6-DoF loop stays stable (bounded) while K(t) varies",
                Verdict("not shown" if fig5["frac_Vdot_positive"] > 0 else "holds"),
                f"on vimcert's UR5 model (the paper used an Indy5): max |e| = "
                f"{fmt(fig5['max_norm_e'])} rad, V up to {fmt(fig5.get('max_V'))} J, Vdot > 0 "
                f"on {_pct(fig5['frac_Vdot_positive'])} of samples, (13) margin down to "
                f"{fmt(fig5['min_cond13'])} N m s/rad (violated on "
                f"{_pct(fig5.get('frac_cond13_violated'))}), (12) violated on "
                f"{_pct(fig5['frac_cond12_violated'])}.",
            )
        )
    return rows


def _believe(ctx: BuildContext) -> list[Block]:
    """What to believe now: the paper's equations whose check holds, and those that fail."""
    steps = ctx.facts.get("steps", {})
    if not steps.get("available") or not ctx.spec.has("paper"):
        return []
    by_id = {s["id"]: s for s in steps.get("steps", [])}
    holds: list[Inline] = []
    fails: list[Inline] = []
    for eq in equations_from_spec(ctx.spec.section("paper")):
        checked = [by_id[s] for s in eq.steps if s in by_id]
        if eq.role or not checked:
            continue
        last = checked[-1]
        good = last["verdict"] == "verified" and last.get("chain") == "intact"
        target = holds if good else fails
        if target:
            target.append(", ")
        target.append(Link(f"({eq.number})", f"paper-{eq.number}"))
        if not good:
            word = last["verdict"] if last["verdict"] != "verified" else f"chain {last['chain']}"
            target.append(f" {word}")
    items = []
    if holds:
        items.append(Item(("Holds (verified, on an intact chain): ", *holds, ".")))
    if fails:
        items.append(Item(("Does not hold as printed, or rests on an error: ", *fails, ".")))
    if not items:
        return []
    return [
        paragraph(Strong("What to believe now"), ", equation by equation:"),
        ItemList(tuple(items)),
    ]


def build_conclusions(ctx: BuildContext) -> Section:
    """Section 7 from the facts of sections 2-6.

    Parameters
    ----------
    ctx
        The build context, after the sections it reads were built.
    """
    rows = _claim_rows(ctx)
    sim = ctx.facts.get("simulation", {})
    fig5_name = str(ctx.spec.section("claims").get("fig5"))
    fig5 = (sim.get("scenarios", {}) or {}).get(fig5_name) if sim.get("available") else None
    blocks: list[Block] = [
        paragraph(
            "Each claim the paper makes in its text, with what vimcert measured or proved. ",
            "Refuted means an exact counterexample or a measured violation; not shown means the ",
            "run does not support the claim.",
        ),
        Table(
            ("the paper claims", "verdict", "what vimcert measured or proved"),
            tuple(rows),
            caption="Claims against evidence",
        ),
    ]
    if fig5:
        blocks.append(
            paragraph(
                Strong("What the 6-DoF run shows"),
                f": with the paper's gains K(0) = 80 I, D = 0.8 I and the update rule, the error "
                f"reaches {fmt(fig5['max_norm_e'])} rad and V {fmt(fig5.get('max_V'))} J at the "
                "set-point jumps, Vdot is positive on "
                f"{_pct(fig5['frac_Vdot_positive'])} of the samples and (13) fails (margin "
                f"{fmt(fig5['min_cond13'])}). "
                + (
                    "The paper's own condition (13) does not hold in its own scenario, and the "
                    "simulation gives no evidence of the claimed stability: an engineer should "
                    "not take the paper's gains for this arm as certified."
                    if fig5["min_cond13"] < 0
                    else "Condition (13) holds along this run."
                ),
            )
        )
    blocks.extend(_believe(ctx))
    facts = {"claims": len(rows)}
    ctx.facts["conclusions"] = facts
    return Section(
        "conclusions",
        "Claims against evidence",
        tuple(blocks),
        command="vimcert report (from the facts of sections 2-6)",
        facts=facts,
    )
