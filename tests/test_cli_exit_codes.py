"""One exit-code table per command: in every ``--help``, in docs/cli-contract.md, obeyed.

The table (:mod:`vimcert.cli.exit_codes`) says what 0 and 1 mean for each command; these
tests check that the help and the contract page print it, and that commands that used to
disagree with it (refute, simulate's fig3, bench) now follow it, each with a true and a
false case side by side.
"""

from __future__ import annotations

import json
import math
import re
import sys
import types
from pathlib import Path

import pytest
from conftest import ROOT, run_inproc

import vimcert.bench as bench
from vimcert.bench import Figure
from vimcert.cli.commands import COMMANDS
from vimcert.cli.exit_codes import COMMON, EXIT_CODES, epilog, markdown_table

CONTRACT = ROOT / "docs" / "cli-contract.md"
BEGIN, END = "<!-- exit-codes:begin -->", "<!-- exit-codes:end -->"


def test_every_command_has_a_row_for_every_code() -> None:
    assert set(EXIT_CODES) == set(COMMANDS)
    for command, rows in EXIT_CODES.items():
        assert 0 in rows and {2, 3, 4} <= set(rows), command
        assert all(rows[c] == COMMON[c] for c in (2, 3, 4)), command
        assert all(len(f"  {c}  {m}") <= 100 for c, m in rows.items()), command


def test_the_contract_page_shows_the_table() -> None:
    text = CONTRACT.read_text(encoding="utf-8")
    assert BEGIN in text and END in text, "docs/cli-contract.md lost its exit-code markers"
    block = text.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    assert block == markdown_table(), (
        "docs/cli-contract.md's exit-code table differs from vimcert.cli.exit_codes; "
        "paste markdown_table():\n" + markdown_table()
    )


@pytest.mark.parametrize("command", list(COMMANDS))
def test_help_ends_with_the_commands_exit_codes(
    capsys: pytest.CaptureFixture[str], command: str
) -> None:
    res = run_inproc(capsys, command, "--help")
    assert res.code == 0
    shown = res.stdout.split("Exit codes:", 1)
    assert len(shown) == 2, res.stdout
    for code, meaning in EXIT_CODES[command].items():
        assert re.search(rf"^\s+{code}\s+{re.escape(meaning)}$", shown[1], re.M), (code, meaning)
    assert epilog(command).startswith("\b\nExit codes:")


def test_refute_exits_0_when_refuted_and_1_when_not(capsys: pytest.CaptureFixture[str]) -> None:
    found = run_inproc(capsys, "refute", "park-choi-2020/theorem-2", "--json")
    assert found.code == 0 and found.json()["verdict"] == "refuted", found.stderr
    # damping that (12)'s rate at alpha = 0.9 cannot overcome: not refuted, which is exit 1
    none = run_inproc(
        capsys,
        *("refute", "park-choi-2020/theorem-2", "--robot", "planar2", "--alpha", "0.9"),
        *("--damping", "1", "--target-growth", "20", "--json"),
    )
    doc = none.json()
    assert none.code == 1 and doc["verdict"] != "refuted", (none.code, doc.get("verdict"))


def test_simulate_fig3_exits_1_for_its_failed_condition_and_safe_exits_0(
    capsys: pytest.CaptureFixture[str],
) -> None:
    paper = run_inproc(capsys, "simulate", "--scenario", "park-choi-fig3", "--t-end", "2", "--json")
    checks = paper.json()["checks"]
    assert paper.code == 1 and checks["cond12"] is False, checks
    safe = run_inproc(
        capsys, "simulate", "--scenario", "park-choi-fig3-safe", "--t-end", "0.5", "--json"
    )
    assert safe.code == 0 and all(safe.json()["checks"].values()), safe.json()["checks"]


def _fake_area(monkeypatch: pytest.MonkeyPatch, figures: list[Figure]) -> None:
    fake = types.ModuleType("vimcert.bench.fake")
    fake.figures = lambda quick: figures  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "vimcert.bench.fake", fake)
    monkeypatch.setattr(bench, "AREAS", (*bench.AREAS, "fake"))
    monkeypatch.setattr("vimcert.cli.bench_cmd.AREAS", bench.AREAS)


def test_bench_exits_0_on_a_missed_target_and_1_on_a_failed_measurement(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    slow = Figure("a rather long figure name that must not be cut", 3.0, "s", target="<= 1 s")
    _fake_area(monkeypatch, [replace_met(slow, False)])
    missed = run_inproc(capsys, "bench", "--area", "fake", "--json")
    assert missed.code == 0 and missed.json()["targets_missed"] == [slow.name]
    assert run_inproc(capsys, "bench", "--area", "fake", "--strict", "--json").code == 1
    table = run_inproc(capsys, "bench", "--area", "fake")
    assert slow.name in table.stdout and "…" not in table.stdout, table.stdout
    _fake_area(monkeypatch, [Figure("broken", math.nan, "s")])
    failed = run_inproc(capsys, "bench", "--area", "fake", "--json")
    assert failed.code == 1 and failed.json()["measurement_failed"] == ["broken"]


def replace_met(fig: Figure, met: bool) -> Figure:
    """``fig`` with ``meets_target`` set (Figure is frozen)."""
    from dataclasses import replace

    return replace(fig, meets_target=met)


def test_list_exits_0_and_an_unknown_kind_is_bad_input(
    capsys: pytest.CaptureFixture[str],
) -> None:
    res = run_inproc(capsys, "list", "scenarios", "--json")
    assert res.code == 0 and json.loads(res.stdout)["kind"] == "scenarios"
    assert run_inproc(capsys, "list", "gains").code == 2


def test_the_readme_points_at_the_table() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "docs/cli-contract.md" in text and "--help" in text
    assert Path(CONTRACT).is_file()
