"""Shared test helpers: run the CLI as a real process and capture its streams."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class CliResult:
    """Exit code and streams of one ``vimcert`` process."""

    code: int
    stdout: str
    stderr: str

    def json(self) -> Any:
        """The stdout JSON document."""
        return json.loads(self.stdout)


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 600) -> CliResult:
    """Run ``python -m vimcert ARGS`` in a fresh process."""
    env = dict(os.environ)
    env.pop("VIMCERT_DEBUG", None)
    proc = subprocess.run(
        [sys.executable, "-m", "vimcert", *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        env=env,
        timeout=timeout,
        check=False,
    )
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


def run_inproc(capsys: pytest.CaptureFixture[str], *args: str) -> CliResult:
    """Run the CLI's ``main`` in this process (fast; the same contract as :func:`run_cli`).

    ``main`` must end by ``SystemExit``, as the installed entry point does.
    """
    from vimcert.cli import main  # here: collecting conftest must not import the CLI

    with pytest.raises(SystemExit) as stop:
        main(list(args))
    out = capsys.readouterr()
    code = stop.value.code
    return CliResult(int(code) if code is not None else 0, out.out, out.err)


def run_main(*args: str) -> CliResult:
    """Run the CLI's ``main`` in this process, capturing its streams without a fixture.

    For set-up shared by several tests (a cached or module-scoped helper), where ``capsys``
    is not available; tests use :func:`run_inproc`.
    """
    import contextlib
    import io

    from vimcert.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main(list(args))
            code: Any = 0
        except SystemExit as stop:
            code = stop.code
    return CliResult(int(code) if code is not None else 0, out.getvalue(), err.getvalue())


def run_verify_simulate(path: Path, *args: str) -> tuple[CliResult, Any]:
    """``verify PATH --simulate --json ARGS`` in this process, and the falsification it ran.

    The falsification is the CLI's own (:func:`vimcert.crosscheck.falsify_gains` with its
    default budget, watched, not replaced): a module fixture shares one run between the CLI
    test and the tests of the result's arrays, which the JSON does not carry.
    """
    import vimcert.crosscheck.summary as summary

    seen: list[Any] = []
    real = summary.falsify_gains

    def watched(*a: Any, **kw: Any) -> Any:
        seen.append(real(*a, **kw))
        return seen[-1]

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(summary, "falsify_gains", watched)
        result = run_main("verify", str(path), "--simulate", "--json", *args)
    assert len(seen) == 1, (result.code, result.stderr)
    return result, seen[0]


@pytest.fixture(scope="session")
def planar2_iss_design() -> Any:
    """The certified planar2 ``iss`` design (K >= diag(180, 120), damping-only, margin 0.01).

    Designed once for the tests that only read it; take ``gains_document()`` (a new dict).
    """
    from vimcert.design import DesignSpec, design_gains

    res = design_gains(
        DesignSpec("iss", k_min=(180.0, 120.0), objective="damping-only", margin=0.01),
        robot="planar2",
    )
    assert res.certified
    return res


@pytest.fixture(scope="session")
def planar2_weighted_design(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, Any]:
    """``design`` of issue 11's planar2 iss-weighted requirement, saved: (file, exit, JSON).

    |d| <= 5 N m, |x(0)| <= 0.2, K >= 30 N m/rad, |qdot| <= 16 rad/s, damping-only; designed
    once for the tests that only read the file and the design's document.
    """
    out = tmp_path_factory.mktemp("weighted") / "g.yaml"
    args = ("--robot", "planar2", "--k-min", "30", "--vmax", "16", "--d-max", "5")
    res = run_main(
        "design", *args, "--x0-max", "0.2", "--objective", "damping-only", "-o", str(out), "--json"
    )
    return out, res.code, json.loads(res.stdout)


def assert_one_line_error(result: CliResult, code: int = 2, contains: str = "") -> None:
    """Assert a CLI failure is exactly one line on stderr, no traceback, with ``code``."""
    from vimcert.cli._common import STAGE_PREFIX

    assert result.code == code, (result.code, result.stdout, result.stderr)
    lines = [
        line
        for line in result.stderr.splitlines()
        if line.strip() and not line.startswith(STAGE_PREFIX)  # a long run's stage lines
    ]
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    assert contains.lower() in lines[0].lower(), lines[0]


@pytest.fixture
def cli() -> Any:
    """The :func:`run_cli` helper as a fixture."""
    return run_cli


#: Tests that compile with gcc (CasADi JIT or the native closed loop) and do not carry
#: ``@pytest.mark.gcc`` in their own file yet: they get the marker here, and the root
#: conftest skips every ``gcc`` item, with the reason, when gcc is not on PATH. Found by
#: running the suite with gcc hidden; mark new tests in place instead of listing them.
NEEDS_GCC = (
    "test_dynamics_pinocchio.py::test_compiled_batch_matches_the_virtual_machine",
    "test_simulate_backends.py::test_backends_agree",
    "test_simulate_backends.py::test_mass_mismatch_changes_the_run",
    "test_simulate_cli.py::test_yaml_scenario_runs_and_writes_log_and_plots",
    "test_simulate_scenarios.py::test_convergence_report_lists_every_figure",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Give the tests in :data:`NEEDS_GCC` the ``gcc`` marker."""
    for item in items:
        name = f"{item.path.name}::{item.originalname if isinstance(item, pytest.Function) else item.name}"
        if name in NEEDS_GCC:
            item.add_marker(pytest.mark.gcc)


#: ``VIMCERT_TEST_CPU=FILE`` writes each test's CPU seconds (this process and the child
#: processes it waited for, set-up and teardown included) to FILE, most expensive first: the
#: suite's cost on a shared machine, where wall times measure the other processes too. The
#: derivation children the fork server forks are not this process's children: their CPU is
#: counted (by ``time``) when the server ends, at exit, not per test.
_CPU: dict[str, float] = {}


def _cpu_now() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Any:
    """Count the CPU of each test when ``VIMCERT_TEST_CPU`` names a file."""
    if not os.environ.get("VIMCERT_TEST_CPU"):
        yield
        return
    start = _cpu_now()
    yield
    _CPU[item.nodeid] = _CPU.get(item.nodeid, 0.0) + _cpu_now() - start


def pytest_sessionfinish(session: pytest.Session) -> None:
    """Write the per-test CPU table (see :data:`_CPU`)."""
    target = os.environ.get("VIMCERT_TEST_CPU")
    if not target or not _CPU:
        return
    rows = sorted(_CPU.items(), key=lambda kv: -kv[1])
    total = sum(_CPU.values())
    lines = [f"{total:9.2f} s CPU in {len(rows)} tests (collection and start-up not included)"]
    lines += [f"{cpu:9.2f} {nodeid}" for nodeid, cpu in rows]
    Path(target).write_text("\n".join(lines) + "\n", encoding="utf-8")
