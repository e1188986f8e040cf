"""`vimcert report`: write the whole audit as HTML and PDF (plus a JSON sidecar of verdicts).

Exit code decision: 0 when the whole report was written. The refuted steps and theorems
inside it are its findings, not a failure of the command (``vimcert derive`` is the
command whose exit code tracks the verdicts). 1 when the report was written but a section
could not be built (an engine reported an error; the section says so and the reason is
printed): a degraded report must not pass silently. Bad input (an unknown derivation, an
unwritable ``--out``) exits 2 with one line and leaves no files.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import click
from rich.console import Console
from rich.table import Table

from vimcert.cli._common import emit, json_option, out_dir_type, progress_bar

if TYPE_CHECKING:
    from vimcert.progress import ProgressFn
    from vimcert.report import ReportOptions
    from vimcert.report.build import BuiltReport

__all__ = ["DEFAULT_DERIVATION", "build_report", "report"]

#: Mirrors vimcert.report.DEFAULT_DERIVATION (a test keeps them equal); spelled out here so
#: that ``vimcert report --help`` does not import the report's engines.
DEFAULT_DERIVATION = "park-choi-2020"


def build_report(
    options: ReportOptions,
    progress: ProgressFn | None = None,
    log: Callable[[str, str, float, str], None] | None = None,
) -> BuiltReport:
    """:func:`vimcert.report.build_report`, imported when a report is built (not for --help)."""
    from vimcert.report import build_report as build

    return build(options, progress=progress, log=log)


def _log_line(enabled: bool) -> Callable[[str, str, float, str], None] | None:
    """Without a progress bar (no terminal, or --json): one stderr line per job and section."""
    if not enabled:
        return None

    def log(section: str, what: str, seconds: float, how: str) -> None:
        timing = "" if how == "cached" else f" in {seconds:.1f} s"
        click.echo(f"vimcert report: {section}: {what} {how}{timing}", err=True)

    return log


@click.command()
@click.option(
    "--out",
    "out_dir",
    default="reports",
    show_default=True,
    type=out_dir_type(),
    help="Directory for NAME.html, NAME.pdf and NAME.json (created if missing).",
)
@click.option(
    "--derivation",
    default=DEFAULT_DERIVATION,
    show_default=True,
    help="Shipped derivation name or path to a derivation .py file.",
)
@click.option("--no-cache", is_flag=True, help="Recompute every section (ignore the cache).")
@click.option(
    "--quick",
    is_flag=True,
    help="Reduced budgets (short simulation horizons); the profile is recorded in the report.",
)
@json_option
def report(out_dir: Path, derivation: str, no_cache: bool, quick: bool, as_json: bool) -> None:
    """Write the audit report as HTML and PDF.

    Exits 0 when the whole report was written (its verdicts are findings, reported inside
    it), 1 when a section could not be built (the reason is printed), 2 on bad input, 3 when
    the report itself fails (typst cannot typeset it, or a bug).
    """
    from vimcert.io import check_writable_dir, removed_on_failure

    started = time.perf_counter()
    check_writable_dir(out_dir, "--out")  # before any work, nothing created
    # the report package imports every engine (seconds): a bad --out is refused before it
    from vimcert.report import ReportOptions, check_output_dir
    from vimcert.report.build import write_report

    with removed_on_failure(out_dir):  # a failed report leaves no --out directory behind
        check_output_dir(out_dir)  # fail fast, before minutes of computation
        options = ReportOptions(
            derivation=derivation, profile="quick" if quick else "full", use_cache=not no_cache
        )
        with progress_bar(not as_json) as progress:
            built = build_report(options, progress=progress, log=_log_line(progress is None))
        paths = write_report(built, out_dir)
    wall = time.perf_counter() - started
    verdicts = built.json.get("verdicts", {})
    payload = {
        "paths": {k: str(v) for k, v in paths.items()},
        "derivation": derivation,
        "profile": options.profile,
        "cache": {
            "enabled": options.use_cache,
            "hits": built.cache_hits,
            "misses": built.cache_misses,
        },
        "timings_s": {**built.timings, "total": wall},
        "verdicts": verdicts,
        "findings": built.json.get("findings", []),
        "sections": {s.id: bool(s.facts.get("available", True)) for s in built.report.sections},
    }
    unavailable = {
        s.id: str(s.facts.get("reason", "not available"))
        for s in built.report.sections
        if not s.facts.get("available", True)
    }
    payload["unavailable"] = unavailable
    for section_id, reason in unavailable.items():
        click.echo(f"vimcert report: section {section_id} could not be built: {reason}", err=True)

    def human(console: Console) -> None:
        table = Table(title=f"vimcert report: {built.name}")
        table.add_column("finding")
        table.add_column("verdict")
        for finding in payload["findings"]:
            table.add_row(finding["sentence"], finding["verdict"])
        console.print(table)
        for kind, path in paths.items():
            console.print(f"wrote {kind}: {path}")
        console.print(f"{wall:.1f} s (cache hits {built.cache_hits}, misses {built.cache_misses})")

    emit(payload, not unavailable, as_json, human)
