"""The falsification as a command's output: a JSON block and a rich table.

:func:`with_simulation` is the one call ``vimcert verify --simulate`` and ``vimcert design
--simulate`` make: it runs :func:`~vimcert.crosscheck.falsify_gains` and extends the
command's JSON document, verdict and table with the result.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

from rich.console import Console
from rich.table import Table

from vimcert.crosscheck.falsify import FalsificationResult, falsify_gains
from vimcert.design.gainsfile import GainsFile
from vimcert.progress import ProgressFn

__all__ = ["render_falsification", "with_simulation"]

#: Rows shown in the table (the worst first); the JSON has them all.
SHOWN = 8


def render_falsification(result: FalsificationResult, console: Console) -> None:
    """Print the falsification: worst scenarios, the divergence search and the verdict."""
    if result.scenarios:
        table = Table(
            title=f"simulation cross-check ({result.condition}, {len(result.scenarios)} scenarios"
            f", {result.work.get('horizon_s', 0):.3g} s each, evidence: sampled)"
        )
        b = result.bound
        assert b is not None
        # an energy-norm claim (iss-weighted) is shown in the norm it is proved in
        w = "_W" if b.weight_floor is not None else ""
        cols = ["scenario (worst first)", f"worst |x|{w}", f"certified bound{w}", "ratio"]
        for col in (*cols, *(["ratio |x|"] if w else []), "region"):
            table.add_column(col)
        for row in sorted(result.scenarios, key=lambda r: -r["ratio"])[:SHOWN]:
            table.add_row(
                row["scenario"],
                f"{row['worst_abs_x' + w]:.4g}",
                f"{row['bound' + w + '_at_worst']:.4g}",
                f"{row['ratio']:.4g}" + ("" if row["ok"] else "  VIOLATION"),
                *([f"{row['ratio_euclidean']:.4g}"] if w else []),
                "LEFT" if row["left_region"] else "inside",
            )
        console.print(table)
        console.print(
            f"bound: |x(t)| <= {b.overshoot:.4g} e^(-{b.decay_rate:.3g} t) |x(0)| + "
            f"{b.gamma:.4g} sup|d|  (|x| in rad, rad/s; |x(0)| = {b.x0_max:.4g}, "
            f"sup|d| <= {result.d_bar:.4g} N m)"
        )
        if b.weight_floor is not None:
            console.print(
                f"proved in the energy norm |x|_W = sqrt(e^T K_lo e + edot^T H(q) edot) "
                f"(sqrt(J)): |x(t)|_W <= sqrt(w) times that bound, w = {b.weight_floor:.4g} "
                "(measured with the true H(q(t)))"
            )
    integ = result.work.get("integrator")
    if integ is not None:
        console.print(_integrator_line(integ))
    j = result.joints
    if j is not None:
        vec = lambda v: "[" + ", ".join(f"{x:.3g}" for x in v) + "]"  # noqa: E731
        console.print(
            f"per joint, from x(0) = 0 at sup|d| = {j['d_sup_Nm']:.4g} N m ({j['scenarios']} "
            f"scenarios): certified |e| <= {vec(j['bound_position_rad'])} rad, |e'| <= "
            f"{vec(j['bound_speed_rad_s'])} rad/s; worst peak / bound: position "
            f"{vec(j['ratio_position'])}, speed {vec(j['ratio_speed'])} (sampled)"
        )
    d = result.divergence
    console.print(
        f"parametric resonance ({d.candidates} schedules, {d.schedule['formula']}): "
        f"Floquet multiplier {d.multiplier_fine:.9g}; "
        + (f"DIVERGES: {d.reason}" if d.found else d.reason)
    )
    console.print(f"simulation verdict: {result.verdict}")


def _integrator_line(w: dict[str, Any]) -> str:
    """How the scenarios were integrated, why, and the work it took."""
    if w["method"] == "rk4":
        return (
            f"integrator: RK4, {w['steps']} steps of {w['dt']:.3g} s ({w['reason']}; "
            f"max eig(H^-1 D) = {w['damping_rate']:.4g} 1/s)"
        )
    reached, wanted = w["horizon_reached_s"], w["horizon_s"]
    short = "" if reached >= wanted else f" (step budget spent: {wanted:.3g} s wanted)"
    return (
        f"integrator: Radau IIA, {w['reason']}; rtol {w['rtol']:g} per component; "
        f"{w['steps']} steps ({w['rejected']} rejected, {w['step_min_s']:.2g}-"
        f"{w['step_max_s']:.2g} s), {w['newton_iterations']} Newton iterations, "
        f"{w['jacobians']} Jacobians, {w['rhs_evaluations']} right-hand sides; "
        f"horizon {reached:.3g} s{short}"
    )


def with_simulation(
    gains: GainsFile | str | os.PathLike[str],
    doc: dict[str, Any],
    ok: bool,
    human: Callable[[Console], None],
    progress: ProgressFn | None = None,
) -> tuple[dict[str, Any], bool, Callable[[Console], None]]:
    """Falsify ``gains`` and add the result to a command's document, verdict and table.

    Returns
    -------
    tuple
        ``(doc with a "simulation" block, ok and no violation, table then the falsification)``.
    """
    result = falsify_gains(gains, progress=progress)

    def both(console: Console) -> None:
        human(console)
        render_falsification(result, console)

    return {**doc, "simulation": result.to_dict()}, ok and result.ok, both
