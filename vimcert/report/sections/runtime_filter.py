"""Section: the certificate at run time, a stiffness filter against the usual energy tank.

One computation, :func:`vimcert.runtime.compare_filters` (the sampled 1 kHz loop with rule
(26) requests through three filters on the Fig. 3 task and a UR5 task), cached; the full
profile runs the long horizons (20 s and 6 s of simulated time) and proves the Fig. 3
requirement; the quick one runs 2 s and 0.3 s and does not prove it.
"""

from __future__ import annotations

from typing import Any

from vimcert.report.context import BuildContext
from vimcert.report.jobs import Job
from vimcert.report.model import Block, Code, Plot, Section, Strong, Table, Verdict, paragraph
from vimcert.report.sections._guard import guarded
from vimcert.report.sections.formatting import fmt, fmt_matrix
from vimcert.report.svg import figure_svg

__all__ = ["build_runtime_filter", "runtime_filter_jobs"]

DEPENDS: list[str] = ["runtime", "simulate", "conditions", "design", "dynamics"]
COMMAND = (
    'python -c "from vimcert.runtime import compare_filters; print(compare_filters().table())"'
)
_TASKS = {
    "fig3": "the paper's Fig. 3 task (planar2, rule (26), 50 N square-wave force)",
    "ur5": "a UR5 task (Fig. 5's arm and 5 kg load, set point moved every second)",
}


def _compute(quick: bool) -> dict[str, Any]:
    import matplotlib.pyplot as plt

    from vimcert.runtime.compare import compare_filters, comparison_figure

    comparison = compare_filters(quick=quick, certify=not quick)
    svgs = {}
    for task in comparison.runs:
        fig = comparison_figure(comparison, task)
        try:
            svgs[task] = figure_svg(fig)
        finally:
            plt.close(fig)
    return {"table": comparison.table(), "tasks": comparison.tasks, "svg": svgs}


def _why_unchecked(task: str, certified: bool | None, quick: bool) -> str:
    if certified is not None:
        return " over the workspace (iss, vimcert.simulate.certified.certify_fig3)."
    if task == "ur5":
        return (
            " (the certified iss design of the 6-DoF arm takes over ten minutes; the "
            "hypotheses are what a certificate of it would assume)."
        )
    return " in the quick profile (the full report proves it)." if quick else "."


def _pct(x: float) -> str:
    return f"{fmt(100.0 * x, 4)} %"


def _comparison_job(ctx: BuildContext) -> Job:
    quick = ctx.profile.name != "full"
    return Job(
        "runtime_filter",
        "runtime_filter",
        {"quick": quick},
        tuple(DEPENDS),
        lambda: _compute(quick),
        weight=4.0,
    )


def runtime_filter_jobs(ctx: BuildContext) -> list[Job]:
    """The filter comparison as one job (computed in parallel with the other sections')."""
    return [_comparison_job(ctx)]


def _comparison_blocks(ctx: BuildContext) -> tuple[tuple[Block, ...], dict[str, Any]]:
    """The section's blocks in reading order, and its facts.

    Long on purpose: it is the section's text in reading order (one entry per paragraph,
    table and plot, computing nothing), which reads best as one piece.
    """
    quick = ctx.profile.name != "full"
    data = _comparison_job(ctx).get(ctx.cache)
    blocks: list[Block] = [
        paragraph(
            "A certificate reaches the robot as an envelope the controller must keep. ",
            Code("vimcert export GAINS --format ros2-control|json|c"),
            " writes it (joint and speed box, K_lo <= K <= K_hi, Kdot <= 2 mu K, the "
            "disturbance bound, units, the gains file's SHA-256); ",
            Code("vimcert.runtime.SafeStiffness"),
            " keeps any requested K(t) inside it every control cycle: symmetrise, project onto "
            "the envelope, then step towards the projection as far as the rate bound allows "
            "(the same arithmetic in Python and in C99, bit for bit). Below, rule (26)'s "
            "requests go through it, through the usual alternative (an energy tank, "
            "Ferraguti et al. 2013: passivity, no envelope) and through nothing, in a 1 kHz "
            "loop on the full dynamics. The hypotheses are checked on every control period "
            "by the code the simulation's certificate margins use. Regenerate: ",
            Code(COMMAND),
            ".",
        )
    ]
    facts: dict[str, Any] = {"quick": quick, "tasks": {}}
    for task, title in _TASKS.items():
        info = data["tasks"][task]
        rows = [r for r in data["table"] if r["task"] == task]
        certified = info["certified"]
        blocks.append(
            paragraph(
                Strong(f"{title}. "),
                f"Envelope {fmt_matrix(info['K_lo'])} <= K <= {fmt_matrix(info['K_hi'])} "
                f"N m/rad, mu = {fmt(info['mu'])} 1/s, speed box "
                f"({', '.join(fmt(v) for v in info['vmax'])}) rad/s, "
                f"{fmt(info['horizon_s'])} s simulated. The requirement is ",
                Verdict(
                    "certified"
                    if certified
                    else ("not checked here" if certified is None else "not certified")
                ),
                _why_unchecked(task, certified, quick),
            )
        )
        blocks.append(
            Table(
                (
                    "filter",
                    "max |e| [rad]",
                    "rms |e| [rad]",
                    "request delivered",
                    "K hypotheses held (periods)",
                    "envelope / rate / symmetric",
                    "in joint and speed box",
                    "late max |x| [rad, rad/s]",
                    "finite to the end",
                ),
                tuple(
                    (
                        r["label"],
                        fmt(r["max_error_rad"]),
                        fmt(r["rms_error_rad"]),
                        _pct(r["delivered_share"]),
                        _pct(r["K_hypotheses_share"]),
                        f"{_pct(r['envelope_share'])} / {_pct(r['rate_share'])} / "
                        f"{_pct(r['asymmetry_share'])}",
                        _pct(r["region_share"]),
                        fmt(r["late_max_abs_x"]),
                        fmt(r["completed"]),
                    )
                    for r in rows
                ),
                caption=f"{task}: request delivered = mean of 1 - ||K - sym(R)||_F / ||sym(R)||_F; "
                "hypotheses per 1 ms period (K symmetric, K_lo <= K <= K_hi, Kdot <= 2 mu K on "
                "the ramp between samples); late max |x| over the last tenth of the horizon",
            )
        )
        blocks.append(
            Plot(
                f"runtime-{task}",
                data["svg"][task],
                f"{task}: tracking error, K_11 applied against the request, and the rate and "
                "envelope margins per period for rule (26) (red), the certified filter (blue) "
                "and the energy tank (green)",
            )
        )
        facts["tasks"][task] = {
            "certified": certified,
            "safe_holds_every_period": next(
                r["K_hypotheses_share"] == 1.0 for r in rows if r["filter"] == "safe"
            ),
            "tank_share": next(r["K_hypotheses_share"] for r in rows if r["filter"] == "tank"),
        }
    return tuple(blocks), facts


def build_runtime_filter(ctx: BuildContext) -> Section:
    """The section from :func:`vimcert.runtime.compare_filters` (cached).

    Parameters
    ----------
    ctx
        The build context.
    """
    return guarded(
        "runtime_filter", "The certificate at run time", COMMAND, ctx, _comparison_blocks
    )
