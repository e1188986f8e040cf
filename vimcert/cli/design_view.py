"""The terminal view of a design: the gains with their units, the certified region, the search.

`vimcert design` prints it unless ``--json`` is given; it reads a
:class:`~vimcert.design.synthesis.DesignResult` and computes nothing of its own.
"""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.table import Table

from vimcert.cli._format import covered_text, matrix_text, plain, state_text
from vimcert.design.synthesis import ASSUMPTIONS, DesignResult

__all__ = ["design_human", "tradeoff_human"]


def design_human(res: DesignResult, output: str | None) -> Any:
    """The human-readable view of a design: a function that prints its table on a console.

    Long on purpose: the human-readable table, row by row, in the order it is printed.
    """

    def human(console: Console) -> None:
        """The table, printed on ``console``.

        Long on purpose: the human-readable table, row by row, in the order it is
        printed.
        """
        g = res.gains
        table = Table(title=f"vimcert design: {res.spec.condition} on {res.robot}")
        table.add_column("item")
        table.add_column("value")
        if res.chain is not None:
            locked = ", ".join(f"{n}={v:g}" for n, v in res.chain.locked)
            table.add_row("chain", f"{', '.join(res.chain.joints)} (locked, rad or m: {locked})")
        table.add_row("K0 [N m/rad]", matrix_text(g.K0))
        table.add_row("D [N m s/rad]", matrix_text(g.D))
        if g.alpha is not None:
            table.add_row("alpha", f"{g.alpha:.6g}")
        if g.eps is not None:
            label = "eps [1/s]" + (" (line search)" if res.spec.eps is None else "")
            table.add_row(label, f"{g.eps:.6g}")
        table.add_row("mu [1/s] (Kdot <= 2 mu K)", f"{g.mu:g}")
        table.add_row(
            "objective",
            f"{res.spec.objective}: {res.objective:.6g} (the certified gains' SDP; solved again "
            "by Clarabel and SCS below)",
        )
        cert = res.certificate
        table.add_row(
            "certified margin",
            f"{cert.margin_lower:.6g} (required {cert.required:g}, {cert.method}): smallest "
            "eigenvalue of the condition's matrices over the region checked",
        )
        table.add_row("region checked", covered_text(res.workspace))
        table.add_row("worst state", state_text(cert.worst_state))
        table.add_row("iterations", str(res.iterations))
        table.add_row("status", res.status)
        degenerate = res.degenerate
        table.add_row(
            "certified",
            ("yes" if res.certified else "NO")
            + ("" if degenerate is None else f" but DEGENERATE: {degenerate['reason']}"),
        )
        if res.region is not None:
            r = res.region
            if g.theta is not None:
                table.add_row("theta [N m s/rad]", f"{g.theta:.6g}  (damping left for d)")
            table.add_row(
                "margins", f"P >= {r.c_p:g} W, Q >= {r.kappa:.4g} W + {r.theta:.4g} G^T G"
            )
            table.add_row("certified |d| bound [N m]", f"||d||_inf < {r.d_max:.4g}")
            if res.wrench is not None:
                w = res.wrench
                table.add_row(
                    f"wrench at {w.frame}",
                    f"|f| <= {w.force_max:g} N, |m| <= {w.moment_max:g} N m -> |J^T w| <= "
                    f"{w.torque_max:.4g} N m (required |d|)",
                )
                table.add_row(
                    "Jacobian bound over the box",
                    f"||J_v^T|| <= {w.jv_norm:.4g} m (sampled {w.jv_sampled:.4g}), "
                    f"||J_w^T|| <= {w.jw_norm:.4g} (sampled {w.jw_sampled:.4g}); certified",
                )
            table.add_row(plain("certified |x(0)| bound [rad, rad/s]"), f"|x(0)| <= {r.x0_max:.4g}")
            table.add_row(
                "ISS gain gamma [(rad, rad/s)/(N m)]",
                f"{r.gamma:.4g}  (limsup |x| <= gamma ||d||_inf)",
            )
            at = res.spec.requirement.d_max or r.d_max
            joints = r.joint_bounds(at)
            if joints is not None:
                vec = lambda v: ", ".join(f"{x:.3g}" for x in v)  # noqa: E731
                table.add_row(
                    f"ultimate bound per joint at ||d||_inf = {at:.4g} N m",
                    f"|e_i| <= [{vec(joints['position_rad'])}] rad, |e'_i| <= "
                    f"[{vec(joints['speed_rad_s'])}] rad/s (at every time from x(0) = 0)",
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
            table.add_row("certified |d| bound [N m]", f"||d||_inf < {res.iss.d_max:.4g}")
            table.add_row(
                plain("certified |x(0)| bound [rad, rad/s]"),
                f"|x(0)| <= {res.iss.x0_max:.4g} (about q_d = box centre)",
            )
            table.add_row(
                "ISS gain gamma [(rad, rad/s)/(N m)]",
                f"{res.iss.gamma:.6g}  (limsup |x| <= gamma ||d||_inf)",
            )
            d = res.spec.requirement.d_max or res.iss.d_max
            table.add_row(
                f"ultimate bound per joint at ||d||_inf = {d:.4g} N m",
                f"|e_i| <= {res.iss.gamma * d:.3g} rad, |e'_i| <= {res.iss.gamma * d:.3g} rad/s "
                "each (the Euclidean bound: iss bounds |x| only)",
            )
            table.add_row("decay rate [1/s]", f"{res.iss.decay_rate:.4g}")
        console.print(table)
        if res.tradeoff:
            tradeoff_human(res.tradeoff)(console)
        for finding in res.findings:
            console.print(plain(finding))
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
        weighted = any("kappa" in row for row in res.table)
        for col in (
            name + (" [1/s]" if name == "eps" else ""),
            *(("kappa [1/s]", "beta factor") if weighted else ()),
            "slack",
            "objective",
        ):
            search.add_column(col)
        for row in res.table:
            obj = row["objective"]
            search.add_row(
                f"{row[name]:.5g}",
                *((f"{row['kappa']:.4g}", f"{row['beta_factor']:g}") if weighted else ()),
                f"{row.get('slack', 0.0):.3g}",
                ("infeasible" if obj is None else f"{obj:.6g}")
                + ("  <- chosen" if row.get("chosen") else ""),
            )
        console.print(search)
        for note in res.notes:
            console.print(plain(f"note: {note}"))
        if output:
            console.print(plain(f"gains written to {output}"))

    return human


def tradeoff_human(rows: list[dict[str, Any]]) -> Any:
    """The trade-off table of a design without a requirement (nothing when there are no rows)."""

    def human(console: Console) -> None:
        if not rows:
            return
        trade = Table(title="trade-off: damping vs certified disturbance bound (no requirement)")
        for col in (
            "|d| asked [N m]",
            "D diag [N m s/rad]",
            "certified |d| [N m]",
            "gamma [(rad, rad/s)/(N m)]",
            "decay [1/s]",
        ):
            trade.add_column(col)
        f = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
        for row in rows:
            if not row.get("feasible"):
                why = "budget ran out" if row.get("budget") else "infeasible"
                trade.add_row(f"{row['d_req']:g}", why, "-", "-", "-")
                continue
            trade.add_row(
                f"{row['d_req']:g}",
                ", ".join(f"{v:.4g}" for v in row["D_diag"]),
                f(row["d_max"]),
                f(row["gamma"]),
                f(row["decay_rate"]),
            )
        console.print(trade)

    return human
