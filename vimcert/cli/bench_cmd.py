"""`vimcert bench`: performance figures, each against its peer in the same run.

Exit code decision: bench measures, it does not judge the machine. 0 when every figure was
measured, whether or not it met its target (a missed target is information: the table's
``met`` column and ``meets_target`` in the JSON say so); 1 when a measurement failed (no
finite value), or, with ``--strict`` (a CI performance gate), when a target was missed.
"""

from __future__ import annotations

import math

import click
from rich.console import Console
from rich.table import Table

from vimcert.bench import AREAS
from vimcert.cli._common import emit, json_option, progress_bar
from vimcert.errors import InputError

__all__ = ["bench"]


@click.command()
@click.option(
    "--area",
    "areas",
    multiple=True,
    metavar="AREA",
    help=f"Only this area; repeat for several (--area proof --area bounds). Areas: "
    f"{', '.join(AREAS)}.",
)
@click.option("--quick", is_flag=True, help="Smaller problem sizes (a smoke run).")
@click.option("--strict", is_flag=True, help="Exit 1 when a figure misses its target.")
@json_option
def bench(areas: tuple[str, ...], quick: bool, strict: bool, as_json: bool) -> None:
    """Print performance figures, each measured against its peer in the same run.

    A missed target is reported in the table (exit 0); --strict makes it exit 1.
    """
    from vimcert.bench import run_figures

    unknown = [a for a in areas if a not in AREAS]
    if unknown:
        raise InputError(f"unknown bench area {unknown[0]!r}; areas are: {', '.join(AREAS)}")
    with progress_bar(not as_json) as progress:
        figures = run_figures(areas or None, quick=quick, progress=progress)
    failed = [f.name for f in figures if not math.isfinite(f.value)]
    missed = [f.name for f in figures if f.meets_target is False]
    ok = not failed and not (strict and missed)
    payload = {
        "quick": quick,
        "strict": strict,
        "measurement_failed": failed,
        "targets_missed": missed,
        "figures": [
            {
                "name": f.name,
                "value": f.value,
                "unit": f.unit,
                "peer": f.peer,
                "peer_value": f.peer_value,
                "ratio": f.ratio,
                "target": f.target,
                "meets_target": f.meets_target,
                "detail": f.detail,
            }
            for f in figures
        ],
    }

    def human(console: Console) -> None:
        table = Table(title="vimcert bench" + (" (quick)" if quick else ""))
        for col in ("figure", "vimcert", "peer", "ratio", "target", "met"):
            # fold, never cut: a figure's name is how a reader finds it
            table.add_column(col, overflow="fold")
        for f in figures:
            peer = f"{f.peer}: {f.peer_value:.4g} {f.unit}" if f.peer_value is not None else "-"
            ratio = f"{f.ratio:.3g}" if f.ratio is not None else "-"
            met = {True: "yes", False: "NO", None: "-"}[f.meets_target]
            table.add_row(f.name, f"{f.value:.4g} {f.unit}", peer, ratio, f.target, met)
        console.print(table)
        if missed:
            console.print(
                f"{len(missed)} of {len(figures)} figures miss their target"
                + (" (--strict: exit 1)" if strict else " (information: exit 0; --strict fails)")
            )
        for name in failed:
            console.print(f"measurement failed: {name}")

    emit(payload, ok, as_json, human)
