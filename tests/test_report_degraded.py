"""A section that could not be built is never silent: it is marked, and the command exits 1."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from report_support import quick_build

from vimcert.errors import InputError, SolverError
from vimcert.report.cache import ReportCache
from vimcert.report.context import PROFILES, BuildContext
from vimcert.report.model import Unavailable
from vimcert.report.sections._guard import guarded


def _ctx() -> BuildContext:
    return BuildContext("park-choi-2020", "park-choi-2020", PROFILES["quick"], ReportCache(None))


def test_an_engine_error_becomes_a_marked_section() -> None:
    def body(ctx: BuildContext):
        raise SolverError("CLARABEL", "numerical trouble", "designing gains")

    section = guarded("design", "Gain design", "cmd", _ctx(), body)
    assert section.facts["available"] is False
    assert "numerical trouble" in section.facts["reason"]
    assert isinstance(section.blocks[0], Unavailable)


def test_a_bug_is_not_swallowed_and_bad_input_is_re_raised() -> None:
    def bug(ctx: BuildContext):
        raise KeyError("a vimcert bug")

    def bad(ctx: BuildContext):
        raise InputError("bad gains file")

    with pytest.raises(KeyError):
        guarded("design", "Gain design", "cmd", _ctx(), bug)
    with pytest.raises(InputError):
        guarded("design", "Gain design", "cmd", _ctx(), bad)


def test_report_exits_1_naming_the_section_that_could_not_be_built(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import vimcert.cli.report_cmd as report_cmd
    from vimcert.cli.report_cmd import report

    built = quick_build()
    sections = tuple(
        dataclasses.replace(s, facts={"available": False, "reason": "solver failed"})
        if s.id == "design"
        else s
        for s in built.report.sections
    )
    degraded = dataclasses.replace(
        built, report=dataclasses.replace(built.report, sections=sections)
    )
    monkeypatch.setattr(report_cmd, "build_report", lambda options, **_: degraded)
    result = CliRunner().invoke(report, ["--out", str(tmp_path), "--json"])
    assert result.exit_code == 1
    doc = json.loads(result.stdout)
    assert doc["unavailable"] == {"design": "solver failed"}
    assert "section design could not be built: solver failed" in result.stderr
    assert (tmp_path / "park-choi-2020.html").is_file()
