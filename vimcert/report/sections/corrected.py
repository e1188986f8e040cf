"""The corrected certificate: its verified steps and what it asks of the hardware.

The derivation's ``corrected`` report entry names the certificate's derivation (default: the
derivation itself), a robot and a shipped gains file. The steps come from the proof
kernel's audit of that derivation (not repeated when it is the report's own). The physical
reading is computed for that robot and gains: Q >= cI needs D - eps H - 1/2 Hdot > 0, so
eps < (lambda_min(D) - 1/2 zeta vbar) / lambda_max(H), and eps K - 1/2 Kdot > 0, so the
stiffness may grow no faster than Kdot <= 2 mu K with mu < eps. zeta and lambda_max(H)
are upper bounds from :func:`vimcert.bounds.workspace.driver.workspace_bounds` (the table says whether the
enclosure certified them within the profile's budget).
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np

from vimcert.bounds.workspace.driver import workspace_bounds
from vimcert.design import load_gains
from vimcert.dynamics import build_dynamics
from vimcert.proof.loader import resolve
from vimcert.report.context import BuildContext
from vimcert.report.jobs import Job
from vimcert.report.model import (
    Block,
    Heading,
    Section,
    Strong,
    Table,
    Tex,
    Verdict,
    paragraph,
)
from vimcert.report.sections._guard import guarded
from vimcert.report.sections.formatting import fmt
from vimcert.report.sections.step_display import premise_list, step_blocks
from vimcert.report.sections.steps import audit_job, run_audit
from vimcert.report.shipped import example_path
from vimcert.report.spec import load_spec
from vimcert.robot import Workspace, load_robot

__all__ = ["build_corrected", "corrected_jobs", "physical_requirements"]

DEPENDS: list[str | Path] = ["bounds", "dynamics", "robot"]


def _csv(values: Any) -> str:
    return ",".join(f"{float(v):.6g}" for v in np.atleast_1d(values))


def physical_requirements(ctx: BuildContext, robot_name: str, gains: str) -> dict[str, Any]:
    """eps and stiffness-rate limits of the corrected certificate for ``robot_name`` with the
    shipped gains file ``gains``."""
    gains_file = load_gains(str(example_path(gains)))
    robot = load_robot(name=gains_file.robot or robot_name)
    workspace = gains_file.workspace
    ws = Workspace.from_robot(
        robot,
        q_min=workspace.get("q_min"),
        q_max=workspace.get("q_max"),
        vmax=workspace.get("v_max", workspace.get("vmax")),
    )
    dyn = build_dynamics(robot)
    boxes = ctx.profile.boxes_for(robot_name)
    wb = workspace_bounds(dyn, ws, tol=0.01, budget_s=ctx.profile.bounds_budget_s, max_boxes=boxes)
    zeta, h_max = float(wb.zeta.upper), float(wb.H_eig_max.upper)
    method = (
        "certified" if (wb.zeta.certified and wb.H_eig_max.certified) else "bounded (not certified)"
    )
    D = np.asarray(gains_file.gains.D, dtype=float)
    d_min = float(np.linalg.eigvalsh(0.5 * (D + D.T))[0])
    vbar = float(np.linalg.norm(ws.v_max))
    from vimcert.conditions.blocks import iss_eps_limit

    damping_margin, eps_max = iss_eps_limit(d_min, 0.5 * zeta * vbar, h_max)
    return {
        "robot": robot.name,
        "gains_file": f"examples/{gains}",
        "lambda_min_D": d_min,
        "zeta": zeta,
        "vbar": vbar,
        "half_Hdot_bound": 0.5 * zeta * vbar,
        "damping_margin": damping_margin,
        "lambda_max_H": h_max,
        "eps_max": eps_max,
        "mu_max": eps_max,
        "method": method,
        "bounds_command": (
            f"vimcert bounds --robot {robot.name} --q-min {_csv(ws.q_min)} --q-max "
            f"{_csv(ws.q_max)} --vmax {_csv(ws.v_max)} --tol 0.01 --budget "
            f"{ctx.profile.bounds_budget_s:g} --max-boxes {boxes}"
        ),
        "feasible": bool(damping_margin > 0 and math.isfinite(eps_max)),
    }


def _target(ctx: BuildContext) -> tuple[str, str, str]:
    entry = ctx.spec.section("corrected")
    derivation = str(entry.get("derivation") or ctx.derivation)
    return derivation, str(entry.get("robot", "")), str(entry.get("gains", ""))


def _physical_job(ctx: BuildContext) -> Job:
    _, robot, gains = _target(ctx)
    return Job(
        "corrected",
        "corrected-physical",
        {"profile": ctx.profile.to_dict(), "robot": robot, "gains": gains},
        (*DEPENDS, example_path(gains)),
        functools.partial(physical_requirements, ctx, robot, gains),
        weight=3.0,
    )


def corrected_jobs(ctx: BuildContext) -> list[Job]:
    """The certificate's audit (when it is another derivation) and its physical reading."""
    derivation, _, _ = _target(ctx)
    jobs = [_physical_job(ctx)]
    if derivation not in (ctx.derivation, ctx.spec.name):
        jobs.insert(0, audit_job(ctx, derivation, "corrected"))
    return jobs


def _section_content(ctx: BuildContext) -> tuple[tuple[Block, ...], dict[str, Any]]:
    """The section's blocks in reading order, and its facts."""
    derivation, _, _ = _target(ctx)
    own = derivation in (ctx.derivation, ctx.spec.name)
    result = run_audit(ctx, None if own else derivation)
    blocks: list[Block] = [
        paragraph(
            "The corrected certificate (Kronander-Billard style, extended to H(q), Hdot and d) ",
            "for the closed loop H e'' + D e' + K(t) e = d uses the cross-term Lyapunov function ",
            "V = 1/2 x^T P x with x = (e, e')."
            + (
                " Its steps are shown in the steps section."
                if own
                else f" The kernel audited every step of {derivation}:"
            ),
        )
    ]
    spec = ctx.spec if own else load_spec(Path(resolve(derivation)), ctx.cache)
    if spec.ranges:
        blocks.append(paragraph("Scalars: ", "; ".join(spec.ranges), "."))
    for thm in result.theorems:
        blocks.append(Heading(f"corrected-{thm.id}", thm.title or thm.id))
        blocks.append(paragraph(Strong("Verdict"), ": ", Verdict(thm.verdict), "."))
        if not own:
            # the theorem stated formally: its dynamics, every hypothesis, its claim
            blocks.extend(premise_list(spec, thm))
    if not own:
        for step in result.steps:
            blocks.extend(step_blocks(step))
    req = _physical_job(ctx).get(ctx.cache)
    blocks.append(
        paragraph(
            "What it requires physically. Q >= cI asks for two things. Damping, not stiffness, ",
            "must dominate half the inertia rate: ",
            Tex(r"D - \epsilon H - \frac{1}{2} \dot{H} \succ 0"),
            ", so eps < (lambda_min(D) - 1/2 sup||Hdot||) / lambda_max(H). And the stiffness may ",
            "grow only slowly: ",
            Tex(r"\epsilon K - \frac{1}{2} \dot{K} \succ 0"),
            f", i.e. Kdot <= 2 mu K with mu < eps. For {req['robot']} and the damping D of "
            f"{req['gains_file']}:",
        )
    )
    blocks.append(
        Table(
            ("quantity", "value"),
            (
                ("gains", req["gains_file"]),
                ("lambda_min(D)", fmt(req["lambda_min_D"])),
                (f"zeta = sup ||Hdot|| / ||qdot|| ({req['method']})", fmt(req["zeta"])),
                ("vbar = max ||qdot||", fmt(req["vbar"])),
                ("1/2 zeta vbar (half the inertia rate)", fmt(req["half_Hdot_bound"])),
                ("damping margin lambda_min(D) - 1/2 zeta vbar", fmt(req["damping_margin"])),
                (f"lambda_max(H) ({req['method']})", fmt(req["lambda_max_H"])),
                ("largest eps", fmt(req["eps_max"])),
                (
                    "largest stiffness growth rate mu (Kdot <= 2 mu K)",
                    f"< {fmt(req['mu_max'])} 1/s",
                ),
            ),
            caption=f"The corrected certificate's physical requirements for {req['robot']} with "
            f"the D of {req['gains_file']} (zeta and lambda_max(H): "
            f"{req.get('bounds_command', 'vimcert bounds')})",
        )
    )
    facts = {
        "derivation": derivation,
        "theorem_verdicts": {t.id: t.verdict for t in result.theorems},
        "verdicts": {s.id: s.verdict for s in result.steps},
        "requirements": req,
    }
    return tuple(blocks), facts


def build_corrected(ctx: BuildContext) -> Section:
    """Section 4 from the proof kernel and the dynamics/bounds stages.

    Parameters
    ----------
    ctx
        The build context.
    """
    derivation, _, _ = _target(ctx)
    return guarded(
        "corrected",
        "The corrected certificate",
        f"vimcert derive {derivation}",
        ctx,
        _section_content,
    )
