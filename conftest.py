"""Repository-wide pytest hooks: which docstring examples run, gcc, and the ``slow`` threshold.

The default run (``python -m pytest``, options in ``pyproject.toml``) collects the tests in
``tests/`` and, through ``--doctest-modules``, every ``>>>`` example under ``vimcert/``.
This file decides, in one visible place, which examples are not executed and why:

- :data:`DOCTEST_NOT_YET_EXECUTED`: modules whose examples are collected but skipped, each
  with its reason. The table is the honest list of what does not run yet; delete a line as
  soon as that module's examples pass.
- :data:`DOCTEST_REQUIRES`: modules whose examples need an optional package or an
  executable; they are skipped, naming it, when it is missing.
- A ``# doctest: +SKIP`` directive inside a docstring skips one example (use it for an
  example that is correct but too slow for the suite, and say so next to it).

Items marked ``gcc`` (tests of the compiled backends; see ``tests/conftest.py``) skip with
the reason when no ``gcc`` is on ``PATH``. A test whose call takes longer than
:data:`SLOW_THRESHOLD_S` without the ``slow`` marker is listed at the end of the run, so it
can be marked (timings depend on the machine's load, so this warns and never fails).
"""

from __future__ import annotations

import doctest
import importlib.util
import os
import shutil
from pathlib import Path
from typing import Any

import pytest
from _pytest.doctest import DoctestItem

ROOT = Path(__file__).resolve().parent

# A command run without a terminal logs its stages on stderr once it has run a while
# (vimcert.cli._common.progress_bar); whether a test's run gets that far depends on the
# machine's load, so tests see the quiet behaviour unless they ask for the lines
# (tests/test_cli_help.py does). Set here so that CLI subprocesses inherit it.
os.environ.setdefault("VIMCERT_PROGRESS", "0")

#: Modules (paths relative to the repository root) whose examples are collected but not yet
#: executed, mapped to the reason. Empty: every collected example runs.
DOCTEST_NOT_YET_EXECUTED: dict[str, str] = {}

#: Modules whose examples need something optional, mapped to what they need: an importable
#: package name, or ``"exe:NAME"`` for an executable on ``PATH``.
DOCTEST_REQUIRES: dict[str, tuple[str, ...]] = {
    # Backend "auto" runs these scenarios on the compiled closed loop, which gcc builds.
    "vimcert/cbuild.py": ("exe:gcc",),
    "vimcert/bounds/trig/kernel.py": ("exe:gcc",),
    "vimcert/simulate/__init__.py": ("exe:gcc",),
    "vimcert/simulate/plots.py": ("exe:gcc",),
    "vimcert/simulate/run.py": ("exe:gcc",),
}

#: A default-suite test whose call phase takes longer than this (seconds) should be marked
#: ``@pytest.mark.slow``.
SLOW_THRESHOLD_S = 20.0

#: What this run collected and ran, for the summary line (reset by pytest_configure).
_STATE: dict[str, Any] = {}


def _missing(needs: tuple[str, ...]) -> list[str]:
    """Which of ``needs`` (package names or ``exe:NAME``) are not available here."""
    absent = []
    for need in needs:
        if need.startswith("exe:"):
            if shutil.which(need[4:]) is None:
                absent.append(need[4:])
        elif importlib.util.find_spec(need) is None:
            absent.append(need)
    return absent


def _relative(item: pytest.Item) -> str:
    try:
        return item.path.resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return item.path.as_posix()


def pytest_configure(config: pytest.Config) -> None:
    _STATE.clear()
    _STATE.update(counts={}, doctests={}, ran=set(), slow=[])


def _skip_reason(path: str) -> tuple[str, str] | None:
    """Why the examples of module ``path`` are skipped here, and the counter it goes to."""
    if path in DOCTEST_NOT_YET_EXECUTED:
        return f"example not yet executed: {DOCTEST_NOT_YET_EXECUTED[path]}", "not_yet"
    absent = _missing(DOCTEST_REQUIRES.get(path, ()))
    if absent:
        return f"example needs {', '.join(absent)}", "requires"
    return None


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if isinstance(item, DoctestItem):
            skip = _skip_reason(_relative(item))
            if skip is not None:
                item.add_marker(pytest.mark.skip(reason=skip[0]))


def pytest_collection_finish(session: pytest.Session) -> None:
    """Count the examples of the items that will run (after ``-m``/``-k`` deselection)."""
    counts = {"examples": 0, "directive": 0, "not_yet": 0, "requires": 0}
    runnable: dict[str, int] = {}
    for item in session.items:
        if not isinstance(item, DoctestItem) or item.dtest is None:
            continue
        examples = item.dtest.examples
        counts["examples"] += len(examples)
        skip = _skip_reason(_relative(item))
        if skip is not None:
            counts[skip[1]] += len(examples)
            continue
        directive = sum(1 for ex in examples if ex.options.get(doctest.SKIP))
        counts["directive"] += directive
        runnable[item.nodeid] = len(examples) - directive
    _STATE["counts"] = counts
    _STATE["doctests"] = runnable


def pytest_runtest_setup(item: pytest.Item) -> None:
    if item.get_closest_marker("gcc") is not None and shutil.which("gcc") is None:
        pytest.skip("needs gcc on PATH (the compiled CasADi backends)")


@pytest.fixture(autouse=True)
def _doctests_run_from_the_root(request: pytest.FixtureRequest) -> None:
    """Examples name repository files (``examples/...``) relative to the root."""
    if isinstance(request.node, DoctestItem):
        request.getfixturevalue("monkeypatch").chdir(ROOT)


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if report.when != "call" or not _STATE:
        return
    if report.outcome in ("passed", "failed"):
        _STATE["ran"].add(report.nodeid)
    if report.duration > SLOW_THRESHOLD_S and "slow" not in report.keywords:
        _STATE["slow"].append((report.nodeid, report.duration))


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    counts = _STATE.get("counts", {})
    if counts.get("examples"):
        executed = sum(n for nodeid, n in _STATE["doctests"].items() if nodeid in _STATE["ran"])
        terminalreporter.write_line(
            f"docstring examples: {executed} executed of {counts['examples']} collected; "
            f"skipped: {counts['directive']} by '+SKIP', {counts['not_yet']} listed as not yet "
            f"executed, {counts['requires']} missing a requirement (see conftest.py)"
        )
    slow = _STATE.get("slow", [])
    if slow:
        terminalreporter.write_line(
            f"tests over {SLOW_THRESHOLD_S:g} s without @pytest.mark.slow (check the load, "
            "then mark them):"
        )
        for nodeid, seconds in sorted(slow, key=lambda x: -x[1]):
            terminalreporter.write_line(f"  {seconds:7.1f} s  {nodeid}")
