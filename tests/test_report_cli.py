"""`vimcert report` on the command line: bad input exits 2 with one line and writes nothing.

Most cases call the CLI's ``main`` in this process (the same error contract, without a
second interpreter start-up); one runs a real process end to end.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, CliResult, assert_one_line_error
from report_support import CACHE_DIR, cli_env, quick_cli_run

from vimcert.cli import main


def _inproc(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, *args: str
) -> CliResult:
    monkeypatch.setenv("VIMCERT_CACHE_DIR", str(CACHE_DIR))
    monkeypatch.delenv("VIMCERT_DEBUG", raising=False)
    capsys.readouterr()
    try:
        main(["report", *args])
        code = 0
    except SystemExit as stop:
        code = int(stop.code or 0)
    out = capsys.readouterr()
    return CliResult(code, out.out, out.err)


def test_unwritable_out_exits_2_and_writes_nothing(tmp_path: Path) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    proc = subprocess.run(
        [sys.executable, "-m", "vimcert", "report", "--out", str(blocker / "reports"), "--quick"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=cli_env(),
        timeout=600,
        check=False,
    )
    assert_one_line_error(CliResult(proc.returncode, proc.stdout, proc.stderr), 2, "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


def test_out_that_is_a_file_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    result = _inproc(capsys, monkeypatch, "--out", str(blocker), "--quick")
    assert_one_line_error(result, 2, "is a file")
    assert blocker.read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


def test_unknown_derivation_exits_2_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    result = _inproc(capsys, monkeypatch, "--out", str(out), "--derivation", "no-such-paper")
    assert_one_line_error(result, 2, "no-such-paper")
    assert not out.exists() or list(out.iterdir()) == []


def test_missing_derivation_file_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    result = _inproc(
        capsys, monkeypatch, "--out", str(tmp_path), "--derivation", str(tmp_path / "missing.py")
    )
    assert_one_line_error(result, 2, "missing.py")
    assert list(tmp_path.iterdir()) == []


def test_json_run_writes_the_three_files() -> None:
    result, tmp_path = quick_cli_run()  # one run, shared with test_report_pdf
    assert result.code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert set(doc["paths"]) == {"html", "pdf", "json"}
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "park-choi-2020.html",
        "park-choi-2020.json",
        "park-choi-2020.pdf",
    ]
    assert doc["timings_s"]["total"] > 0
    assert (
        doc["verdicts"]["eq18"]
        == json.loads((tmp_path / "park-choi-2020.json").read_text())["verdicts"]["eq18"]
    )
