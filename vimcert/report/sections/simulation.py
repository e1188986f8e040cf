"""Simulation: the derivation's declared scenarios rerun on the full dynamics.

The ``scenarios`` report entry lists ``{"name", "figure", "caption"}``: each scenario runs
through :func:`vimcert.simulate.run_scenario`; a declared paper figure (3 or 5) is redrawn
from its log by :func:`vimcert.report.figures.paper_figure_svg` (Fig. 3: (a)-(h), Fig. 5:
(a)-(g), as the paper lays them out), and the sign of Vdot over time is drawn here from the
same log.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from vimcert.report.context import BuildContext
from vimcert.report.figures import paper_figure_svg
from vimcert.report.jobs import Job
from vimcert.report.model import (
    Block,
    Code,
    Item,
    ItemList,
    Plot,
    Section,
    Table,
    Unavailable,
    Verdict,
    paragraph,
)
from vimcert.report.sections._guard import guarded
from vimcert.report.sections.formatting import fmt
from vimcert.report.svg import figure_svg, new_figure
from vimcert.simulate import load_scenario, run_scenario

__all__ = ["build_simulation", "scenarios", "simulation_jobs"]

DEPENDS = ["simulate", "robot", "dynamics"]


def _vdot_sign_svg(t: np.ndarray, vdot: np.ndarray, title: str, bins: int = 400) -> str:
    """Share of samples with Vdot > 0 per time bin (compact even for 10^5 samples)."""
    edges = np.linspace(float(t[0]), float(t[-1]), bins + 1)
    index = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, bins - 1)
    counts = np.bincount(index, minlength=bins)
    positive = np.bincount(index, weights=(vdot > 0).astype(float), minlength=bins)
    share = np.divide(positive, counts, out=np.zeros(bins), where=counts > 0)
    with new_figure(width=7.0, height=1.9) as (fig, ax):
        ax.stairs(share, edges, fill=True, color="#a4161a", alpha=0.6)
        ax.set_ylim(0, 1)
        ax.set_ylabel("share with Vdot > 0 [-]")
        ax.set_xlabel("t [s]")
        ax.set_title(title)
        return figure_svg(fig)


def scenarios(ctx: BuildContext) -> list[tuple[str, int | None, str]]:
    """``(name, paper figure or None, caption)`` of each declared scenario, in order."""
    out: list[tuple[str, int | None, str]] = []
    for entry in ctx.spec.get("scenarios", []) or []:
        if isinstance(entry, str):
            out.append((entry, None, ""))
            continue
        figure = entry.get("figure")
        out.append(
            (str(entry["name"]), int(figure) if figure else None, str(entry.get("caption", "")))
        )
    return out


def _run(name: str, figure: int | None, ctx: BuildContext) -> dict[str, Any]:
    base = load_scenario(name)
    t_end = float(base.t_end) * ctx.profile.sim_horizon_scale
    result = run_scenario(name, t_end=t_end, dt=ctx.profile.sim_dt)
    panels, panel_error = "", ""
    if figure is not None:
        try:
            panels = paper_figure_svg(result.log, figure, float(base.alpha))
        except (ValueError, OverflowError) as exc:  # a diverged run has non-finite axis limits
            panel_error = f"the panels could not be drawn from this run ({exc})"
    log = result.log
    share = float(np.mean(log.Vdot > 0)) if log.Vdot.size else float("nan")
    sign = _vdot_sign_svg(
        log.t,
        log.Vdot,
        f"{name}: sign of Vdot (exact, actual Kdot); positive on {100 * share:.1f}% of samples",
    )
    return {
        "summary": result.summary,
        "panels": panels,
        "panel_error": panel_error,
        "sign": sign,
        "max_V": float(np.max(log.V)) if log.V.size else float("nan"),
        "frac_cond13_violated": float(np.mean(log.cond13 < 0)) if log.cond13.size else float("nan"),
    }


def _caption(name: str, figure: int | None, declared: str) -> str:
    if declared:
        return f"{name}: {declared}"
    return f"{name}: the paper's Fig. {figure} regenerated from the run's log."


def _row(name: str, s: dict[str, Any]) -> tuple[Any, ...]:
    return (
        name,
        s.get("robot", "-"),
        Verdict("completed" if s.get("completed") else "stopped"),
        f"{fmt(s.get('t_end'))} s / {fmt(s.get('dt'))} s",
        fmt(s.get("max_norm_e")),
        f"{fmt(100 * s['frac_Vdot_positive'], 3)}%",
        f"{fmt(100 * s['cond12']['frac_violated'], 3)}% (max {fmt(s['cond12']['max'])})",
        fmt(s["cond13"]["min_margin"]),
        fmt(s["K"]["max_asymmetry"]),
        fmt(s["K"]["min_eig"]),
    )


def simulation_jobs(ctx: BuildContext) -> list[Job]:
    """One job per declared scenario."""
    return [
        Job(
            "simulation",
            f"simulation-{name}",
            {"scenario": name, "profile": ctx.profile.to_dict(), "figure": figure},
            tuple(DEPENDS),
            functools.partial(_run, name, figure, ctx),
            weight=4.0,
        )
        for name, figure, _ in scenarios(ctx)
    ]


def _section_content(ctx: BuildContext) -> tuple[tuple[Block, ...], dict[str, Any]]:
    """The section's blocks in reading order, and its facts.

    Long on purpose: it is the section's text in reading order (one entry per paragraph,
    table and plot, computing nothing), which reads best as one piece.
    """
    declared = scenarios(ctx)
    runs = {
        name: job.get(ctx.cache)
        for (name, _, _), job in zip(declared, simulation_jobs(ctx), strict=True)
    }
    captions = {name: (figure, caption) for name, figure, caption in declared}
    blocks: list[Block] = [
        paragraph(
            "The declared scenarios, rerun on the full rigid-body dynamics (Pinocchio plant, ",
            "the impedance controller on its own model copy) with each scenario's stiffness ",
            "rule. Vdot is the exact derivative of V = 1/2 x2^T H x2 + alpha/2 x1^T K x1 with ",
            "the actual Kdot; the margin of (12) is lambda_max(sym(Kdot) - (1-alpha)/alpha K), ",
            "violated when > 0.",
        ),
        Table(
            (
                "scenario",
                "robot",
                "run",
                "horizon / dt",
                "max |e|",
                "Vdot > 0",
                "(12) violated",
                "min margin (13)",
                "max ||K - K^T||",
                "min eig K",
            ),
            tuple(_row(name, run["summary"]) for name, run in runs.items()),
            caption="Summary of each run (computed from the simulation log)",
        ),
    ]
    blocks.append(paragraph("Each run is regenerated (log, summary and plots in DIR) by:"))
    blocks.append(
        ItemList(
            tuple(
                Item(
                    (
                        Code(
                            f"vimcert simulate --scenario {name} --t-end "
                            f"{fmt(run['summary'].get('t_end'), 8)} --dt "
                            f"{fmt(run['summary'].get('dt'), 8)} --out DIR"
                        ),
                    )
                )
                for name, run in runs.items()
            )
        )
    )
    facts: dict[str, Any] = {"scenarios": {}}
    for name, run in runs.items():
        s = run["summary"]
        notes = "; ".join(str(n) for n in s.get("notes", []))
        if notes:
            blocks.append(paragraph(f"{name}: ", notes, "."))
        figure, caption = captions[name]
        if run["panel_error"]:
            blocks.append(Unavailable(f"{name} panels", run["panel_error"]))
        elif run["panels"]:
            blocks.append(Plot(f"{name}-panels", run["panels"], _caption(name, figure, caption)))
        blocks.append(
            Plot(
                f"{name}-vdot-sign",
                run["sign"],
                f"{name}: sign of Vdot over time (share of samples with Vdot > 0 in each of "
                "400 time bins).",
            )
        )
        facts["scenarios"][name] = {
            "completed": bool(s.get("completed")),
            "t_end": s.get("t_end"),
            "dt": s.get("dt"),
            "max_norm_e": s.get("max_norm_e"),
            "frac_Vdot_positive": s["frac_Vdot_positive"],
            "frac_cond12_violated": s["cond12"]["frac_violated"],
            "max_cond12": s["cond12"]["max"],
            "max_asymmetry": s["K"]["max_asymmetry"],
            "min_eig_K": s["K"]["min_eig"],
            "max_eig_K": s["K"].get("max_eig"),
            "min_cond13": s["cond13"]["min_margin"],
            "max_V": run.get("max_V"),
            "frac_cond13_violated": run.get("frac_cond13_violated"),
            "max_Vdot": s.get("max_Vdot"),
        }
    return tuple(blocks), facts


def build_simulation(ctx: BuildContext) -> Section:
    """Section 6 from the simulator (cached per scenario).

    Parameters
    ----------
    ctx
        The build context.
    """
    return guarded(
        "simulation",
        "Simulation",
        "the command listed under the run table, one per scenario",
        ctx,
        _section_content,
    )
