"""Help and discovery: fast ``--help``, every name a user can pass listed, honest help texts.

Speed is checked as work, not seconds: ``--help`` must not import an engine (cvxpy,
SymPy, CasADi, Pinocchio, numpy); the import is what made ``vimcert --help`` take 3 s.
"""

from __future__ import annotations

import io
import json
import subprocess
import sys

import pytest
from conftest import ROOT, run_inproc
from rich.table import Table

from vimcert.cli import _names
from vimcert.cli.commands import COMMANDS, SUMMARIES

#: What ``--help`` must not load (each costs 0.1 to 1 s of start-up).
HEAVY = ("numpy", "sympy", "cvxpy", "casadi", "pinocchio", "scipy", "matplotlib", "yaml")

_PROBE = """
import json, sys
from vimcert.cli import main
loaded = {}
for argv in [[]] + [[name] for name in NAMES]:
    try:
        main([*argv, "--help"])
    except SystemExit:
        pass
    loaded[" ".join(argv) or "vimcert"] = sorted(m for m in HEAVY if m in sys.modules)
sys.stderr.write(json.dumps(loaded))
"""


def test_help_of_every_command_loads_no_engine() -> None:
    code = f"NAMES = {list(COMMANDS)!r}\nHEAVY = {HEAVY!r}\n" + _PROBE
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    loaded = json.loads(proc.stderr.strip().splitlines()[-1])
    assert loaded == {name: [] for name in loaded}, loaded
    # the false variant: an engine import is seen by the same probe
    proc = subprocess.run(
        [sys.executable, "-c", "import numpy\n" + code], capture_output=True, text=True, cwd=ROOT
    )
    assert json.loads(proc.stderr.strip().splitlines()[-1])["vimcert"] == ["numpy"]


def test_the_mirrored_names_equal_the_engines() -> None:
    from vimcert.cli.report_cmd import DEFAULT_DERIVATION
    from vimcert.conditions import CONDITION_NAMES, names
    from vimcert.design import OBJECTIVES, STRUCTURES
    from vimcert.design.vmax import VMAX_PROBES
    from vimcert.report import DEFAULT_DERIVATION as REPORT_DEFAULT

    assert _names.CONDITION_NAMES == CONDITION_NAMES
    assert names(designable=True) == _names.DESIGNABLE_CONDITIONS
    assert (tuple(STRUCTURES), tuple(OBJECTIVES)) == (_names.STRUCTURES, _names.OBJECTIVES)
    assert _names.VMAX_PROBES == VMAX_PROBES and DEFAULT_DERIVATION == REPORT_DEFAULT


@pytest.mark.parametrize("name", list(COMMANDS))
def test_the_summary_is_the_commands_first_docstring_line(name: str) -> None:
    import importlib

    module, attribute = COMMANDS[name]
    command = getattr(importlib.import_module(module), attribute)
    first = " ".join((command.help or "").strip().split("\n\n")[0].split())
    assert SUMMARIES[name] == first


def test_top_level_help_cuts_no_summary(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "--help")
    text = " ".join(res.stdout.split())
    assert res.code == 0 and "..." not in res.stdout.split("Commands:", 1)[1]
    for summary in SUMMARIES.values():
        assert summary in text, summary


def _help(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    res = run_inproc(capsys, *argv, "--help")
    assert res.code == 0, res.stderr
    return " ".join(res.stdout.split())


def test_help_texts_say_what_the_options_do(capsys: pytest.CaptureFixture[str]) -> None:
    for command in ("bounds", "design"):
        assert "erd:NAME" in _help(capsys, command)
    simulate = _help(capsys, "simulate")
    assert "park-choi-fig3-safe" in simulate and "Certify only" not in simulate
    for command in ("bounds", "design", "verify"):
        text = _help(capsys, command)
        budget = text.split("--budget", 1)[1][:120]
        assert "guard" in budget, (command, budget)
    assert "repeat" in _help(capsys, "bench").split("--area", 1)[1][:120]
    verify = _help(capsys, "verify")
    assert "Always" not in verify and "--no-bisect skips it" in verify
    for command in ("design", "verify"):
        assert "32000 for planar2" in _help(capsys, command), command


def test_the_unknown_robot_error_names_the_erd_form(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "bounds", "--robot", "indy7")
    assert res.code == 2 and "erd:NAME" in res.stderr and "vimcert list robots" in res.stderr


def test_list_names_every_name_a_command_accepts(capsys: pytest.CaptureFixture[str]) -> None:
    from vimcert.proof.loader import shipped_names
    from vimcert.robot import builtin_robots
    from vimcert.robot.erd import FIXED_BASE
    from vimcert.simulate.named_scenarios import NAMED_SCENARIOS

    def listed(kind: str) -> list[str]:
        res = run_inproc(capsys, "list", kind, "--json")
        assert res.code == 0, res.stderr
        return [row["name"] for row in res.json()["names"]]

    robots = listed("robots")
    assert set(builtin_robots()) <= set(robots)
    assert {f"erd:{n}" for n in FIXED_BASE} <= set(robots) and "erd:panda" in robots
    scenarios = listed("scenarios")
    assert set(scenarios) == set(NAMED_SCENARIOS) and "park-choi-fig3-safe" in scenarios
    assert listed("derivations") == shipped_names()
    assert listed("conditions") == list(_names.CONDITION_NAMES)
    table = run_inproc(capsys, "list", "scenarios")
    assert "park-choi-fig3-safe" in table.stdout and "used by: simulate" in table.stdout


def test_a_piped_table_does_not_wrap_at_80_columns(monkeypatch: pytest.MonkeyPatch) -> None:
    from vimcert.cli._common import PIPE_WIDTH, table_console

    monkeypatch.delenv("COLUMNS", raising=False)
    table = Table()
    table.add_column("figure")
    table.add_column("value")
    name = "a figure whose name and value are long enough to pass eighty columns " * 2
    table.add_row(name.strip(), "3.25 s")
    out = io.StringIO()
    table_console(out).print(table)
    rows = [line for line in out.getvalue().splitlines() if "figure whose" in line]
    assert len(rows) == 1 and len(rows[0]) > 80, out.getvalue()
    assert table_console(io.StringIO()).width == PIPE_WIDTH
    monkeypatch.setenv("COLUMNS", "80")  # an explicit width is honoured: the false variant
    out = io.StringIO()
    table_console(out).print(table)
    assert len([line for line in out.getvalue().splitlines() if "│" in line]) > 1


def test_stage_lines_go_to_stderr_without_a_terminal(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import vimcert.cli._common as common

    monkeypatch.setattr(common, "STAGE_LOG_AFTER_S", 0.0)
    monkeypatch.setattr(common, "STAGE_TICK_S", 0.001)  # a quick run is still seen
    monkeypatch.delenv("VIMCERT_PROGRESS", raising=False)  # the suite turns the lines off
    argv = ("refute", "park-choi-2020/theorem-2", "--json")
    res = run_inproc(capsys, *argv)
    lines = res.stderr.splitlines()
    assert res.code == 0 and lines, res.stderr
    assert all(line.startswith(common.STAGE_PREFIX + "refute: ") for line in lines), lines
    assert json.loads(res.stdout)["verdict"] == "refuted"  # stdout is still one document
    # a quick run before the delay logs nothing (the false variant of the same run)
    monkeypatch.setattr(common, "STAGE_LOG_AFTER_S", 3600.0)
    assert run_inproc(capsys, *argv).stderr == ""
    monkeypatch.setattr(common, "STAGE_LOG_AFTER_S", 0.0)
    monkeypatch.setenv("VIMCERT_PROGRESS", "0")
    assert run_inproc(capsys, *argv).stderr == ""


def test_stage_log_writes_each_stage_once_and_repeats_a_long_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import vimcert.cli._common as common

    now = [0.0]
    monkeypatch.setattr(common, "STAGE_LOG_AFTER_S", 2.0)
    out = io.StringIO()
    log = common._StageLog(out)
    log._clock = lambda: now[0]  # type: ignore[method-assign]
    log._start = 0.0
    seen = []
    for t, what in [(0.5, "a"), (1.0, "a"), (2.5, None), (3.6, "b"), (3.8, "c"), (4.7, None)]:
        now[0] = t
        if what is not None:
            log(t, 10, what)
        log.flush()
        seen.append(out.getvalue().count("\n"))
    # "a" waits for the delay (t = 2.5), "b" comes at once, "c" a second after "b"
    assert [line.split(" (")[0] for line in out.getvalue().splitlines()] == [
        common.STAGE_PREFIX + s for s in "abc"
    ]
    assert seen == [0, 0, 1, 2, 2, 3]
    now[0] = 4.7 + common.STAGE_REPEAT_S  # the same stage, long after: logged again
    log.flush()
    assert out.getvalue().splitlines()[-1].startswith(common.STAGE_PREFIX + "c (")
    assert len(out.getvalue().splitlines()) == 4


def test_the_cli_drops_the_dashboard_port_warning(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import warnings

    import vimcert.cli as cli

    def warns(args: list[str], as_json: bool, debug: bool) -> int:
        warnings.warn("Port 8787 is already in use.", UserWarning, stacklevel=1)
        warnings.warn("a warning that says something else", UserWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(cli, "_run", warns)
    monkeypatch.delenv("VIMCERT_DEBUG", raising=False)
    with warnings.catch_warnings(record=True) as seen, pytest.raises(SystemExit):
        warnings.simplefilter("always")
        cli.main(["bounds", "--json"])
    shown = [str(w.message) for w in seen]
    assert shown == ["a warning that says something else"], shown  # only that one dropped


DASK_ARGS = ("--max-boxes", "40", "--workers", "2", "--json")


@pytest.mark.slow  # a Dask cluster's start-up: 10-30 s
def test_json_runs_on_dask_print_no_port_warnings() -> None:
    """A Dask run with the dashboard's port taken prints no "Port 8787" warning."""
    pytest.importorskip("distributed")
    import socket

    taken = socket.socket()
    try:
        taken.bind(("127.0.0.1", 8787))  # the dashboard's port, as on a machine running Dask
    except OSError:
        taken.close()
        taken = None  # already in use by someone else: the case this test wants anyway
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "vimcert", "bounds", "--robot", "planar2", *DASK_ARGS],
            capture_output=True,
            text=True,
            cwd=ROOT,
            timeout=300,
            check=False,
        )
    finally:
        if taken is not None:
            taken.close()
    assert proc.returncode in (0, 1), proc.stderr
    json.loads(proc.stdout)
    assert "8787" not in proc.stderr and "Port" not in proc.stderr, proc.stderr
