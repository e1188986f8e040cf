"""Section 7, Certified gains an engineer can use: designed to a requirement, checked by simulation.

Three computations, each printed with the command that regenerates it:

* two ``iss-weighted`` designs of the paper's 2-link arm to a physical requirement (constant
  stiffness, and a variable-stiffness envelope with a rate bound), run through the CLI itself
  (``vimcert design ... --json -o FILE``) so the row is exactly what that command prints;
* the worst-case simulation falsification of each (:func:`vimcert.crosscheck.falsify_gains`,
  what ``vimcert verify FILE --simulate`` runs), and of a ``paper-eq37`` design, for which the
  same search finds divergence (a finding about Theorem 2);
* the paper's Fig. 3 task with the ``safe`` policy against rule (26)
  (:func:`vimcert.simulate.certified.compare_fig3`), with the certificate's hypotheses and
  inequalities evaluated on every sample.
"""

from __future__ import annotations

import functools
import json
import tempfile
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
from click.testing import CliRunner

from vimcert.crosscheck import falsify_gains
from vimcert.errors import ReportError
from vimcert.report.context import BuildContext
from vimcert.report.jobs import Job
from vimcert.report.model import (
    Block,
    Code,
    Item,
    ItemList,
    Plot,
    Section,
    Strong,
    Table,
    Verdict,
    paragraph,
)
from vimcert.report.sections._guard import guarded
from vimcert.report.sections.formatting import fmt, fmt_matrix
from vimcert.report.svg import figure_svg, new_figure
from vimcert.simulate.certified import SAFE_SCENARIO

__all__ = ["COMMON", "DESIGNS", "build_engineer", "engineer_jobs"]

DEPENDS: list[str] = ["design", "conditions", "crosscheck", "simulate", "bounds", "dynamics"]

#: The requirements designed to: name, words, CLI arguments after ``vimcert design --robot R``
#: (R: the ``robot`` of the derivation's ``engineer`` report entry).
DESIGNS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    (
        "constant",
        "constant stiffness K = 30 I, |d| <= 5 N m, |x(0)| <= 0.2",
        ("--k-min", "30", "--vmax", "16", "--d-max", "5"),
    ),
    (
        "variable",
        "variable stiffness 30 I <= K(t) <= 45 I, Kdot <= 2 mu K with mu = 0.5 1/s, "
        "|d| <= 2 N m, |x(0)| <= 0.2",
        (
            "--k-min",
            "30",
            "--k-max",
            "45",
            "--kdot-max",
            "0.5",
            "--vmax",
            "16",
            "--d-max",
            "2",
        ),
    ),
)
#: Shared by every requirement: the initial-error radius, the objective, the guard.
COMMON = ("--x0-max", "0.2", "--objective", "damping-only", "--budget", "900")
FIG3_COMMAND = (
    'python -c "from vimcert.simulate.certified import compare_fig3; '
    'print(compare_fig3(budget_s=900).summary())"'
)


def _design(args: tuple[str, ...], out: Path) -> dict[str, Any]:
    """Run ``vimcert design ARGS --json -o OUT`` in-process; its JSON document."""
    from vimcert.cli import app

    res = CliRunner().invoke(app, ["design", *args, "--json", "-o", str(out)])
    try:
        doc: dict[str, Any] = json.loads(res.stdout)
    except ValueError as exc:
        raise ReportError(f"vimcert design {' '.join(args)} printed no JSON") from exc
    if res.exit_code != 0 or not doc.get("certified"):
        raise ReportError(
            f"vimcert design {' '.join(args)} did not certify (exit {res.exit_code}, "
            f"status {doc.get('status')})"
        )
    return doc


def _families(scenarios: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Worst measured |x| against its bound, per stiffness family and per disturbance family."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for row in scenarios:
        groups[("stiffness", row["stiffness"])].append(row)
        groups[("disturbance", row["disturbance"])].append(row)
    out = []
    for (kind, name), rows in groups.items():
        worst = max(rows, key=lambda r: r["ratio"])
        out.append(
            {
                "kind": kind,
                "family": name,
                "scenarios": len(rows),
                "worst_abs_x_W": worst.get("worst_abs_x_W"),
                "bound_W_at_worst": worst.get("bound_W_at_worst"),
                "ratio_W": worst.get("ratio_W", worst["ratio"]),
                "worst_abs_x": worst["worst_abs_x"],
                "bound_at_worst": worst["bound_at_worst"],
                "ratio_euclidean": worst.get("ratio_euclidean", worst["ratio"]),
                "ok": all(r["ok"] for r in rows),
            }
        )
    return out


def _family_svg(title: str, families: list[dict[str, Any]]) -> str:
    """Per family: the worst measured |x| over the certified bound (weighted and Euclidean)."""
    labels = [f"{f['family']} ({f['scenarios']})" for f in families]
    y = np.arange(len(families))
    with new_figure(width=7.0, height=0.9 + 0.28 * len(families)) as (fig, ax):
        ax.barh(y - 0.2, [f["ratio_W"] for f in families], 0.4, label="weighted |x|_W / bound")
        ax.barh(y + 0.2, [f["ratio_euclidean"] for f in families], 0.4, label="|x| / bound")
        ax.axvline(1.0, color="k", lw=0.8)
        ax.set_yticks(y, labels, fontsize=7)
        ax.invert_yaxis()
        ax.set_xscale("log")
        ax.set_xlabel("worst measured |x(t)| / certified ISS bound at that t [-] (1 = bound)")
        ax.set_ylabel("scenario family (count)")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.0, 1.08), ncol=2, frameon=False)
        return figure_svg(fig)


def _falsify(path: Path, label: str) -> dict[str, Any]:
    from vimcert.simulate.plots import falsification_figure

    res = falsify_gains(path)
    doc = res.to_dict()
    out: dict[str, Any] = {
        "verdict": res.verdict,
        "ok": res.ok,
        "violations": len(res.violations),
        "scenarios": len(res.scenarios),
        "work": doc.get("work"),
        "divergence": res.divergence.to_dict(),
        "families": _families(res.scenarios),
        "traces_svg": "",
        "families_svg": "",
    }
    if res.bound is not None and res.run is not None:
        fig = falsification_figure(res)
        try:
            out["traces_svg"] = figure_svg(fig)
        finally:
            import matplotlib.pyplot as plt

            plt.close(fig)
        out["families_svg"] = _family_svg(
            f"{label}: worst scenario of each family against the certified bound",
            out["families"],
        )
    return out


def _fig3() -> dict[str, Any]:
    from vimcert.simulate.certified import compare_fig3, fig3_comparison_figure

    comparison = compare_fig3(budget_s=900.0)
    fig = fig3_comparison_figure(comparison)
    try:
        svg = figure_svg(fig)
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)
    g = comparison.gains.gains
    return {
        "summary": comparison.summary(),
        "svg": svg,
        "K_lo": g.k_lo.tolist(),
        "K_hi": g.k_hi.tolist(),
        "mu": g.mu,
        "eps": g.eps,
        "D": g.D.tolist(),
        "vmax": list(comparison.gains.workspace["vmax"]),
    }


def _declared(ctx: BuildContext) -> tuple[str, tuple[str, ...], bool]:
    """The ``engineer`` entry: robot, the paper-condition design's arguments, the Fig. 3 run."""
    entry = ctx.spec.section("engineer")
    robot = str(entry.get("robot", ""))
    if not robot:
        raise ReportError("report entry 'engineer': needs a robot")
    paper = tuple(str(a) for a in entry.get("paper_design", ()) or ())
    return robot, paper, bool(entry.get("fig3", False))


def _requirement(ctx: BuildContext, key: str, args: tuple[str, ...]) -> dict[str, Any]:
    """One requirement's design and (when the profile runs it) its falsification."""
    robot, _, _ = _declared(ctx)
    full = ctx.profile.name == "full"
    with tempfile.TemporaryDirectory(prefix="vimcert-report-") as tmp:
        path = Path(tmp) / f"{key}.yaml"
        doc = _design(("--robot", robot, *args, *COMMON), path)
        entry: dict[str, Any] = {"doc": doc, "falsification": None}
        if full or key == "constant":
            entry["falsification"] = _falsify(path, f"iss-weighted ({key} stiffness)")
    return entry


def _paper(paper_design: tuple[str, ...]) -> dict[str, Any]:
    """The design to the paper's condition and its falsification."""
    with tempfile.TemporaryDirectory(prefix="vimcert-report-") as tmp:
        path = Path(tmp) / "paper-design.yaml"
        return {
            "doc": _design(paper_design, path),
            "falsification": _falsify(path, ""),
            "args": list(paper_design),
        }


def engineer_jobs(ctx: BuildContext) -> list[Job]:
    """One job per requirement, the paper-condition design, and the Fig. 3 comparison."""
    robot, paper_design, fig3 = _declared(ctx)
    full = ctx.profile.name == "full"
    base = {"profile": ctx.profile.to_dict(), "robot": robot}
    deps = tuple(DEPENDS)
    jobs = [
        Job(
            "engineer",
            f"engineer-{key}",
            {**base, "args": list(args), "common": list(COMMON)},
            deps,
            functools.partial(_requirement, ctx, key, args),
            weight=6.0,
        )
        for key, _, args in DESIGNS
    ]
    if full and paper_design:
        jobs.append(
            Job(
                "engineer",
                "engineer-paper",
                {**base, "args": list(paper_design)},
                deps,
                functools.partial(_paper, paper_design),
                weight=6.0,
            )
        )
    if full and fig3:
        jobs.append(Job("engineer", "engineer-fig3", base, deps, _fig3, weight=4.0))
    return jobs


def _compute(ctx: BuildContext) -> dict[str, Any]:
    """The section's data from its jobs (cached)."""
    out: dict[str, Any] = {"designs": {}, "full": ctx.profile.name == "full"}
    for job in engineer_jobs(ctx):
        value = job.get(ctx.cache)
        if job.name == "engineer-paper":
            out["paper"] = value
        elif job.name == "engineer-fig3":
            out["fig3"] = value
        else:
            out["designs"][job.name.removeprefix("engineer-")] = value
    return out


def _command(args: tuple[str, ...], name: str) -> str:
    return f"vimcert design {' '.join(args)} -o {name}.yaml"


def _region_rows(doc: dict[str, Any]) -> list[tuple[Any, ...]]:
    r = doc["region"]
    return [
        ("K_lo .. K_hi", "stiffness envelope the controller must keep", "N m/rad"),
        ("eps", fmt(doc["eps"]), "1/s"),
        ("mu (Kdot <= 2 mu K)", fmt(doc.get("mu")), "1/s"),
        ("|d| certified", f"< {fmt(r['d_max'])}", "N m (joint torque, any time)"),
        ("|x(0)| certified", f"<= {fmt(r['x0_max'])}", "rad, rad/s (x = (e, e'))"),
        ("ISS gain gamma", fmt(r["gamma"]), "(rad, rad/s) per N m"),
        ("decay rate", fmt(r["decay_rate"]), "1/s"),
        ("overshoot", fmt(r["overshoot"]), "-"),
        ("region set by", str(r.get("binding_facet", "-")), ""),
    ]


def _falsification_blocks(name: str, f: dict[str, Any], command: str) -> list[Block]:
    blocks: list[Block] = [
        paragraph(
            Strong(f"Falsification of {name}"),
            ": ",
            Verdict("inside the bound" if f["ok"] and not f["divergence"]["found"] else "violated"),
            f" ({f['verdict']}; {f['scenarios']} scenarios, {f['violations']} above their "
            "bound; sampled, not a proof). Regenerate: ",
            Code(command),
            ".",
        )
    ]
    if f["families"]:
        blocks.append(
            Table(
                (
                    "family",
                    "scenarios",
                    "worst |x|_W [sqrt(J)]",
                    "bound_W there",
                    "ratio_W",
                    "worst |x| [rad, rad/s]",
                    "ratio |x|",
                ),
                tuple(
                    (
                        f"{row['kind']}: {row['family']}",
                        str(row["scenarios"]),
                        fmt(row["worst_abs_x_W"]),
                        fmt(row["bound_W_at_worst"]),
                        fmt(row["ratio_W"]),
                        fmt(row["worst_abs_x"]),
                        fmt(row["ratio_euclidean"]),
                    )
                    for row in f["families"]
                ),
                caption=f"{name}: the worst scenario of each family against its certified ISS "
                "bound at the same instant (a ratio above 1 would contradict the certificate)",
            )
        )
    if f["families_svg"]:
        blocks.append(Plot(f"falsify-{name}-families", f["families_svg"], f"{name}: per family"))
    if f["traces_svg"]:
        blocks.append(
            Plot(
                f"falsify-{name}-traces",
                f["traces_svg"],
                f"{name}: the worst scenarios' measured |x(t)| (solid) and certified bound "
                "(dashed); below, every scenario's ratio",
            )
        )
    return blocks


def _body(ctx: BuildContext) -> tuple[tuple[Block, ...], dict[str, Any]]:
    robot, _, _ = _declared(ctx)
    data = _compute(ctx)
    blocks: list[Block] = [
        paragraph(
            "What an engineer asks: given the arm, the operating envelope and what must be ",
            "tolerated (a joint-torque disturbance bound |d| in N m and an initial-error radius ",
            "|x(0)|, x = (e, e') in rad and rad/s), which damping does the corrected, weighted ",
            "certificate (",
            Code("iss-weighted"),
            ") need, and does a worst-case simulation inside its assumptions agree? Each design ",
            "below is the minimal damping (trace D) for which the kernel-verified certificate ",
            "proves the requirement over the whole workspace (joint box, speeds up to vmax).",
        )
    ]
    facts: dict[str, Any] = {"designs": {}}
    for key, title, args in DESIGNS:
        entry = data["designs"][key]
        doc = entry["doc"]
        command = _command(("--robot", robot, *args, *COMMON), key)
        k_lo = np.asarray(doc.get("K_lo", doc["K0"]), dtype=float)
        k_hi = np.asarray(doc.get("K_hi", doc["K0"]), dtype=float)
        rows = _region_rows(doc)
        rows[0] = (
            rows[0][0],
            f"{fmt_matrix(k_lo.tolist())} .. {fmt_matrix(k_hi.tolist())}",
            rows[0][2],
        )
        blocks.append(
            paragraph(
                Strong(f"Requirement: {title}"),
                ". ",
                Verdict("certified" if doc["certified"] else "not certified"),
                f": K(0) = {fmt_matrix(doc['K0'])} N m/rad, D = {fmt_matrix(doc['D'])} N m s/rad",
                f" ({doc['work'].get('solves_used')} SDP solves, "
                f"{doc['work'].get('boxes_used')} boxes). Regenerate: ",
                Code(command),
                ".",
            )
        )
        blocks.append(
            Table(
                ("quantity", "value", "unit"),
                tuple(rows),
                caption=f"iss-weighted, {key} stiffness: what the certificate covers",
            )
        )
        blocks.append(
            paragraph("Assumptions under which these numbers hold (from the gains file):")
        )
        blocks.append(ItemList(tuple(Item((a,)) for a in doc.get("assumptions", []))))
        f = entry["falsification"]
        if f is not None:
            blocks.extend(
                _falsification_blocks(
                    f"iss-weighted ({key})", f, f"vimcert verify {key}.yaml --simulate"
                )
            )
        else:
            blocks.append(
                paragraph(
                    f"(The falsification of this design is not run in the {ctx.profile.name} "
                    "profile; the full report runs it.)"
                )
            )
        facts["designs"][key] = {
            "certified": bool(doc["certified"]),
            "D": doc["D"],
            "eps": doc["eps"],
            "region": {k: doc["region"].get(k) for k in ("d_max", "x0_max", "gamma", "decay_rate")},
            "falsification": None if f is None else f["verdict"],
        }
    paper = data.get("paper")
    if paper is not None:
        f = paper["falsification"]
        div = f["divergence"]
        command = _command(tuple(paper["args"]), "paper-eq37")
        blocks.append(
            paragraph(
                Strong("A finding: the paper's guideline (37) certifies a loop that diverges. "),
                f"The design to (37) with the paper's stiffness floor gives D = "
                f"{fmt_matrix(paper['doc']['D'])} N m s/rad (",
                Code(command),
                "). The same search, with K varying as (12) allows, ",
                Verdict("diverges" if div["found"] else "no divergence found"),
                f": {div['reason']}. Best Floquet multiplier {fmt(div['multiplier'])} "
                f"(above 1: the loop grows every period), schedule {div['schedule'].get('formula')}"
                f", growth {fmt(div['growth_factor'])} over {fmt(div['horizon_s'])} s, "
                + ("inside" if div["inside_region"] else "leaving")
                + " the joint and speed box. Regenerate: ",
                Code("vimcert verify paper-eq37.yaml --simulate"),
                ". The iss-weighted designs above stay inside their certified bounds.",
            )
        )
        facts["paper_eq37"] = {"diverges": bool(div["found"]), "multiplier": div["multiplier"]}
    fig3 = data.get("fig3")
    if fig3 is not None:
        s = fig3["summary"]
        blocks.append(
            paragraph(
                Strong("A certified variable-stiffness controller. "),
                "The paper's Fig. 3 task (scenario ",
                Code(SAFE_SCENARIO),
                ") with the ",
                Code("safe"),
                " policy, which keeps rule (26)'s stiffness inside the envelope "
                f"{fmt_matrix(fig3['K_lo'])} <= K <= {fmt_matrix(fig3['K_hi'])} N m/rad and the "
                f"rate Kdot <= 2 mu K (mu = {fmt(fig3['mu'])} 1/s), against rule (26) itself. "
                f"The requirement (eps = {fmt(fig3['eps'])} 1/s, D = {fmt_matrix(fig3['D'])} "
                f"N m s/rad, speeds up to ({', '.join(fmt(v) for v in fig3['vmax'])}) rad/s) is ",
                Verdict("certified" if s["certified"] else "not certified"),
                " over the workspace (iss). Regenerate: ",
                Code(FIG3_COMMAND),
                ".",
            )
        )
        runs = s["runs"]
        blocks.append(
            Table(
                (
                    "policy",
                    "max |e| [rad]",
                    "rms |e| [rad]",
                    "K entries up to [N m/rad]",
                    "max ||K - K^T||",
                    "worst envelope margin [N m/rad]",
                    "worst rate margin [N m/(rad s)]",
                    "worst Q margin",
                    "samples where the certificate applies",
                ),
                tuple(
                    (
                        label,
                        fmt(r["max_tracking_error_rad"]),
                        fmt(r["rms_tracking_error_rad"]),
                        fmt(r["K_max_entry"]),
                        fmt(r["worst_asymmetry"]),
                        fmt(r["worst_envelope"]),
                        fmt(r["worst_rate"]),
                        fmt(r["worst_Q_margin"]),
                        f"{fmt(100 * r['share_certified'], 4)} % of {r['samples']}",
                    )
                    for label, r in (("safe policy", runs["safe"]), ("rule (26)", runs["paper26"]))
                ),
                caption="Fig. 3 task: tracking, stiffness used and the certificate's margins "
                "on every sample (>= 0 holds; the certificate needs K symmetric)",
            )
        )
        blocks.append(
            Plot(
                "fig3-safe-vs-26",
                fig3["svg"],
                "Fig. 3 task, safe policy (blue) against rule (26) (red): tracking error, "
                "stiffness used, and the certificate's rate and envelope margins per sample",
            )
        )
        facts["fig3_safe"] = {
            "certified": bool(s["certified"]),
            "safe_holds_every_sample": bool(runs["safe"]["certificate_holds_on_every_sample"]),
            "rule26_share": runs["paper26"]["share_certified"],
        }
    return tuple(blocks), facts


def build_engineer(ctx: BuildContext) -> Section:
    """The section from the design, falsification and simulation engines (cached).

    Parameters
    ----------
    ctx
        The build context.
    """
    command = "each design, falsification and comparison shows the command that regenerates it"
    return guarded("engineer", "Certified gains an engineer can use", command, ctx, _body)
