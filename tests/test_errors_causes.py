"""Error classes by cause: bad input exits 2, a failed check 1, the report's own failure 3."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from conftest import assert_one_line_error, run_inproc

import vimcert.errors as errors
from vimcert.errors import (
    CheckFailed,
    InputError,
    ReportError,
    ReportInputError,
    SolverError,
    VimcertError,
)
from vimcert.report.cache import ReportCache
from vimcert.report.context import PROFILES, BuildContext
from vimcert.report.model import Unavailable
from vimcert.report.sections._guard import guarded


def test_every_error_class_has_the_code_of_its_cause() -> None:
    classes = [
        getattr(errors, name)
        for name in errors.__all__
        if isinstance(getattr(errors, name), type)
        and issubclass(getattr(errors, name), VimcertError)
    ]
    for cls in classes:
        if issubclass(cls, CheckFailed):
            assert cls.exit_code == 1, cls
        elif issubclass(cls, InputError):
            assert cls.exit_code == 2, cls
        elif issubclass(cls, ReportError):
            assert cls.exit_code == 3, cls
    assert ReportInputError.exit_code == 2 and issubclass(ReportInputError, InputError)
    # the report's own failure is not the user's input: a section is not re-raised as exit 2
    assert ReportError.exit_code == 3 and not issubclass(ReportError, InputError)
    assert SolverError.exit_code == 2 and not issubclass(SolverError, InputError)


def _ctx() -> BuildContext:
    return BuildContext("park-choi-2020", "park-choi-2020", PROFILES["quick"], ReportCache(None))


@pytest.mark.parametrize(
    ("raised", "shown"),
    [
        (ReportError("the shipped example file x.yaml is missing"), True),
        (CheckFailed("the design did not certify"), True),
        (ReportInputError("report entry 'engineer': needs a robot"), False),
    ],
)
def test_a_section_shows_its_own_failure_and_re_raises_bad_input(
    raised: VimcertError, shown: bool
) -> None:
    def body(ctx: BuildContext) -> Any:
        raise raised

    if not shown:
        with pytest.raises(ReportInputError):
            guarded("engineer", "Engineer", "cmd", _ctx(), body)
        return
    section = guarded("engineer", "Engineer", "cmd", _ctx(), body)
    assert section.facts["available"] is False
    assert isinstance(section.blocks[0], Unavailable)


@pytest.mark.parametrize(
    ("raised", "code"),
    [
        (ReportError("typst could not typeset the report: boom"), 3),
        (ReportInputError("unknown derivation 'nope'"), 2),
    ],
)
def test_the_report_command_exits_by_cause(
    raised: VimcertError,
    code: int,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
) -> None:
    import vimcert.cli.report_cmd as report_cmd

    def fail(*args: Any, **kwargs: Any) -> Any:
        raise raised

    monkeypatch.setattr(report_cmd, "build_report", fail)
    out = tmp_path / "out"
    result = run_inproc(capsys, "report", "--out", str(out))
    assert_one_line_error(result, code, raised.message.split(":")[0])
    assert not out.exists()  # nothing half-written


def test_an_unknown_derivation_is_bad_input(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    result = run_inproc(
        capsys, "report", "--derivation", "no-such-derivation", "--out", str(tmp_path / "o")
    )
    assert_one_line_error(result, 2, "unknown derivation")


def test_an_unwritable_out_directory_is_bad_input(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    target = tmp_path / "file"
    target.write_text("not a directory")
    result = run_inproc(capsys, "report", "--out", str(target))
    assert_one_line_error(result, 2, "--out")
