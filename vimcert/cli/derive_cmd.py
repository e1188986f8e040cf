"""`vimcert derive`: audit a derivation step by step with the proof kernel."""

from __future__ import annotations

from typing import TYPE_CHECKING

import click
from rich.console import Console
from rich.table import Table

from vimcert.cli._common import emit, json_option, progress_bar

if TYPE_CHECKING:  # the kernel (SymPy) loads when an audit runs, not for --help
    from vimcert.proof import StepResult

__all__ = ["derive"]

_STYLE = {
    "verified": "green",
    "refuted": "bold red",
    "inconsistent": "bold magenta",
    "inconclusive": "yellow",
}


def _brief(step: StepResult) -> str:
    """A one-line evidence summary for the table (the JSON carries the full text)."""
    ce = step.counterexample
    if ce is not None:
        vals = ", ".join(f"{k}={v}" for k, v in ce.values.items())
        return f"n={ce.n}: {vals}; lhs={ce.lhs}, rhs={ce.rhs}".replace("'", "")
    if step.witness is not None:
        w = step.witness
        vals = ", ".join(f"{k}={v}" for k, v in w.values.items())
        return f"the dynamics break {w.broken} at n={w.n}: {vals}".replace("'", "")
    first = step.evidence.split("; ")[0]
    return first.replace("(enough for all n: each term has <= ", "(<= ").replace(
        " summation indices)", " indices)"
    )


@click.command()
@click.argument("derivation")
@click.option(
    "--step", "step_id", default=None, help="Only this step (and the premises it depends on)."
)
@json_option
def derive(derivation: str, step_id: str | None, as_json: bool) -> None:
    """Audit DERIVATION (park-choi-2020, corrected-iss, or PATH.py) step by step.

    Exits 0 when every step is verified, 1 when a step is refuted, inconsistent or
    inconclusive, 2 on a bad derivation file.
    """
    with progress_bar(not as_json) as progress:
        from vimcert.proof import audit

        result = audit(derivation, step=step_id, progress=progress)
    if step_id is not None:
        result = result.only(step_id)

    def human(console: Console) -> None:
        table = Table(title=f"vimcert derive {result.derivation}: {result.title}")
        for col in ("step", "rel", "to", "verdict", "chain", "evidence"):
            table.add_column(col, overflow="fold")
        for s in result.steps:
            table.add_row(
                s.id,
                s.relation,
                s.ref,
                f"[{_STYLE[s.verdict]}]{s.verdict}[/]",
                s.chain,
                _brief(s),
            )
        console.print(table)
        for t in result.theorems:
            where = f" (first broken step: {t.first_broken_step})" if t.first_broken_step else ""
            style = "green" if t.verdict == "proven" else "bold red"
            console.print(f"{t.id}: [{style}]{t.verdict}[/]{where}")
            if t.consistency and not t.consistency.startswith("assumptions consistent"):
                console.print(f"  [yellow]{t.consistency}[/]")

    emit(result.to_dict(), result.ok, as_json, human)
