"""Shared helpers of the report tests: one quick report build per pytest process."""

from __future__ import annotations

import functools
import io
import os
import tempfile
from pathlib import Path
from typing import Any

from vimcert.report import BuiltReport, ReportOptions, build_report, write_report

#: One cache directory per test process, so tests never read a developer's cache.
CACHE_DIR = Path(tempfile.mkdtemp(prefix="vimcert-report-test-cache-"))


@functools.lru_cache(maxsize=1)
def quick_build() -> BuiltReport:
    """The quick-profile report of the default derivation, built once."""
    return build_report(ReportOptions(profile="quick", cache_dir=CACHE_DIR))


@functools.lru_cache(maxsize=1)
def quick_files() -> dict[str, Path]:
    """:func:`quick_build` written to a temporary directory."""
    out = Path(tempfile.mkdtemp(prefix="vimcert-report-test-out-"))
    return write_report(quick_build(), out)


@functools.lru_cache(maxsize=1)
def quick_cli_run() -> tuple[Any, Path]:
    """``vimcert report --quick --json --out DIR`` in this process, after :func:`quick_build`
    and on its cache: the command's result and DIR. A second, independent build (a new
    context; the cached sections are re-read from disk), shared by the command's test and
    the reproducibility test."""
    from conftest import run_main

    quick_build()  # the first build fills the cache the command then reads
    out = Path(tempfile.mkdtemp(prefix="vimcert-report-test-cli-"))
    saved = {k: os.environ.get(k) for k in ("VIMCERT_CACHE_DIR", "VIMCERT_DEBUG")}
    os.environ["VIMCERT_CACHE_DIR"] = str(CACHE_DIR)
    os.environ.pop("VIMCERT_DEBUG", None)
    try:
        result = run_main("report", "--out", str(out), "--quick", "--json")
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    return result, out


@functools.lru_cache(maxsize=1)
def engine_audit() -> Any:
    """The proof kernel's audit of park-choi-2020, computed once per test process."""
    from vimcert.proof import audit

    return audit("park-choi-2020")


@functools.lru_cache(maxsize=4)
def declared_spec(derivation: str = "park-choi-2020") -> Any:
    """The report declaration of a shipped derivation (:func:`vimcert.report.spec.load_spec`)."""
    from vimcert.proof.loader import resolve
    from vimcert.report.spec import load_spec

    return load_spec(Path(resolve(derivation)))


def paper_equations(derivation: str = "park-choi-2020") -> Any:
    """The printed equations a shipped derivation declares for its report."""
    from vimcert.report.paper import equations_from_spec

    return equations_from_spec(declared_spec(derivation).section("paper"))


@functools.lru_cache(maxsize=8)
def pdf_text(pdf: bytes) -> str:
    """All text pypdf extracts from a PDF (kept: several tests read the quick build's)."""
    from pypdf import PdfReader

    reader = PdfReader(io.BytesIO(pdf))
    return "\n".join(page.extract_text() or "" for page in reader.pages)


def cli_env() -> dict[str, str]:
    """Environment for CLI subprocesses: the tests' own cache."""
    env = dict(os.environ)
    env["VIMCERT_CACHE_DIR"] = str(CACHE_DIR)
    return env
