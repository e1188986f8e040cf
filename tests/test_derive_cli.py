"""`vimcert derive` as a real process: JSON contract, exit codes, one-line errors."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from conftest import CliResult, assert_one_line_error, run_cli

from vimcert.cli import main

USER_PROOF = """
from vimcert.proof import Derivation, certificate, square
P = Derivation("young", "Young's inequality, 2 x^T K y <= x^T K x + y^T K y")
x, y = P.vectors("x y")
K = P.matrix("K", pd=True)
T = P.theorem("young")
T.start("lhs", 2 * x.T * K * y)
T.step("expand", "=", x.T * K * y + y.T * K * x)
T.step("young", "<=", x.T * K * x + y.T * K * y, hint=certificate(square(1, x - y, K)))
"""


def run_inproc(capsys: pytest.CaptureFixture[str], *args: str) -> CliResult:
    """The CLI's ``main`` in this process (same error contract, no interpreter start-up)."""
    capsys.readouterr()
    try:
        main(list(args))
        code = 0
    except SystemExit as stop:
        code = int(stop.code or 0)
    out = capsys.readouterr()
    return CliResult(code, out.out, out.err)


def _write(tmp_path: Path, body: str, name: str = "proof.py") -> str:
    p = tmp_path / name
    p.write_text(body, encoding="utf-8")
    return str(p)


def test_park_choi_json_contract(capsys: pytest.CaptureFixture[str]) -> None:
    # in this process: the real process is test_bad_file_as_a_real_process's point
    r = run_inproc(capsys, "derive", "park-choi-2020", "--json")
    assert r.code == 1, r.stderr
    doc = r.json()
    assert doc["derivation"] == "park-choi-2020"
    steps = {s["id"]: s for s in doc["steps"]}
    eq18 = steps["eq18"]
    assert eq18["relation"] == "<=" and eq18["verdict"] == "refuted" and eq18["chain"] == "broken"
    ce = eq18["counterexample"]
    assert ce["n"] == 1
    Fraction(ce["lhs"]), Fraction(ce["rhs"])  # rational strings
    assert Fraction(ce["lhs"]) > Fraction(ce["rhs"])
    assert isinstance(ce["values"]["x1"], list) and isinstance(ce["values"]["K"][0], list)
    assert 0 < Fraction(ce["values"]["alpha"]) < 1
    assert steps["eq17"]["verdict"] == "verified" and steps["eq17"]["chain"] == "intact"
    assert steps["eq19"]["verdict"] == "verified" and steps["eq19"]["chain"] == "broken"
    assert steps["eq33"]["verdict"] == "refuted"
    assert steps["eq31-sym"]["verdict"] == "inconsistent"
    assert steps["eq31-sym"]["witness"]["broken"] == "Kdot = Kdot^T"
    theorems = {t["id"]: t for t in doc["theorems"]}
    assert theorems["theorem-2"] == {
        **theorems["theorem-2"],
        "verdict": "not proven",
        "first_broken_step": "eq18",
    }
    assert theorems["case-1"]["first_broken_step"] == "eq33"
    assert r.stderr.strip() == ""


def test_corrected_iss_exits_zero_with_table(capsys: pytest.CaptureFixture[str]) -> None:
    r = run_inproc(capsys, "derive", "corrected-iss")
    assert r.code == 0, r.stderr
    assert "iss-bound" in r.stdout and "verified" in r.stdout and "proven" in r.stdout
    assert "refuted" not in r.stdout


def test_single_step(capsys: pytest.CaptureFixture[str]) -> None:
    r = run_inproc(capsys, "derive", "park-choi-2020", "--step", "eq18", "--json")
    assert r.code == 1
    doc = r.json()
    assert [s["id"] for s in doc["steps"]] == ["eq18"]
    assert doc["steps"][0]["verdict"] == "refuted"


def test_user_derivation(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    r = run_inproc(capsys, "derive", _write(tmp_path, USER_PROOF), "--json")
    assert r.code == 0, r.stderr
    assert [s["verdict"] for s in r.json()["steps"]] == ["verified", "verified"]
    wrong = USER_PROOF.replace("square(1, x - y, K)", "square(1, x + y, K)")
    r = run_inproc(capsys, "derive", _write(tmp_path, wrong, "wrong.py"), "--json")
    assert r.code == 1
    assert r.json()["steps"][1]["verdict"] == "inconclusive"
    false = USER_PROOF.replace('<=", x.T * K * x + y.T * K * y', '<=", x.T * K * x')
    r = run_inproc(capsys, "derive", _write(tmp_path, false, "false.py"), "--json")
    assert r.code == 1
    assert r.json()["steps"][1]["verdict"] == "refuted"


@pytest.mark.parametrize(
    ("body", "contains"),
    [
        (USER_PROOF.replace("T.start(", "T.start(("), "syntax error"),
        (USER_PROOF.replace("2 * x.T * K * y)", "2 * z.T * K * y)"), "unknown symbol z"),
        (USER_PROOF.replace('T.step("expand", "=", ', 'T.step("expand", '), "no relation"),
        (
            USER_PROOF.replace(
                'T = P.theorem("young")',
                'a = P.scalar("a")\nT = P.theorem("young")\nT.assume(0 < a, a < 0)',
            ),
            "contradictory",
        ),
        ("x = 1\n", "exactly one Derivation"),
    ],
    ids=["syntax", "unknown-symbol", "no-relation", "contradictory", "no-derivation"],
)
def test_bad_derivation_files(
    tmp_path: Path, body: str, contains: str, capsys: pytest.CaptureFixture[str]
) -> None:
    r = run_inproc(capsys, "derive", _write(tmp_path, body))
    assert_one_line_error(r, 2, contains)


def test_bad_file_as_a_real_process(tmp_path: Path) -> None:
    r = run_cli("derive", _write(tmp_path, USER_PROOF.replace("2 * x.T", "2 * q.T")))
    assert_one_line_error(r, 2, "unknown symbol q")


def test_unknown_name_and_step(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert_one_line_error(run_inproc(capsys, "derive", "no-such-proof"), 2, "unknown derivation")
    assert_one_line_error(
        run_inproc(capsys, "derive", _write(tmp_path, USER_PROOF), "--step", "eq99"), 2, "no step"
    )


def test_pytest_helper_names_broken_step_and_counterexample(tmp_path: Path) -> None:
    from vimcert.proof.testing import assert_derivation_holds, assert_step

    assert_derivation_holds(_write(tmp_path, USER_PROOF))
    false = USER_PROOF.replace('<=", x.T * K * x + y.T * K * y', '<=", x.T * K * x')
    false_path = _write(tmp_path, false, "false.py")
    with pytest.raises(AssertionError) as info:
        assert_derivation_holds(false_path)
    msg = str(info.value)
    assert "step young" in msg and "refuted" in msg and "counterexample n=" in msg
    with pytest.raises(AssertionError, match="expected verified"):
        assert_step(false_path, "young")  # the same file: its child's document is replayed


def test_shipped_names_found() -> None:
    from vimcert.proof import shipped_names

    assert {"park-choi-2020", "corrected-iss"} <= set(shipped_names())


def test_module_printing_at_import_keeps_json_clean(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    path = _write(tmp_path, "print('hello from the module')\n" + USER_PROOF)
    r = run_inproc(capsys, "derive", path, "--json")
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["ok"] is True  # exactly one JSON document
    assert "hello from the module" in r.stderr


@pytest.mark.parametrize("code", ["0", "1", "'bye'"])
def test_module_calling_sys_exit_is_a_bad_derivation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], code: str
) -> None:
    path = _write(tmp_path, f"import sys\nsys.exit({code})\n" + USER_PROOF)
    r = run_inproc(capsys, "derive", path, "--json")
    assert r.code == 2 and "sys.exit" in r.stderr


def test_unsupported_construct_is_not_exit_3(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    body = """
import sympy as sp
from vimcert.proof import Derivation
P = Derivation("odd")
x = P.vector("x")
K = P.matrix("K")
T = P.theorem("t")
T.start("a", x.T * sp.HadamardProduct(K, K) * x)
T.step("b", "=", x.T * sp.HadamardProduct(K, K).T * x)
"""
    r = run_inproc(capsys, "derive", _write(tmp_path, body), "--json")
    assert r.code in (1, 2), r.stderr
