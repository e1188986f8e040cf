"""``vimcert verify``: re-prove a saved gains file over its workspace."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import click
from rich.console import Console
from rich.table import Table

from vimcert.cli._common import (
    budget_option,
    emit,
    json_option,
    number,
    progress_bar,
)
from vimcert.cli._format import covered_text, plain, state_text
from vimcert.cli._names import CONDITION_NAMES, VMAX_PROBES
from vimcert.inputs.numeric import BOXES, PROBE_BOXES, PROBES, TOLERANCE

if TYPE_CHECKING:  # the engines load when a check runs, not for --help
    from vimcert.design.verify import VerifyResult

__all__ = ["verify"]


def _verify_human(res: VerifyResult) -> Any:
    """The human-readable view of a verification: a function that prints its table on a console.

    Long on purpose: the human-readable table, row by row, in the order it is printed.
    """

    def human(console: Console) -> None:
        """The table, printed on ``console``.

        Long on purpose: the human-readable table, row by row, in the order it is
        printed.
        """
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
                state_text(cert.worst_state),
                vr,
            )
        console.print(table)
        console.print(
            "certified margin: smallest eigenvalue of the condition's matrices over "
            + covered_text(res.workspace)
        )
        if res.check is not None:
            console.print(_work_line(res))
        if res.mass_matrix is not None:
            console.print(plain(f"mass matrix: {res.mass_matrix['statement']}"))
        if res.selection is not None:
            locked = ", ".join(f"{n}={v:g}" for n, v in res.selection["locked"].items())
            console.print(
                f"chain: {', '.join(res.selection['joints'])} (locked, rad or m: {locked})"
            )
        for c in res.checks:
            if c.region is not None:
                # JSON-safe values: a non-finite one (gamma of theta = 0) is the string "inf"
                r = {k: float(c.region[k]) for k in ("d_max", "x0_max", "gamma", "decay_rate")}
                console.print(
                    plain(
                        f"{c.condition} region (about q_d): ||d||_inf < {r['d_max']:.4g} N m, "
                        f"|x(0)| <= {r['x0_max']:.4g} [rad, rad/s], gamma {r['gamma']:.4g} "
                        f"[(rad, rad/s)/(N m)], decay rate {r['decay_rate']:.4g} 1/s"
                    )
                )
            gp, gs = (c.region or {}).get("gamma_position"), (c.region or {}).get("gamma_speed")
            if gp and gs and c.region is not None:
                d = float(c.region["d_max"])
                console.print(
                    plain(
                        f"{c.condition} ultimate bound per joint at ||d||_inf = {d:.4g} N m: "
                        f"|e_i| <= [{', '.join(f'{g * d:.3g}' for g in gp)}] rad, |e'_i| <= "
                        f"[{', '.join(f'{g * d:.3g}' for g in gs)}] rad/s"
                    )
                )
            if c.degenerate is not None:
                console.print(plain(f"{c.condition} DEGENERATE: {c.degenerate['reason']}"))
            for note in c.notes:
                console.print(plain(f"note ({c.condition}): {note}"))
        for c in res.failed:
            if c.certificate.certified and not c.premise:  # the margin holds, H > 0 unproved
                console.print(f"{c.condition} fails: its premise H(q) > 0 is not proved")
                continue
            if c.certificate.certified and c.misses:  # the certificate holds, the region is short
                console.print(
                    f"{c.condition} fails: the file's requirement is missed ({'; '.join(c.misses)})"
                )
                continue
            console.print(
                f"{c.condition} fails; worst state {state_text(c.certificate.worst_state)}"
            )
        if res.wrench is not None:
            w = res.wrench
            console.print(
                f"wrench at {w['frame']}: |f| <= {w['force_max']:g} N, |m| <= "
                f"{w['moment_max']:g} N m -> |J^T w| <= {w['torque_max']:.4g} N m (re-proved: "
                f"||J_v^T|| <= {w['jv_norm']:.4g} m, ||J_w^T|| <= {w['jw_norm']:.4g}); "
                + ("covered by the certified |d| bound" if w["covered"] else "NOT covered")
            )

    return human


#: Who set a check's work, as the terminal says it.
_ASKED_BY = {"caller": "as asked", "file": "as the design recorded", "default": "default"}


def _work_line(res: VerifyResult) -> str:
    """The work each certified check had, and where that number came from."""
    c = res.check
    assert c is not None  # the caller checked
    used = ", ".join(
        f"{k.condition} {k.certificate.detail['boxes_used']}"
        for k in res.checks
        if "boxes_used" in k.certificate.detail
    )
    return (
        f"work of each certified check: at most {c.boxes} boxes ({_ASKED_BY[c.boxes_from]}), "
        f"tol {c.tol:g} ({_ASKED_BY[c.tol_from]}); boxes used: {used or '-'}"
    )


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
    default=None,
    help="Relative tolerance of the certified enclosures [default: the design's, as the "
    "gains file records it, else 1e-3].",
)
@click.option(
    "--check-boxes",
    type=number(BOXES),
    default=None,
    help="Work budget of each condition's certified check, in boxes [default: the "
    "design's final check's, as the gains file records it, else design's default: 64000 / "
    "the velocity vertices over the joints H depends on: 32000 for planar2, 2000 for ur5].",
)
@budget_option(
    "Wall-clock guard of the whole check, all conditions and bisections [s] (the budgets "
    "proper count work: --check-boxes, --vmax-probes)."
)
@click.option("--no-bisect", is_flag=True, help="Skip the vmax-range bisection.")
@click.option(
    "--simulate",
    is_flag=True,
    help="Also falsify the certificate by worst-case simulation inside its assumptions.",
)
@click.option(
    "--vmax-probes",
    type=number(PROBES),
    default=VMAX_PROBES,
    show_default=True,
    help="Work budget of each vmax bisection: certified probes (the range stops on this count).",
)
@click.option(
    "--vmax-boxes",
    type=number(PROBE_BOXES),
    default=None,
    help="Work budget of each vmax bisection in boxes, over all its probes [default: 2000 "
    "per probe].",
)
@json_option
def verify(
    gains_file: str,
    conditions: tuple[str, ...],
    tol: float | None,
    check_boxes: int | None,
    budget_s: float,
    no_bisect: bool,
    as_json: bool,
    simulate: bool = False,
    vmax_probes: int = VMAX_PROBES,
    vmax_boxes: int | None = None,
) -> None:
    """Re-check a gains file over its workspace; exit 1 if a certificate fails.

    Also reports the largest uniform speed bound each condition certifies (a bisection;
    --no-bisect skips it).
    """
    from vimcert.design import verify_gains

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
            check_boxes=check_boxes,
        )
        doc, ok, human = res.to_dict(), res.ok, _verify_human(res)
        if simulate:
            from vimcert.crosscheck.summary import with_simulation

            doc, ok, human = with_simulation(gains_file, doc, ok, human, progress)
    emit(doc, ok, as_json, human)
