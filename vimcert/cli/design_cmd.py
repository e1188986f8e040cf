"""`vimcert design` (synthesise certified gains) and `vimcert verify` (re-check a gains file)."""

from __future__ import annotations

from typing import Any

import click
import numpy as np
from rich.console import Console
from rich.table import Table

from vimcert.cli._common import (
    budget_option,
    emit,
    json_option,
    number,
    parse_vector,
    progress_bar,
    robot_options,
)
from vimcert.conditions import CONDITION_NAMES, names
from vimcert.conditions.iss_weighted import UNITS
from vimcert.design import (
    OBJECTIVES,
    STRUCTURES,
    DesignSpec,
    design_gains,
    save_gains,
    verify_gains,
)
from vimcert.design.requirement import Requirement
from vimcert.design.synthesis import ASSUMPTIONS, DesignResult
from vimcert.design.verify import VerifyResult
from vimcert.design.vmax import VMAX_PROBES
from vimcert.errors import InfeasibleDesign, InputError
from vimcert.inputs.numeric import (
    ALPHA,
    BOXES,
    DAMPING,
    DAMPING_FLOOR,
    DISTURBANCE,
    EPS,
    ERROR_RADIUS,
    ISS_GAIN,
    ITERATIONS,
    JOINT_POSITION,
    JOINT_SPEED,
    MARGIN,
    RATE,
    SAMPLES,
    SEED,
    SOLVES,
    STIFFNESS,
    TOLERANCE,
    WEIGHT,
)

__all__ = ["UNITS", "design", "verify"]


def _fmt_matrix(m: np.ndarray) -> str:
    m = np.asarray(m, dtype=float)
    if np.allclose(m, np.diag(np.diag(m))):
        return "diag(" + ", ".join(f"{v:.6g}" for v in np.diag(m)) + ")"
    return "[" + "; ".join(", ".join(f"{v:.6g}" for v in row) for row in m) + "]"


def _state(ws: dict[str, Any] | None) -> str:
    if not ws:
        return "-"
    return (
        "q=["
        + ", ".join(f"{v:.4g}" for v in ws["q"])
        + "], qd=["
        + ", ".join(f"{v:.4g}" for v in ws["qd"])
        + "]"
    )


def _design_human(res: DesignResult, output: str | None) -> Any:
    def human(console: Console) -> None:
        g = res.gains
        table = Table(title=f"vimcert design: {res.spec.condition} on {res.robot}")
        table.add_column("item")
        table.add_column("value")
        table.add_row("K0", _fmt_matrix(g.K0))
        table.add_row("D", _fmt_matrix(g.D))
        if g.alpha is not None:
            table.add_row("alpha", f"{g.alpha:.6g}")
        if g.eps is not None:
            table.add_row("eps (line search)" if res.spec.eps is None else "eps", f"{g.eps:.6g}")
        table.add_row("mu (Kdot <= 2 mu K)", f"{g.mu:g}")
        table.add_row("objective", f"{res.spec.objective}: {res.objective:.6g}")
        cert = res.certificate
        table.add_row(
            "certified margin",
            f"{cert.margin_lower:.6g} (required {cert.required:g}, {cert.method})",
        )
        table.add_row("worst state", _state(cert.worst_state))
        table.add_row("iterations", str(res.iterations))
        table.add_row("status", res.status)
        table.add_row("certified", "yes" if res.certified else "NO")
        if res.region is not None:
            r = res.region
            if g.theta is not None:
                table.add_row("theta [N m s/rad]", f"{g.theta:.6g}  (damping left for d)")
            table.add_row(
                "margins", f"P >= {r.c_p:g} W, Q >= {r.kappa:.4g} W + {r.theta:.4g} G^T G"
            )
            table.add_row("certified |d| bound [N m]", f"||d||_inf < {r.d_max:.4g}")
            table.add_row("certified |x(0)| bound [rad, rad/s]", f"|x(0)| <= {r.x0_max:.4g}")
            table.add_row(
                "ISS gain gamma [(rad, rad/s)/(N m)]",
                f"{r.gamma:.4g}  (limsup |x| <= gamma ||d||_inf)",
            )
            table.add_row("decay rate [1/s]", f"{r.decay_rate:.4g}  (overshoot {r.overshoot:.3g})")
            table.add_row("region set by", f"{r.binding_facet}, r_W^2 = {r.r_w2:.4g} J")
            for i, a in enumerate(ASSUMPTIONS):
                table.add_row("assumption" if i == 0 else "", a)
        if res.work:
            table.add_row(
                "work",
                f"{res.work.get('boxes_used')} boxes, {res.work.get('solves_used')} SDP solves",
            )
        if res.iss is not None:
            table.add_row("ISS gain gamma", f"{res.iss.gamma:.6g}  (limsup |x| <= gamma ||d||_inf)")
            table.add_row(
                "region",
                f"||d||_inf < {res.iss.d_max:.4g}, |x(0)| <= {res.iss.x0_max:.4g} (about q_d = box centre)",
            )
        console.print(table)
        if res.tradeoff:
            trade = Table(
                title="trade-off: damping vs certified disturbance bound (no requirement)"
            )
            for col in (
                "|d| asked [N m]",
                "D diag [N m s/rad]",
                "certified |d| [N m]",
                "gamma",
                "decay [1/s]",
            ):
                trade.add_column(col)
            for row in res.tradeoff:
                if not row.get("feasible"):
                    trade.add_row(f"{row['d_req']:g}", "infeasible", "-", "-", "-")
                    continue
                f = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
                trade.add_row(
                    f"{row['d_req']:g}",
                    ", ".join(f"{v:.4g}" for v in row["D_diag"]),
                    f(row["d_max"]),
                    f(row["gamma"]),
                    f(row["decay_rate"]),
                )
            console.print(trade)
        for finding in res.findings:
            console.print(finding)
        solvers = Table(title="final SDP: Clarabel vs SCS")
        for col in ("solver", "status", "objective", "solve time [s]", "iterations"):
            solvers.add_column(col)
        for key in ("clarabel", "scs"):
            s = res.solvers[key]
            if s is None:
                continue
            obj = "-" if s["objective"] is None else f"{s['objective']:.8g}"
            t = "-" if s["solve_time_s"] is None else f"{s['solve_time_s']:.4g}"
            solvers.add_row(s["solver"], s["status"], obj, t, str(s["iterations"]))
        console.print(solvers)
        name = "eps" if res.gains.eps is not None else "alpha"
        search = Table(title=f"{name} search (SDP on the initial samples)")
        search.add_column(name)
        search.add_column("objective")
        for row in res.table:
            obj = row["objective"]
            mark = "  <- chosen" if row[name] == res.parameter else ""
            if "kappa" in row:
                mark = f"  (kappa {row['kappa']:.4g})" + mark
            search.add_row(
                f"{row[name]:.5g}", ("infeasible" if obj is None else f"{obj:.6g}") + mark
            )
        console.print(search)
        for note in res.notes:
            console.print(f"note: {note}")
        if output:
            console.print(f"gains written to {output}")

    return human


@click.command()
@robot_options
@click.option(
    "--condition",
    type=click.Choice(list(names(designable=True))),
    default="iss-weighted",
    show_default=True,
    help="Condition to certify.",
)
@click.option(
    "--structure",
    type=click.Choice(list(STRUCTURES)),
    default="diagonal",
    show_default=True,
    help="Gain matrix structure.",
)
@click.option(
    "--objective",
    type=click.Choice(list(OBJECTIVES)),
    default="trace",
    show_default=True,
    help="What 'minimal' means.",
)
@click.option(
    "--weight",
    type=number(WEIGHT),
    default=1.0,
    show_default=True,
    help="Weight w of D in the objective.",
)
@click.option(
    "--k-min",
    default="1.0",
    show_default=True,
    help="Stiffness floor (paper) / envelope lower end (iss): scalar or list.",
)
@click.option(
    "--k-max",
    default=None,
    help="Stiffness cap (paper) / envelope upper end (iss): scalar or list.",
)
@click.option(
    "--damping-min",
    "d_min",
    type=number(DAMPING_FLOOR),
    default=0.0,
    show_default=True,
    help="Damping floor: D >= d I [N m s/rad].",
)
@click.option(
    "--damping-max",
    "damping_max",
    type=number(DAMPING),
    default=None,
    help="Damping cap [N m s/rad].",
)
@click.option(
    "--d-max",
    "disturbance",
    type=number(DISTURBANCE),
    default=None,
    help="Requirement: certify joint-torque disturbances ||d||_inf < this [N m] (iss-weighted).",
)
@click.option(
    "--x0-max",
    type=number(ERROR_RADIUS),
    default=None,
    help="Requirement: initial error |x(0)| [rad, rad/s].",
)
@click.option(
    "--gamma-max", type=number(ISS_GAIN), default=None, help="Requirement: largest ISS gain."
)
@click.option(
    "--decay-min", type=number(EPS), default=None, help="Requirement: smallest decay rate [1/s]."
)
@click.option(
    "--max-boxes",
    type=number(BOXES),
    default=4_000_000,
    show_default=True,
    help="Work budget: boxes bounded by all certified checks together.",
)
@click.option(
    "--max-solves",
    type=number(SOLVES),
    default=400,
    show_default=True,
    help="Work budget: SDP solves.",
)
@click.option(
    "--kdot-max",
    "mu",
    type=number(RATE),
    default=0.0,
    show_default=True,
    help="Stiffness growth rate mu: Kdot <= 2 mu K (caps alpha <= 1/(1+2mu)).",
)
@click.option(
    "--alpha",
    type=number(ALPHA),
    default=None,
    help="Fix alpha (paper conditions); default: grid search.",
)
@click.option("--eps", type=number(EPS), default=None, help="Fix eps (iss); default: line search.")
@click.option(
    "--margin",
    type=number(MARGIN),
    default=0.01,
    show_default=True,
    help="iss margin c: P >= cI, Q >= cI.",
)
@click.option(
    "--tol",
    type=number(TOLERANCE),
    default=1e-3,
    show_default=True,
    help="Relative tolerance of the certified enclosures.",
)
@budget_option("Wall-clock guard of the whole design [s] (the budget proper counts work).")
@click.option(
    "--max-iterations",
    type=number(ITERATIONS),
    default=12,
    show_default=True,
    help="Counterexample-guided iterations.",
)
@click.option(
    "--samples", type=number(SAMPLES), default=None, help="Initial sampled configurations."
)
@click.option("--seed", type=number(SEED), default=0, show_default=True, help="Sampling seed.")
@click.option(
    "-o",
    "--output",
    default=None,
    help="Write the gains file here (YAML; JSON if it ends in .json).",
)
@click.option(
    "--simulate",
    is_flag=True,
    help="Cross-check a certified design by worst-case simulation (see verify --simulate).",
)
@json_option
def design(
    robot_name: str | None,
    urdf_path: str | None,
    q_min: str | None,
    q_max: str | None,
    vmax: str | None,
    condition: str,
    structure: str,
    objective: str,
    weight: float,
    k_min: str,
    k_max: str | None,
    d_min: float,
    damping_max: float | None,
    disturbance: float | None,
    x0_max: float | None,
    gamma_max: float | None,
    decay_min: float | None,
    max_boxes: int,
    max_solves: int,
    mu: float,
    alpha: float | None,
    eps: float | None,
    margin: float,
    tol: float,
    budget_s: float,
    max_iterations: int,
    samples: int | None,
    seed: int,
    output: str | None,
    as_json: bool,
    simulate: bool = False,
) -> None:
    """Synthesise minimal gains that a condition certifies over the workspace.

    Exits 0 when the design is certified, 1 when it is not (or is infeasible).
    """
    k_lo = parse_vector(k_min, "--k-min", positive=True, rng=STIFFNESS)
    k_hi = parse_vector(k_max, "--k-max", positive=True, rng=STIFFNESS)
    assert k_lo is not None
    spec = DesignSpec(
        condition=condition,
        structure=structure,
        objective=objective,
        weight=weight,
        k_min=tuple(k_lo),
        k_max=None if k_hi is None else tuple(k_hi),
        d_min=d_min,
        d_max=damping_max,
        mu=mu,
        alpha=alpha,
        eps=eps,
        margin=margin,
        tol=tol,
        budget_s=budget_s,
        max_iterations=max_iterations,
        samples=samples,
        seed=seed,
        requirement=Requirement(
            d_max=disturbance, x0_max=x0_max, gamma_max=gamma_max, decay_min=decay_min
        ),
        max_boxes=max_boxes,
        max_solves=max_solves,
    )
    try:
        res = _run_design(spec, robot_name, urdf_path, q_min, q_max, vmax, as_json)
    except InfeasibleDesign as exc:
        if not as_json:
            raise  # one line on stderr (binding constraint; best alternative), exit 1
        message = " ".join(exc.message.split())
        doc = {
            "status": "infeasible",
            "certified": False,
            "condition": spec.condition,
            "binding": exc.binding,
            "suggestion": exc.suggestion,
            "requirement": spec.requirement.to_dict(),
            # The same error document every command gives with --json, inside the richer one.
            "error": {"kind": "infeasible_design", "message": message},
        }
        click.echo(f"vimcert: error: {message}", err=True)
        emit(doc, False, as_json, lambda console: None)
        return
    _finish(res, output, urdf_path, robot_name, as_json, simulate)


def _run_design(
    spec: DesignSpec,
    robot_name: str | None,
    urdf_path: str | None,
    q_min: str | None,
    q_max: str | None,
    vmax: str | None,
    as_json: bool,
) -> DesignResult:
    with progress_bar(not as_json) as progress:
        return design_gains(
            spec,
            robot=robot_name,
            urdf=urdf_path,
            q_min=parse_vector(q_min, "--q-min", rng=JOINT_POSITION),
            q_max=parse_vector(q_max, "--q-max", rng=JOINT_POSITION),
            vmax=parse_vector(vmax, "--vmax", positive=True, rng=JOINT_SPEED),
            progress=progress,
        )


def _finish(
    res: DesignResult,
    output: str | None,
    urdf_path: str | None,
    robot_name: str | None,
    as_json: bool,
    simulate: bool,
) -> None:
    doc = res.gains_document(
        robot_key="urdf" if urdf_path else "robot", robot_value=urdf_path or robot_name or res.robot
    )
    if output:
        try:
            save_gains(output, doc, as_json=output.endswith(".json"))
        except OSError as exc:
            raise InputError(f"cannot write {output}: {exc.strerror or exc}") from exc
    payload, ok, human = (
        {**doc, "history": res.history, "wall_s": res.wall_s},
        res.certified,
        _design_human(res, output),
    )
    if simulate and res.certified:
        from vimcert.crosscheck.summary import with_simulation
        from vimcert.design.gainsfile import gains_from_dict

        payload, ok, human = with_simulation(gains_from_dict(doc), payload, ok, human)
    emit(payload, ok, as_json, human)


def _verify_human(res: VerifyResult) -> Any:
    def human(console: Console) -> None:
        table = Table(title=f"vimcert verify: {res.source or ''} on {res.robot}")
        for col in (
            "condition",
            "verdict",
            "certified margin",
            "worst state",
            "certified vmax range",
        ):
            table.add_column(col)
        for c in res.checks:
            cert = c.certificate
            verdict = "certified" if c.ok else "FAILS"
            vr = "-"
            if c.vmax is not None:
                top = c.vmax.certified_vmax
                none = "none" + (" within the budget" if c.vmax.refuted_by == "budget" else "")
                vr = (
                    "every vmax"
                    if top == float("inf")
                    else (none if top == 0 else f"vmax <= {top:.4g} rad/s")
                )
            table.add_row(
                c.condition,
                verdict,
                f"{cert.margin_lower:.5g} (need {cert.required:g})",
                _state(cert.worst_state),
                vr,
            )
        console.print(table)
        for c in res.checks:
            if c.region is not None:
                r = c.region
                console.print(
                    f"{c.condition} region (about q_d): ||d||_inf < {r['d_max']:.4g} N m, "
                    f"|x(0)| <= {r['x0_max']:.4g} [rad, rad/s], gamma {r['gamma']:.4g} "
                    f"[(rad, rad/s)/(N m)], decay rate {r['decay_rate']:.4g} 1/s"
                )
            for note in c.notes:
                console.print(f"note ({c.condition}): {note}")
        for c in res.failed:
            console.print(f"{c.condition} fails; worst state {_state(c.certificate.worst_state)}")

    return human


@click.command()
@click.argument("gains_file", type=click.Path(dir_okay=False))
@click.option(
    "--condition",
    "conditions",
    multiple=True,
    type=click.Choice(list(CONDITION_NAMES)),
    help="Check these conditions (default: the file's).",
)
@click.option(
    "--tol",
    type=number(TOLERANCE),
    default=1e-3,
    show_default=True,
    help="Relative tolerance of the certified enclosures.",
)
@budget_option("Wall-clock budget of the whole check, all conditions and bisections [s].")
@click.option("--no-bisect", is_flag=True, help="Skip the vmax-range bisection.")
@click.option(
    "--simulate",
    is_flag=True,
    help="Also falsify the certificate by worst-case simulation inside its assumptions.",
)
@click.option(
    "--vmax-probes",
    type=click.IntRange(1, 1000),
    default=VMAX_PROBES,
    show_default=True,
    help="Work budget of each vmax bisection: certified probes (the range stops on this count).",
)
@click.option(
    "--vmax-boxes",
    type=click.IntRange(1, 10**9),
    default=None,
    help="Work budget of each vmax bisection in boxes, over all its probes [default: 2000 "
    "per probe].",
)
@json_option
def verify(
    gains_file: str,
    conditions: tuple[str, ...],
    tol: float,
    budget_s: float,
    no_bisect: bool,
    as_json: bool,
    simulate: bool = False,
    vmax_probes: int = VMAX_PROBES,
    vmax_boxes: int | None = None,
) -> None:
    """Re-check a gains file over its workspace; exit 1 if a certificate fails.

    Always reports the largest uniform speed bound each condition certifies (bisection).
    """
    with progress_bar(not as_json) as progress:
        res = verify_gains(
            gains_file,
            conditions=list(conditions) or None,
            tol=tol,
            budget_s=budget_s,
            bisect=not no_bisect,
            progress=progress,
            vmax_probes=vmax_probes,
            vmax_boxes=vmax_boxes,
        )
        doc, ok, human = res.to_dict(), res.ok, _verify_human(res)
        if simulate:
            from vimcert.crosscheck.summary import with_simulation

            doc, ok, human = with_simulation(gains_file, doc, ok, human, progress)
    emit(doc, ok, as_json, human)
