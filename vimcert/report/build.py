"""Build the whole audit in memory, then write HTML, PDF and the JSON sidecar atomically.

:func:`build_report` runs every section (the expensive ones through the cache), renders
both formats and returns them as a :class:`BuiltReport`; nothing touches the output
directory until :func:`write_report`, which first stages all three files as temporary
files and only then renames them into place. So a failure at any point leaves no partial
report behind.
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vimcert.errors import ReportInputError
from vimcert.io import atomic_write_files, dumps_json
from vimcert.progress import ProgressFn, report_progress
from vimcert.report.cache import ReportCache, default_cache_dir
from vimcert.report.context import PROFILES, BuildContext
from vimcert.report.html import render_html
from vimcert.report.jobs import LogFn, default_workers, run_jobs
from vimcert.report.model import Report, Section
from vimcert.report.paper import paper_from_spec
from vimcert.report.sections import applicable, build_summary, section_jobs
from vimcert.report.sections.repro import build_repro
from vimcert.report.sources import resolve_derivation
from vimcert.report.spec import ReportSpec, load_spec
from vimcert.report.typst_doc import compile_pdf

__all__ = [
    "DEFAULT_DERIVATION",
    "BuiltReport",
    "ReportOptions",
    "build_report",
    "check_output_dir",
    "sidecar",
    "write_report",
]

DEFAULT_DERIVATION = "park-choi-2020"


@dataclass(frozen=True)
class ReportOptions:
    """What to build.

    Attributes
    ----------
    derivation
        Shipped derivation name or a path to a derivation module.
    profile
        ``"full"`` or ``"quick"`` (see :data:`vimcert.report.context.PROFILES`).
    use_cache
        Reuse cached section results (never stale: see :mod:`vimcert.report.cache`).
    cache_dir
        Cache directory; None means :func:`~vimcert.report.cache.default_cache_dir`.
    workers
        Processes for the sections' jobs (None: :func:`~vimcert.report.jobs.default_workers`).
        The report's bytes do not depend on it.
    """

    derivation: str = DEFAULT_DERIVATION
    profile: str = "full"
    use_cache: bool = True
    cache_dir: Path | None = None
    workers: int | None = None


@dataclass(frozen=True)
class BuiltReport:
    """A report rendered in memory.

    Attributes
    ----------
    name
        Base name of the files (``park-choi-2020``).
    report
        The document model.
    html
        The HTML text.
    pdf
        The PDF bytes.
    json
        The sidecar document (verdicts; no timings, so it is deterministic).
    timings
        Seconds per section and per writer.
    cache_hits, cache_misses
        Cache counters of this build.
    """

    name: str
    report: Report
    html: str
    pdf: bytes
    json: dict[str, Any]
    timings: dict[str, float] = field(default_factory=dict)
    cache_hits: int = 0
    cache_misses: int = 0


def sidecar(report: Report, ctx: BuildContext) -> dict[str, Any]:
    """The JSON sidecar: every computed verdict and headline number of the report."""
    sections = {s.id: s.facts for s in report.sections if s.id != "reproducibility"}
    return {
        "report": ctx.derivation_name,
        "derivation": ctx.derivation,
        "profile": ctx.profile.to_dict(),
        "sections": [s.id for s in report.sections],
        "verdicts": ctx.facts.get("steps", {}).get("verdicts", {}),
        "findings": ctx.facts.get("summary", {}).get("findings", []),
        "facts": sections,
        "versions": ctx.facts.get("reproducibility", {}).get("versions", {}),
    }


def _report_command(options: ReportOptions) -> str:
    parts = ["vimcert report"]
    if options.derivation != DEFAULT_DERIVATION:
        parts.append(f"--derivation {options.derivation}")
    if options.profile != "full":
        parts.append("--quick")
    return " ".join(parts)


def _titles(spec: ReportSpec, derivation: str, profile: str) -> tuple[str, str]:
    """The report's title and subtitle, from the derivation's declared paper or its own title."""
    if spec.has("paper"):
        paper = paper_from_spec(spec.section("paper"))
        return (
            f"Audit of {paper.title}",
            f"{paper.citation}. Every step checked by vimcert ({profile} profile).",
        )
    what = spec.title or spec.name or derivation
    return (
        f"Audit of {what}",
        f"Derivation {spec.name or derivation}, checked by vimcert ({profile} profile).",
    )


def build_report(
    options: ReportOptions, progress: ProgressFn | None = None, log: LogFn | None = None
) -> BuiltReport:
    """Compute every section and render the HTML and PDF in memory.

    Long on purpose: the build's phases in the order they run (jobs, sections, summary,
    reproducibility, HTML, PDF), with one progress count threaded through them.

    Parameters
    ----------
    options
        What to build.
    progress
        Called once per job and per section (``done``, ``total``, what finished).
    log
        Called once per job and per section as it finishes (section id, what, seconds, how:
        ``cached``, ``computed`` or ``built``): the CLI's log lines without a terminal.

    Returns
    -------
    BuiltReport
        Both formats, the sidecar and timings; nothing has been written yet.

    Raises
    ------
    ReportInputError
        Unknown derivation or profile (a :class:`~vimcert.errors.InputError`: exit 2).

    Examples
    --------
    >>> built = build_report(ReportOptions(profile="quick"))  # doctest: +SKIP
    >>> built.pdf[:4]  # doctest: +SKIP
    b'%PDF'
    """
    if options.profile not in PROFILES:
        raise ReportInputError(
            f"unknown profile {options.profile!r}; profiles: {', '.join(PROFILES)}"
        )
    name, path = resolve_derivation(options.derivation)
    cache = ReportCache((options.cache_dir or default_cache_dir()) if options.use_cache else None)
    spec = load_spec(path, cache)
    ctx = BuildContext(
        derivation=options.derivation,
        derivation_name=name,
        derivation_path=path,
        profile=PROFILES[options.profile],
        cache=cache,
        progress=progress,
        spec=spec,
    )
    entries = applicable(frozenset(spec.entries))
    timings: dict[str, float] = {}
    jobs = section_jobs(ctx, [e[0] for e in entries])
    total = len(jobs) + len(entries) + 4  # + summary, reproducibility, HTML, PDF
    done = 0

    def finished(section_id: str, name: str, seconds: float, how: str) -> None:
        nonlocal done
        done += 1
        report_progress(progress, done, total, f"{section_id}: {name} {how}")
        if log is not None:
            log(section_id, name, seconds, how)

    start = time.perf_counter()
    run_jobs(jobs, cache, options.workers or default_workers(), finished)
    timings["jobs"] = time.perf_counter() - start
    built: list[Section] = []
    for i, (section_id, title, builder) in enumerate(entries):
        report_progress(progress, done + i, total, f"section {title}")
        start = time.perf_counter()
        built.append(builder(ctx))
        timings[section_id] = time.perf_counter() - start
        if log is not None:
            log(section_id, "section", timings[section_id], "built")
    done += len(entries)
    step = done
    report_progress(progress, step, total, "section Summary")
    summary = build_summary(ctx)
    command = _report_command(options)
    repro = build_repro(ctx, [summary, *built], command)
    title, subtitle = _titles(spec, options.derivation, ctx.profile.name)
    report = Report(title=title, subtitle=subtitle, sections=(summary, *built, repro))
    report_progress(progress, step + 2, total, "writing HTML")
    start = time.perf_counter()
    html = render_html(report)
    timings["html"] = time.perf_counter() - start
    report_progress(progress, step + 3, total, "typesetting PDF")
    start = time.perf_counter()
    pdf = compile_pdf(report)
    timings["pdf"] = time.perf_counter() - start
    report_progress(progress, total, total, "done")
    return BuiltReport(
        name=name,
        report=report,
        html=html,
        pdf=pdf,
        json=sidecar(report, ctx),
        timings=timings,
        cache_hits=cache.hits,
        cache_misses=cache.misses,
    )


def check_output_dir(out_dir: Path) -> Path:
    """Create ``out_dir`` if needed and prove it is writable, before any expensive work.

    Raises
    ------
    ReportInputError
        When the directory cannot be created or written (one line; exit 2).
    """
    target = Path(out_dir)
    if target.exists() and not target.is_dir():
        raise ReportInputError(f"--out {target}: exists and is not a directory")
    try:
        target.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=target, prefix=".vimcert-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ReportInputError(f"--out {target}: not writable ({exc.strerror or exc})") from exc
    return target


def write_report(built: BuiltReport, out_dir: Path) -> dict[str, Path]:
    """Write ``NAME.html``, ``NAME.pdf`` and ``NAME.json`` into ``out_dir``, all or nothing.

    Every file is first written to a temporary file in ``out_dir``; only when all three
    exist are they renamed over the targets, so no partial set of files is left behind.

    Returns
    -------
    dict[str, Path]
        ``{"html": ..., "pdf": ..., "json": ...}``.

    Raises
    ------
    ReportInputError
        When the directory is not writable.
    """
    target = check_output_dir(out_dir)
    payloads = {
        "html": built.html.encode("utf-8"),
        "pdf": built.pdf,
        "json": (dumps_json(built.json) + "\n").encode("utf-8"),
    }
    paths = {kind: target / f"{built.name}.{kind}" for kind in payloads}
    try:  # all three or none; a symlink is followed, a replaced file keeps its mode
        atomic_write_files({paths[kind]: data for kind, data in payloads.items()})
    except OSError as exc:
        raise ReportInputError(
            f"--out {target}: cannot write the report ({exc.strerror or exc})"
        ) from exc
    return paths
