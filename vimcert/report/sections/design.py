"""Gain design: every designable condition side by side, and the declared gains checked.

For each robot of the derivation's ``design`` report entry (``{"gains": {robot: file}}``,
limited to the profile's design robots): the minimal damping each condition needs with the
gains file's stiffness as the floor (:func:`vimcert.design.design_gains`), and the certified
vmax range of the file's own gains under each condition (:func:`vimcert.design.verify_gains`
on the shipped example files).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

from vimcert.conditions.registry import condition_class
from vimcert.conditions.registry import names as condition_names
from vimcert.design import DesignSpec, design_gains, load_gains, verify_gains
from vimcert.design.context import gains_context
from vimcert.errors import InputError, VimcertError
from vimcert.report.context import BuildContext
from vimcert.report.jobs import Job
from vimcert.report.model import (
    Block,
    Code,
    Item,
    ItemList,
    Section,
    Strong,
    Table,
    Tex,
    Verdict,
    paragraph,
)
from vimcert.report.sections._guard import guarded
from vimcert.report.sections.formatting import fmt, fmt_matrix
from vimcert.report.shipped import example_path

__all__ = [
    "CONDITIONS",
    "build_design",
    "design_command",
    "design_gains_files",
    "design_jobs",
    "verify_command",
    "verify_names",
]

#: The conditions designed on their own floors (the requirement-driven ones need a requirement).
CONDITIONS = condition_names(designable=True, requirement_driven=False)
DEPENDS: list[str] = ["design", "conditions", "bounds", "dynamics", "robot"]
#: The design searches that are not decided (the budget ran out) get this word, never "fails".
NOT_DECIDED = "not decided"


def _csv(values: Any) -> str:
    return ",".join(fmt(float(v), 6) for v in np.atleast_1d(values))


def design_command(robot: str, spec: Any, vmax: list[float]) -> str:
    """The ``vimcert design`` command that runs exactly ``spec`` (so it regenerates the row)."""
    parts = [
        f"vimcert design --robot {robot} --condition {spec.condition}",
        f"--vmax {_csv(vmax)} --k-min {_csv(spec.k_min)}",
    ]
    if spec.alpha is not None:
        parts.append(f"--alpha {fmt(spec.alpha, 6)}")
    parts.append(f"--kdot-max {fmt(spec.mu, 6)} --objective {spec.objective}")
    parts.append(f"--tol {fmt(spec.tol, 6)} --budget {fmt(spec.budget_s, 6)}")
    parts.append(f"--max-boxes {spec.max_boxes}")
    return " ".join(parts)


def verify_command(gains: str, budget: float, boxes: int | None) -> str:
    """The ``vimcert verify`` command of a shipped gains file."""
    work = "" if boxes is None else f" --vmax-boxes {boxes}"
    return f"vimcert verify examples/{gains} --budget {fmt(budget, 6)}{work}"


def design_gains_files(ctx: BuildContext) -> dict[str, str]:
    """Robot -> shipped gains file, as declared, for the robots this profile designs."""
    declared = ctx.spec.section("design").get("gains") or {}
    return {r: str(declared[r]) for r in ctx.profile.design_robots if r in declared}


def _design_row(
    robot: str, condition: str, gains: Any, vmax: list[float], budget: float, boxes: int
) -> dict[str, Any]:
    """The minimal design for ``condition`` with the paper's stiffness as the floor."""
    k0 = np.asarray(gains.K0, dtype=float)
    spec = DesignSpec(
        condition,
        alpha=float(gains.alpha)
        if condition_class(condition).parameter == "alpha" and gains.alpha
        else None,
        k_min=tuple(float(v) for v in np.diag(k0)),
        mu=float(gains.mu or 0.0),
        tol=1e-3,
        budget_s=budget,
        max_boxes=boxes,
    )
    command = design_command(robot, spec, vmax)
    try:
        result = design_gains(spec, robot=robot, vmax=vmax)
    except InputError:
        raise
    except VimcertError as exc:
        return {
            "condition": condition,
            "status": "failed",
            "message": exc.message,
            "command": command,
        }
    doc = result.to_dict()
    return {
        "condition": condition,
        "status": result.status,
        "certified": bool(result.certified),
        "parameter": float(result.parameter),
        "K0": np.asarray(result.gains.K0).tolist(),
        "D": np.asarray(result.gains.D).tolist(),
        "objective": float(result.objective),
        "objective_kind": spec.objective,
        "iterations": int(result.iterations),
        "degenerate": result.degenerate,
        "notes": list(doc.get("notes", [])),
        "command": command,
    }


def verify_names(gains_file: Any) -> list[str]:
    """The conditions ``vimcert verify`` checks for a file: the file's conditions with their
    companions (empty when the file names none; then one verify job checks them all)."""
    names = list(gains_file.conditions or ())
    for name in list(names):
        names += [c for c in condition_class(name).companions if c not in names]
    return names


def _verify(ctx: BuildContext, robot: str, gains: str, cond: str | None) -> dict[str, Any]:
    """The certified checks (of ``cond`` only, when given) of the shipped gains file."""
    path = example_path(gains)
    gains_file = load_gains(str(path))
    # Work (boxes per check, probes per bisection) decides; the budget is the guard.
    budget = ctx.profile.bounds_budget_s
    vmax_boxes = ctx.profile.vmax_boxes_for(robot)
    verified = verify_gains(
        str(path),
        conditions=None if cond is None else [cond],
        budget_s=budget,
        vmax_boxes=vmax_boxes,
    )
    return {
        "file": f"examples/{path.name}",
        "file_has_vmax": "v_max" in gains_file.workspace or "vmax" in gains_file.workspace,
        "workspace": verified.workspace,
        "verify_command": verify_command(gains, budget, vmax_boxes),
        "checks": [c.to_dict() for c in verified.checks],
    }


def _design_one(ctx: BuildContext, robot: str, gains: str, cond: str) -> dict[str, Any]:
    """The minimal design for ``cond`` over the gains file's workspace."""
    if f"{robot}:{cond}" in ctx.profile.design_skip:
        return {
            "condition": cond,
            "status": "not run",
            "message": f"not run in the {ctx.profile.name} profile (too slow for a report "
            f"build); run it with the command beside it",
            "command": f"vimcert design --robot {robot} --condition {cond}",
        }
    gains_file = load_gains(str(example_path(gains)))
    # the workspace verify_gains certifies over (its v_max), without running the checks
    workspace = gains_context(gains_file).ws.to_dict()
    vmax = [float(v) for v in np.atleast_1d(workspace["v_max"])]
    budget = ctx.profile.bounds_budget_s
    return _design_row(robot, cond, gains_file.gains, vmax, budget, ctx.profile.boxes_for(robot))


def _robot_inputs(ctx: BuildContext, robot: str, gains: str) -> dict[str, Any]:
    return {"profile": ctx.profile.to_dict(), "robot": robot, "gains": gains}


def design_jobs(ctx: BuildContext) -> list[Job]:
    """Per robot: the verification of its gains file, and one design per condition."""
    jobs: list[Job] = []
    for robot, gains in design_gains_files(ctx).items():
        depends: tuple[str | Path, ...] = (*DEPENDS, example_path(gains))
        heavy = float(ctx.profile.boxes_for(robot)) / 100.0
        # one job per condition the file is verified for: they are independent checks
        names: list[str | None] = [*verify_names(load_gains(str(example_path(gains))))]
        for cond in names or [None]:
            jobs.append(
                Job(
                    "design",
                    "design-verify" if cond is None else f"design-verify-{cond}",
                    {**_robot_inputs(ctx, robot, gains), "verify": cond},
                    depends,
                    functools.partial(_verify, ctx, robot, gains, cond),
                    weight=2.0 * heavy,
                )
            )
        for cond in CONDITIONS:
            jobs.append(
                Job(
                    "design",
                    f"design-{cond}",
                    {**_robot_inputs(ctx, robot, gains), "condition": cond},
                    depends,
                    functools.partial(_design_one, ctx, robot, gains, cond),
                    weight=heavy,
                )
            )
    return jobs


def _compute(ctx: BuildContext) -> dict[str, Any]:
    """Per robot: the verification and the designs, from the jobs (cached)."""
    out: dict[str, Any] = {}
    jobs = design_jobs(ctx)
    for robot in design_gains_files(ctx):
        mine = [j for j in jobs if j.inputs["robot"] == robot]
        verifies = [j.get(ctx.cache) for j in mine if j.name.startswith("design-verify")]
        entry = {**verifies[0], "checks": [c for v in verifies for c in v["checks"]]}
        entry["designs"] = [j.get(ctx.cache) for j in mine if "condition" in j.inputs]
        out[robot] = entry
    return out


def _check_word(check: dict[str, Any]) -> str:
    if check.get("ok"):
        return "certified"
    # "fails" needs a state that violates it; a check that ran out of work is not decided
    worst, required = check.get("worst_margin"), check.get("required") or 0.0
    if worst is not None and float(worst) < float(required):
        return "fails"
    return NOT_DECIDED


def _design_word(d: dict[str, Any]) -> str:
    if d["status"] == "not run":
        return "not run"
    if d["status"] == "failed":
        return "failed"
    if d.get("certified"):
        return "certified"
    if d["status"] == "budget":
        return NOT_DECIDED
    return str(d["status"])


def _objective_text(condition: str, kind: str) -> str:
    """What the design minimised (the iss design keeps K(0) at its floor: only D is designed)."""
    if not condition_class(condition).designs_stiffness or kind == "damping-only":
        return "trace D (K(0) fixed at the floor)"
    return {"trace": "trace K(0) + trace D", "lambda-max": "lambda_max(K(0)) + lambda_max(D)"}.get(
        kind, kind
    )


def _section_content(data: dict[str, Any]) -> tuple[tuple[Block, ...], dict[str, Any]]:
    """The section's blocks in reading order, and its facts.

    Long on purpose: it is the section's text in reading order (one entry per paragraph,
    table and plot, computing nothing), which reads best as one piece.
    """
    blocks: list[Block] = [
        paragraph(
            "Each condition is checked over the whole joint box by rigorous enclosures ",
            "(counterexample-guided: solve on samples, certify, add the worst state, repeat). ",
            "paper-eq37 and paper-eq34 are the paper's sufficient conditions (37) and (34); ",
            "iss is the corrected certificate of Section 4, with its decay parameter ",
            Tex(r"\epsilon"),
            " [1/s]: the certificate asks ",
            Tex(r"D - \epsilon H - \frac{1}{2} \dot{H} \succ 0"),
            " and ",
            Tex(r"\epsilon K - \frac{1}{2} \dot{K} \succ 0"),
            ". Stiffness K(0) is in N m/rad, damping D in N m s/rad, speeds in rad/s. "
            "A check whose budget ran out before it decided is shown as ",
            Verdict(NOT_DECIDED),
            ", never as a failure.",
        )
    ]
    facts: dict[str, Any] = {}
    for robot, run in data.items():
        ws = run["workspace"]
        vmax_text = _csv(ws.get("v_max", []))
        source = (
            "from the file"
            if run.get("file_has_vmax")
            else "the robot's joint speed limits (the file sets none)"
        )
        blocks.append(
            paragraph(
                "Robot ",
                Code(robot),
                ": the paper's gains from ",
                Code(run["file"]),
                f"; workspace speed bound vmax = ({vmax_text}) rad/s, {source}.",
            )
        )
        rows = []
        for check in run["checks"]:
            vr = check.get("vmax_range") or {}
            rows.append(
                (
                    Code(check["condition"]),
                    Verdict(_check_word(check)),
                    fmt(vr.get("certified_vmax")),
                    f"{fmt(vr.get('refuted_vmax'))} ({vr.get('refuted_by', '-')}"
                    + (", wall-clock guard fired)" if vr.get("guard_hit") else ")"),
                )
            )
        blocks.append(
            Table(
                (
                    "condition",
                    "at the workspace's vmax",
                    "largest certified vmax [rad/s]",
                    "refuted from vmax [rad/s] (by)",
                ),
                tuple(rows),
                caption=f"{robot}: certified speed range of the paper's own gains "
                f"(regenerate: {run.get('verify_command', 'vimcert verify ' + run['file'])})",
            )
        )
        drows = []
        commands = []
        for d in run["designs"]:
            word = _design_word(d)
            commands.append(Item((Code(d["condition"]), ": ", Code(d.get("command", "")))))
            if word != "certified":
                reason = d.get("message") or "the budget ran out before the certificate was proved"
                drows.append((Code(d["condition"]), Verdict(word), reason, "-", "-", "-"))
                continue
            # The design parameter from the condition's registry entry: eps [1/s] or alpha [-].
            is_eps = condition_class(d["condition"]).parameter == "eps"
            param = r"\epsilon" if is_eps else r"\alpha"
            unit = " 1/s" if is_eps else ""
            kind = d.get("objective_kind", "trace")
            degenerate = d.get("degenerate")
            drows.append(
                (
                    Code(d["condition"]),
                    # proved, but a decay too slow to sell (vimcert.design.degenerate)
                    Verdict(word if not degenerate else "certified, degenerate"),
                    (Tex(f"{param} = {fmt(d['parameter'])}"), unit),
                    fmt_matrix(d["K0"]),
                    fmt_matrix(d["D"]),
                    f"{fmt(d['objective'])} = {_objective_text(d['condition'], kind)} "
                    f"({d['iterations']} iterations)",
                )
            )
        blocks.append(
            Table(
                (
                    "condition",
                    "status",
                    "parameter",
                    "K(0) [N m/rad]",
                    "D [N m s/rad]",
                    "objective (minimised)",
                ),
                tuple(drows),
                caption=f"{robot}: minimal gains per condition, the paper's stiffness as floor",
            )
        )
        slow = [d for d in run["designs"] if _design_word(d) == "certified" and d.get("degenerate")]
        for d in slow:
            blocks.append(
                paragraph(
                    Code(d["condition"]),
                    f" is degenerate: {d['degenerate']['reason']}. Its stability is proved; "
                    "its decay is too slow to be a useful guarantee.",
                )
            )
        blocks.append(paragraph(f"Each row of the {robot} table is regenerated by:"))
        blocks.append(ItemList(tuple(commands)))
        tiny = [
            d
            for d in run["designs"]
            if _design_word(d) == "certified"
            and condition_class(d["condition"]).finding is not None  # the paper conditions
            and max(abs(float(x)) for x in np.diag(np.asarray(d["D"]))) < 1e-3
        ]
        if tiny:
            names = " and ".join(d["condition"] for d in tiny)
            smallest = min(max(abs(float(x)) for x in np.diag(np.asarray(d["D"]))) for d in tiny)
            blocks.append(
                paragraph(
                    Strong("A striking finding"),
                    f": for {robot}, the paper's conditions {names} are certified with damping "
                    f"as small as {fmt(smallest)} N m s/rad (D of about 1e-6, practically none). "
                    "The paper's conditions can be met by the stiffness alone, while Section 3 "
                    "tests whether meeting the paper's hypotheses makes the loop stable at all. "
                    "The corrected certificate (iss) asks for real damping.",
                )
            )
        notes = sorted({n for d in run["designs"] for n in d.get("notes", [])})
        if notes:
            blocks.append(ItemList(tuple(Item((Code(robot), ": ", n)) for n in notes)))
        facts[robot] = {
            "vmax": {
                c["condition"]: (c.get("vmax_range") or {}).get("certified_vmax")
                for c in run["checks"]
            },
            "workspace_vmax": ws.get("v_max"),
            "certified_at_file_vmax": {c["condition"]: bool(c.get("ok")) for c in run["checks"]},
            "designs": {d["condition"]: _design_word(d) for d in run["designs"]},
            "design_D": {
                d["condition"]: d.get("D") for d in run["designs"] if _design_word(d) == "certified"
            },
        }
    facts["seeds"] = {"design samples": 0}
    return tuple(blocks), facts


def build_design(ctx: BuildContext) -> Section:
    """Section 5 from the design and verify engines (cached).

    Parameters
    ----------
    ctx
        The build context.
    """

    def body(c: BuildContext) -> tuple[tuple[Block, ...], dict[str, Any]]:
        # The example gain files are among each job's sources: an edited file is re-verified.
        return _section_content(_compute(c))

    command = "each table caption and design row shows the command that regenerates it"
    return guarded("design", "Gain design", command, ctx, body)
