"""A theorem refuted: a system meeting every hypothesis of a theorem whose error diverges.

The theorem is the derivation's ``refute`` report entry (:mod:`vimcert.report.spec`): its
target ``<derivation>/<theorem>``, the setting (alpha, damping) and a hand-found resonant
schedule (amplitude, w). The refutation engine (:mod:`vimcert.refute`) searches the hypotheses and re-checks its
candidate; this section also re-checks a hand-found resonant example through the same
engine. The |e|(t) curves are integrated here again with SciPy's adaptive DOP853, an
integrator independent of the engine's fixed-step RK4, so the plot doubles as a
cross-check of the growth factor.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from vimcert.errors import ReportInputError
from vimcert.refute import ParametricSchedule, refute_theorem, verify_scalar_counterexample
from vimcert.report.context import BuildContext
from vimcert.report.jobs import Job
from vimcert.report.model import Block, Code, Math, Plot, Section, Table, Verdict, paragraph
from vimcert.report.sections._guard import guarded
from vimcert.report.sections.formatting import fmt
from vimcert.report.svg import figure_svg, new_figure

__all__ = ["Setting", "build_theorem2", "error_curve", "setting", "theorem2_jobs"]


@dataclass(frozen=True)
class Setting:
    """What the section refutes, from the ``refute`` report entry."""

    target: str
    title: str
    alpha: float
    damping: float
    hand_amplitude: float | None
    hand_w: float

    @property
    def command(self) -> str:
        """The ``vimcert refute`` command of the search."""
        return f"vimcert refute {self.target} --alpha {self.alpha} --damping {self.damping}"

    @property
    def theorem(self) -> str:
        """The theorem id."""
        return self.target.split("/")[-1]


def setting(ctx: BuildContext) -> Setting:
    """The :class:`Setting` the derivation declared."""
    entry = ctx.spec.section("refute")
    hand = entry.get("hand") or {}
    target = str(entry.get("target", ""))
    try:
        return Setting(
            target,
            str(entry.get("title") or f"{target.split('/')[-1]} refuted"),
            float(entry.get("alpha", 0.75)),
            float(entry.get("damping", 0.01)),
            float(hand["amplitude"]) if "amplitude" in hand else None,
            float(hand.get("w", 1.0)),
        )
    except (TypeError, ValueError) as exc:
        raise ReportInputError(f"report entry 'refute': {exc}") from exc


def error_curve(
    h: float, delta: float, k0: float, a: float, w: float, phi: float, e0: float, horizon: float
) -> tuple[np.ndarray, np.ndarray]:
    """|e|(t) of ``h e'' + delta e' + k0 (1 + a cos(2 w t + phi)) e = 0``, e(0) = e0, e'(0) = 0.

    Integrated by SciPy's DOP853 (rtol 1e-10), independent of the refutation engine.

    Returns
    -------
    tuple[numpy.ndarray, numpy.ndarray]
        Times and |e| at those times.
    """
    from scipy.integrate import solve_ivp

    def rhs(t: float, y: np.ndarray) -> list[float]:
        k = k0 * (1.0 + a * math.cos(2.0 * w * t + phi))
        return [y[1], -(k * y[0] + delta * y[1]) / h]

    times = np.linspace(0.0, horizon, 4001)
    sol = solve_ivp(
        rhs,
        (0.0, horizon),
        [e0, 0.0],
        method="DOP853",
        t_eval=times,
        rtol=1e-10,
        atol=1e-14 * max(abs(e0), 1.0),
    )
    return sol.t, np.abs(sol.y[0])


def _describe(result: Any) -> dict[str, Any]:
    data = result.to_dict()
    return {
        "verdict": data["verdict"],
        "system": data["system"],
        "K_schedule": data["K_schedule"],
        "schedule": data["schedule"],
        "hypotheses_margin": data["hypotheses_margin"],
        "analytic_margin": data["analytic_margin"],
        "growth_factor": data["growth_factor"],
        "horizon_s": data["horizon_s"],
        "dt_check": data["dt_check"],
        "floquet_multiplier": data["floquet_multiplier"],
        "reason": data["reason"],
    }


def _compute(ctx: BuildContext, st: Setting) -> dict[str, Any]:
    found = refute_theorem(st.target, alpha=st.alpha, damping=st.damping)
    runs = {"search": _describe(found)}
    if st.hand_amplitude is not None:
        hand_schedule = ParametricSchedule(np.array([[1.0]]), st.hand_amplitude, st.hand_w)
        horizon = ctx.profile.refute_horizon_s
        hand = verify_scalar_counterexample(
            st.alpha,
            1.0,
            st.damping,
            hand_schedule,
            horizon,
            0.02,
            target_growth=10.0,
            theorem=st.target,
        )
        runs["hand"] = _describe(hand)
    curves = {}
    for key, run in runs.items():
        sched = run["schedule"]
        if sched is None:
            continue
        system = run["system"]
        t, e = error_curve(
            float(system["H"][0][0]),
            float(system["D"][0][0]),
            float(sched["K0"][0][0]),
            float(sched["a"]),
            float(sched["w"]),
            float(sched["phi"]),
            float(system["e0"][0]),
            float(run["horizon_s"]),
        )
        curves[key] = (t, e)
        run["independent_growth"] = float(np.max(e[t >= t[-1] - math.pi / sched["w"]]) / e[0])
    return {"runs": runs, "curves": curves}


def _plot(
    curves: dict[str, tuple[np.ndarray, np.ndarray]], runs: dict[str, Any], name: str
) -> Plot:
    labels = {"search": "found by the search", "hand": "hand-found, resonant"}
    with new_figure(width=7.0, height=3.0) as (fig, ax):
        for key, (t, e) in curves.items():
            ax.semilogy(t, e, lw=0.9, label=f"{labels[key]}: {runs[key]['K_schedule']}")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("|e| [rad]")
        ax.set_title(f"{name}'s hypotheses hold, yet |e|(t) grows without bound (d = 0)")
        ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
        svg = figure_svg(fig)
    return Plot(
        "theorem2-error",
        svg,
        "|e|(t) on a log scale for the diverging systems (SciPy DOP853, independent of the "
        "engine's RK4).",
    )


def _section_content(data: dict[str, Any], st: Setting) -> tuple[tuple[Block, ...], dict[str, Any]]:
    """The section's blocks in reading order, and its facts.

    Long on purpose: it is the section's text in reading order (one entry per paragraph,
    table and plot, computing nothing), which reads best as one piece.
    """
    runs = data["runs"]
    main = runs["search"]
    blocks: list[Block] = [
        paragraph(
            f"{st.target} claims that its hypotheses make the closed loop ISS. ",
            "The refutation engine searched the hypotheses for a counterexample: a system that ",
            "meets every hypothesis at every time sample and analytically, yet whose error grows ",
            "without bound with d = 0. Verdict: ",
            Verdict(main["verdict"]),
            ".",
        ),
    ]
    rows = []
    for key, run in runs.items():
        s = run["system"]
        rows.append(
            (
                "found by the search" if key == "search" else "hand-found (resonant)",
                Verdict(run["verdict"]),
                f"H = {fmt(s['H'][0][0])}, D = {fmt(s['D'][0][0])}, alpha = {fmt(s['alpha'])}",
                run["K_schedule"],
                f"{fmt(run['growth_factor'])}x in {fmt(run['horizon_s'])} s",
                fmt(run.get("independent_growth", float("nan"))),
                fmt(run["floquet_multiplier"]),
                f"{run['dt_check'].get('rel_change', float('nan')):.1e}",
            )
        )
    blocks.append(
        Table(
            (
                "system",
                "verdict",
                "n = 1 closed loop",
                "stiffness schedule",
                "growth of |e|",
                "growth (DOP853)",
                "Floquet multiplier",
                "dt/2 change",
            ),
            tuple(rows),
            caption="The diverging systems (d = 0, e(0) = 0.1, e'(0) = 0)",
        )
    )
    names = sorted(set(main["hypotheses_margin"]) | set(main["analytic_margin"]))
    blocks.append(
        Table(
            ("hypothesis", "worst sampled margin", "exact margin (closed form)", "holds"),
            tuple(
                (
                    Code(name),
                    fmt(main["hypotheses_margin"].get(name, float("nan"))),
                    fmt(main["analytic_margin"].get(name, float("nan"))),
                    Verdict(
                        "holds"
                        if min(
                            main["hypotheses_margin"].get(name, -1.0),
                            main["analytic_margin"].get(name, -1.0),
                        )
                        >= 0
                        else "fails"
                    ),
                )
                for name in names
            ),
            caption=f"Margins by which the searched system meets {st.theorem}'s hypotheses "
            "(>= 0: holds)",
        )
    )
    if data["curves"]:
        blocks.append(_plot(data["curves"], runs, st.theorem))
    blocks.append(
        paragraph(
            "Why: with constant H, the damping hypothesis only asks ",
            Math(_sym("(1-alpha)/2*K + D")),
            " > 0, and the stiffness-rate hypothesis ",
            "allows K to oscillate at any frequency as long as its rate is bounded by ",
            Math(_sym("(1-alpha)/alpha*K")),
            ". Modulating the stiffness at twice the natural ",
            "frequency pumps energy in (parametric resonance) faster than the damping removes it. ",
            main["reason"],
            ".",
        )
    )
    facts = {
        "verdict": main["verdict"],
        "growth_factor": main["growth_factor"],
        "horizon_s": main["horizon_s"],
        "K_schedule": main["K_schedule"],
        "min_margin": min(main["hypotheses_margin"].values())
        if main["hypotheses_margin"]
        else None,
        "hand_example": {
            "verdict": runs["hand"]["verdict"],
            "growth_factor": runs["hand"]["growth_factor"],
            "horizon_s": runs["hand"]["horizon_s"],
        }
        if "hand" in runs
        else None,
        "system": main["system"],
    }
    return tuple(blocks), facts


def _sym(text: str) -> Any:
    import sympy as sp

    return sp.sympify(text, locals={"K": sp.Symbol("K"), "D": sp.Symbol("D")})


def theorem2_jobs(ctx: BuildContext) -> list[Job]:
    """The refutation search and the hand example, one job."""
    st = setting(ctx)
    inputs: dict[str, Any] = {
        "alpha": st.alpha,
        "damping": st.damping,
        "profile": ctx.profile.to_dict(),
        "setting": [st.target, st.hand_amplitude, st.hand_w],
    }
    return [
        Job("theorem2", "theorem2", inputs, ("refute",), functools.partial(_compute, ctx, st), 2.0)
    ]


def build_theorem2(ctx: BuildContext) -> Section:
    """Section 3, built from the refutation engine (cached).

    Parameters
    ----------
    ctx
        The build context.
    """

    st = setting(ctx)

    def body(c: BuildContext) -> tuple[tuple[Block, ...], dict[str, Any]]:
        return _section_content(theorem2_jobs(c)[0].get(c.cache), st)

    return guarded("theorem2", st.title, st.command, ctx, body)
