"""Section 7, Certified gains an engineer can use: designed to a requirement, checked by simulation.

Three computations, each printed with the command that regenerates it:

* two ``iss-weighted`` designs of the paper's 2-link arm to a physical requirement (constant
  stiffness, and a variable-stiffness envelope with a rate bound), through the design API
  (:func:`vimcert.design.design_gains`) with the settings of a
  :class:`~vimcert.report.sections.design_request.DesignRequest`, which also prints the
  ``vimcert design ... -o FILE`` command that computes the same gains file;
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
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from vimcert.errors import CheckFailed, ReportInputError
from vimcert.io import dumps_json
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
from vimcert.report.sections.design_request import DesignRequest
from vimcert.report.sections.engineer_falsify import falsification, falsification_blocks
from vimcert.report.sections.formatting import fmt, fmt_matrix
from vimcert.report.svg import figure_svg
from vimcert.simulate.certified import SAFE_SCENARIO

__all__ = ["COMMON", "DESIGNS", "PAPER_TASK", "build_engineer", "engineer_jobs", "requests"]

DEPENDS: list[str] = ["design", "conditions", "crosscheck", "simulate", "bounds", "dynamics"]

#: The requirements designed to: name, words, and the design settings (names of
#: :data:`~vimcert.report.sections.design_request.FLAGS`) on the robot of the derivation's
#: ``engineer`` report entry.
DESIGNS: tuple[tuple[str, str, Mapping[str, Any]], ...] = (
    (
        "constant",
        "constant stiffness K = 30 I, |d| <= 5 N m, |x(0)| <= 0.2",
        {"k_min": 30.0, "vmax": 16.0, "disturbance": 5.0},
    ),
    (
        "variable",
        "variable stiffness 30 I <= K(t) <= 45 I, Kdot <= 2 mu K with mu = 0.5 1/s, "
        "|d| <= 2 N m, |x(0)| <= 0.2",
        {"k_min": 30.0, "k_max": 45.0, "mu": 0.5, "vmax": 16.0, "disturbance": 2.0},
    ),
)
#: Shared by every requirement: the initial-error radius [rad, rad/s], the objective, the
#: wall-clock guard [s].
COMMON: Mapping[str, Any] = {"x0_max": 0.2, "objective": "damping-only", "budget_s": 900.0}
#: The paper's own task (full profile): its Fig. 3 stiffness and 50 N at the tip, mapped to
#: the joints through the certified Jacobian bound over the whole joint box; the speed box
#: the light second link's facet needs for that load (README, "The paper's task").
PAPER_TASK: tuple[str, str, Mapping[str, Any]] = (
    "paper-task",
    "the paper's Fig. 3 load, 50 N at the tip, K = diag(180, 120) N m/rad",
    {
        "k_min": (180.0, 120.0),
        "vmax": 80.0,
        "wrench_max": (50.0, 0.0),
        "objective": "damping-only",
        "budget_s": 900.0,
    },
)
FIG3_COMMAND = (
    'python -c "from vimcert.simulate.certified import compare_fig3; '
    'print(compare_fig3(budget_s=900).summary())"'
)


def _design(request: DesignRequest, out: Path, name: str) -> dict[str, Any]:
    """Design ``request`` through the API, write its gains file to ``out``; the file's content.

    The content is what ``vimcert design ... --json -o OUT`` prints (the same gains document,
    through the same JSON encoder), without the run's wall time and history.

    Raises
    ------
    CheckFailed
        The design is not certified (the section then shows as not available).
    """
    from vimcert.design import design_gains, save_gains

    spec = request.spec()
    result = design_gains(spec, robot=request.robot, vmax=request.vmax())
    bound = request.wrench_bound(spec)
    if bound is not None:
        result = replace(result, wrench=bound)  # the gains file records it, as the CLI's
    doc = result.gains_document(robot_key="robot", robot_value=request.robot)
    save_gains(out, doc)
    if not result.certified:
        raise CheckFailed(f"{request.command(name)} did not certify (status {result.status})")
    content: dict[str, Any] = json.loads(dumps_json(doc))
    return content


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


def _declared(ctx: BuildContext) -> tuple[str, Mapping[str, Any], bool]:
    """The ``engineer`` entry: robot, the paper-condition design's settings, the Fig. 3 run."""
    entry = ctx.spec.section("engineer")
    robot = str(entry.get("robot", ""))
    if not robot:
        raise ReportInputError("report entry 'engineer': needs a robot")
    paper = entry.get("paper_design") or {}
    if not isinstance(paper, Mapping):
        raise ReportInputError(
            "report entry 'engineer': paper_design must map design settings to values"
        )
    return robot, paper, bool(entry.get("fig3", False))


def requests(ctx: BuildContext) -> dict[str, DesignRequest]:
    """Every design the section runs, by name (``paper-eq37`` when the entry declares one)."""
    robot, paper, _ = _declared(ctx)
    out = {key: DesignRequest.of(robot, settings, COMMON) for key, _, settings in DESIGNS}
    out[PAPER_TASK[0]] = DesignRequest.of(robot, PAPER_TASK[2])
    if paper:
        out["paper-eq37"] = DesignRequest.of(robot, paper)
    return out


def _requirement(ctx: BuildContext, key: str) -> dict[str, Any]:
    """One requirement's design and (when the profile runs it) its falsification."""
    full = ctx.profile.name == "full"
    with tempfile.TemporaryDirectory(prefix="vimcert-report-") as tmp:
        path = Path(tmp) / f"{key}.yaml"
        doc = _design(requests(ctx)[key], path, key)
        entry: dict[str, Any] = {"doc": doc, "falsification": None}
        if full or key == "constant":
            entry["falsification"] = falsification(path, f"iss-weighted ({key} stiffness)")
    return entry


def _paper(ctx: BuildContext) -> dict[str, Any]:
    """The design to the paper's condition and its falsification."""
    request = requests(ctx)["paper-eq37"]
    with tempfile.TemporaryDirectory(prefix="vimcert-report-") as tmp:
        path = Path(tmp) / "paper-design.yaml"
        return {
            "doc": _design(request, path, "paper-eq37"),
            "falsification": falsification(path, ""),
        }


def engineer_jobs(ctx: BuildContext) -> list[Job]:
    """One job per requirement, the paper-condition design, and the Fig. 3 comparison."""
    robot, _, fig3 = _declared(ctx)
    full = ctx.profile.name == "full"
    base = {"profile": ctx.profile.to_dict(), "robot": robot}
    deps = tuple(DEPENDS)
    designs = requests(ctx)

    def design_job(key: str, weight: float) -> Job:
        return Job(
            "engineer",
            f"engineer-{key}",
            {**base, "request": designs[key].to_dict()},
            deps,
            functools.partial(_requirement, ctx, key),
            weight=weight,
        )

    jobs = [design_job(key, 6.0) for key, _, _ in DESIGNS]
    if full:
        jobs.append(design_job(PAPER_TASK[0], 8.0))
    if full and "paper-eq37" in designs:
        jobs.append(
            Job(
                "engineer",
                "engineer-paper",
                {**base, "request": designs["paper-eq37"].to_dict()},
                deps,
                functools.partial(_paper, ctx),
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


def _region_rows(doc: dict[str, Any]) -> list[tuple[Any, ...]]:
    r = doc["region"]
    return [
        ("K_lo .. K_hi", "stiffness envelope the controller must keep", "N m/rad"),
        ("eps", fmt(doc["eps"]), "1/s"),
        ("mu (Kdot <= 2 mu K)", fmt(doc.get("mu")), "1/s"),
        ("|d| certified", f"< {fmt(r['d_max'])}", "N m (joint torque, any time)"),
        ("|x(0)| certified", f"<= {fmt(r['x0_max'])}", "rad, rad/s (x = (e, e'))"),
        ("ISS gain gamma", fmt(r["gamma"]), "(rad, rad/s) per N m"),
        *_joint_rows(r),
        *_wrench_rows(doc),
        ("decay rate", fmt(r["decay_rate"]), "1/s"),
        ("overshoot", fmt(r["overshoot"]), "-"),
        ("region set by", str(r.get("binding_facet", "-")), ""),
    ]


def _joint_rows(region: dict[str, Any]) -> list[tuple[str, str, str]]:
    """The per-joint ultimate bounds at the certified ``|d|`` (none in an older file)."""
    gp, gs = region.get("gamma_position"), region.get("gamma_speed")
    if not isinstance(gp, list) or not isinstance(gs, list):
        return []
    d = float(region["d_max"])
    return [
        ("ultimate |e_i| per joint", ", ".join(fmt(g * d) for g in gp), "rad at the certified |d|"),
        (
            "ultimate |e'_i| per joint",
            ", ".join(fmt(g * d) for g in gs),
            "rad/s at the certified |d|",
        ),
    ]


def _wrench_rows(doc: dict[str, Any]) -> list[tuple[str, str, str]]:
    """The tool wrench a design was asked to carry, as the joint torque it maps to."""
    w = doc.get("wrench")
    if not isinstance(w, dict):
        return []
    return [
        (
            f"wrench at {w['frame']}",
            f"|f| <= {fmt(w['force_max'])} N, |m| <= {fmt(w['moment_max'])} N m -> "
            f"|J^T w| <= {fmt(w['torque_max'])}",
            f"N m (through ||J_v^T|| <= {fmt(w['jv_norm'])} m over the joint box)",
        )
    ]


def _requirement_blocks(
    ctx: BuildContext, key: str, title: str, entry: dict[str, Any]
) -> tuple[list[Block], dict[str, Any]]:
    """One requirement: its design, what the certificate covers, its falsification; facts."""
    doc = entry["doc"]
    command = requests(ctx)[key].command(key)
    k_lo = np.asarray(doc.get("K_lo", doc["K0"]), dtype=float)
    k_hi = np.asarray(doc.get("K_hi", doc["K0"]), dtype=float)
    rows = _region_rows(doc)
    rows[0] = (
        rows[0][0],
        f"{fmt_matrix(k_lo.tolist())} .. {fmt_matrix(k_hi.tolist())}",
        rows[0][2],
    )
    blocks: list[Block] = [
        paragraph(
            Strong(f"Requirement: {title}"),
            ". ",
            Verdict("certified" if doc["certified"] else "not certified"),
            f": K(0) = {fmt_matrix(doc['K0'])} N m/rad, D = {fmt_matrix(doc['D'])} N m s/rad",
            f" ({doc['work'].get('solves_used')} SDP solves, "
            f"{doc['work'].get('boxes_used')} boxes). Regenerate: ",
            Code(command),
            ".",
        ),
        Table(
            ("quantity", "value", "unit"),
            tuple(rows),
            caption=f"iss-weighted, {key} stiffness: what the certificate covers",
        ),
        paragraph("Assumptions under which these numbers hold (from the gains file):"),
        ItemList(tuple(Item((a,)) for a in doc.get("assumptions", []))),
    ]
    f = entry["falsification"]
    if f is not None:
        blocks.extend(
            falsification_blocks(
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
    facts = {
        "certified": bool(doc["certified"]),
        "D": doc["D"],
        "eps": doc["eps"],
        "region": {k: doc["region"].get(k) for k in ("d_max", "x0_max", "gamma", "decay_rate")},
        "falsification": None if f is None else f["verdict"],
    }
    return blocks, facts


def _paper_finding(command: str, paper: dict[str, Any]) -> tuple[Block, dict[str, Any]]:
    """The paper-eq37 design whose loop the same search drives to divergence; facts."""
    div = paper["falsification"]["divergence"]
    block = paragraph(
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
    return block, {"diverges": bool(div["found"]), "multiplier": div["multiplier"]}


def _fig3_blocks(fig3: dict[str, Any]) -> tuple[list[Block], dict[str, Any]]:
    """The Fig. 3 task, safe policy against rule (26): verdict, margins table, plot; facts."""
    s = fig3["summary"]
    runs = s["runs"]
    blocks: list[Block] = [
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
        ),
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
        ),
        Plot(
            "fig3-safe-vs-26",
            fig3["svg"],
            "Fig. 3 task, safe policy (blue) against rule (26) (red): tracking error, "
            "stiffness used, and the certificate's rate and envelope margins per sample",
        ),
    ]
    facts = {
        "certified": bool(s["certified"]),
        "safe_holds_every_sample": bool(runs["safe"]["certificate_holds_on_every_sample"]),
        "rule26_share": runs["paper26"]["share_certified"],
    }
    return blocks, facts


def _section_content(ctx: BuildContext) -> tuple[tuple[Block, ...], dict[str, Any]]:
    """The section's blocks in reading order, and its facts."""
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
    for key, title, _ in (*DESIGNS, PAPER_TASK):
        if key not in data["designs"]:
            continue  # the paper task runs in the full profile only
        shown, facts["designs"][key] = _requirement_blocks(ctx, key, title, data["designs"][key])
        blocks.extend(shown)
    if data.get("paper") is not None:
        block, facts["paper_eq37"] = _paper_finding(
            requests(ctx)["paper-eq37"].command("paper-eq37"), data["paper"]
        )
        blocks.append(block)
    if data.get("fig3") is not None:
        shown, facts["fig3_safe"] = _fig3_blocks(data["fig3"])
        blocks.extend(shown)
    return tuple(blocks), facts


def build_engineer(ctx: BuildContext) -> Section:
    """The section from the design, falsification and simulation engines (cached).

    Parameters
    ----------
    ctx
        The build context.
    """
    command = "each design, falsification and comparison shows the command that regenerates it"
    return guarded(
        "engineer", "Certified gains an engineer can use", command, ctx, _section_content
    )
