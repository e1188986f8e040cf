"""The CLI contract (docs/cli-contract.md) under generated hostile inputs and injected faults.

The property test mutates valid gains files, scenarios and flags (types, shapes, magnitudes,
encodings, truncation, alias bombs, oversized files, FIFOs) and checks on every case: exit
code in {0, 1, 2}, no traceback, exactly one stderr line on bad input, exactly one JSON
document on stdout with --json, no stray files, a bounded time, and (the child runs under
RLIMIT_AS = 2 GB) a bounded memory. Most cases run in one child process through
:func:`vimcert.cli.main` in-process; a few run as real ``python -m vimcert`` processes.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest
from conftest import ROOT, CliResult, assert_one_line_error, run_inproc
from contract_support import (
    CASE_TIMEOUT_S,
    Case,
    Outcome,
    any_case,
    check_contract,
    limit_memory,
    listing,
    materialise,
)
from hypothesis import HealthCheck, given, settings

EXAMPLE = ROOT / "examples" / "park-choi-2link.yaml"


def _env(tmp: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("VIMCERT_DEBUG", None)
    env["VIMCERT_CACHE_DIR"] = str(tmp / "cache")
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _batch(tmp_path: Path, examples: int, seed: int) -> dict[str, Any]:
    out = tmp_path / "summary.json"
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tests" / "contract_support.py"),
            str(examples),
            str(seed),
            str(out),
        ],
        capture_output=True,
        text=True,
        env=_env(tmp_path),
        preexec_fn=limit_memory,
        timeout=60 + examples * CASE_TIMEOUT_S,
        check=False,
    )
    assert proc.returncode == 0 and out.exists(), proc.stdout[-3000:] + proc.stderr[-3000:]
    summary: dict[str, Any] = json.loads(out.read_text())
    assert summary["failure"] is None, summary["failure"]
    print(f"contract property: {summary}")  # the case counts, for the record (pytest -s)
    return summary


def test_generated_cases_hold_the_contract_in_process(tmp_path: Path) -> None:
    # the volume (4000 more cases) is test_many_more_generated_cases_hold_the_contract
    summary = _batch(tmp_path, examples=150, seed=20261215)
    assert summary["cases"] == 150
    # every family was exercised, and both accepted and refused inputs occurred
    assert min(summary["flag"], summary["verify"], summary["simulate"]) >= 25
    assert summary.get("exit_2", 0) >= 50
    assert summary.get("exit_0", 0) + summary.get("exit_1", 0) >= 10


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_many_more_generated_cases_hold_the_contract(tmp_path: Path, seed: int) -> None:
    assert _batch(tmp_path, examples=1000, seed=seed)["cases"] == 1000


def _run_process(argv: list[str], cwd: Path, env: dict[str, str]) -> Outcome:
    started = time.perf_counter()
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "vimcert", *argv],
            capture_output=True,
            text=True,
            cwd=cwd,
            env=env,
            preexec_fn=limit_memory,
            timeout=CASE_TIMEOUT_S,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return Outcome(-1, "", "", time.perf_counter() - started)
    return Outcome(proc.returncode, proc.stdout, proc.stderr, time.perf_counter() - started)


@settings(
    max_examples=6,
    deadline=None,
    database=None,
    derandomize=True,
    suppress_health_check=list(HealthCheck),
)
@given(case=any_case)
def test_generated_cases_hold_the_contract_as_processes(case: Case) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(tmp) / "case"
        where.mkdir()
        materialise(case, where)
        before = listing(where)
        outcome = _run_process(case.argv, where, _env(Path(tmp)))
        check_contract(case, outcome, before, listing(where))


# --- one test per class of the issue that the generator does not reach -----------------------


def test_fifo_is_refused_without_blocking(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    fifo = tmp_path / "gains.yaml"
    os.mkfifo(fifo)
    for argv in (["verify", str(fifo)], ["simulate", "--scenario", str(fifo)]):
        res = run_inproc(capsys, *argv, "--json")
        assert_one_line_error(res, 2, "FIFO")
        assert json.loads(res.stdout)["error"]["message"].endswith("not a regular file")


def test_error_with_json_is_one_json_document_and_one_stderr_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    bad = tmp_path / "g.yaml"
    bad.write_bytes(b"robot: planar2\n# caf\xe9\nK0: [1, 1]\nD: [1, 1]\n")
    res = run_inproc(capsys, "verify", str(bad), "--json")
    assert_one_line_error(res, 2, "not UTF-8")
    doc = json.loads(res.stdout)
    assert doc == {
        "error": {"kind": "gains", "message": res.stderr.strip()[len("vimcert: error: ") :]}
    }


def test_infeasible_design_with_json_gives_one_document(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(
        capsys,
        "design",
        "--condition",
        "paper-eq34",
        "--alpha",
        "0.9",
        "--kdot-max",
        "0.5",
        "--json",
    )
    assert_one_line_error(res, 1, "Eq. (12) binds")
    assert json.loads(res.stdout)["error"]["kind"] == "infeasible_design"


def test_budget_stopped_design_with_json_gives_one_document(
    capsys: pytest.CaptureFixture[str],
) -> None:
    res = run_inproc(capsys, "design", "--robot", "planar2", "--budget", "0.2", "--json")
    assert res.code == 1, res.stderr
    doc = json.loads(res.stdout)  # the gains document, or the infeasible/error document
    assert doc.get("status") in ("budget", "infeasible") or "budget" in doc["error"]["message"]


@pytest.mark.parametrize("device", ["/dev/full"])
def test_full_stdout_is_an_io_error_of_the_environment(device: str) -> None:
    with open(device, "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "vimcert", "verify", str(EXAMPLE), "--no-bisect", "--json"],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
            timeout=120,
            check=False,
        )
    assert proc.returncode == 4, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        "vimcert: error: cannot write to stdout: No space left on device "
        "(an I/O error of the environment)"
    ]


def test_closed_stdout_pipe_is_an_io_error_not_a_failed_check() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "vimcert", "verify", str(EXAMPLE), "--no-bisect", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader went away (`vimcert ... | head -c0`)
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 4, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "cannot write to stdout" in lines[0], err
    assert "Traceback" not in err and "Exception ignored" not in err


def _interrupt(argv: list[str], after_s: float) -> CliResult:
    proc = subprocess.Popen(
        [sys.executable, "-m", "vimcert", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        # a background job may inherit SIGINT ignored; the user's Ctrl-C is not ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    time.sleep(after_s)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return CliResult(proc.returncode, out, err)


def test_sigint_says_interrupted_in_one_line_and_one_json_document() -> None:
    res = _interrupt(
        ["simulate", "--scenario", "park-choi-fig5", "--backend", "pinocchio", "--json"], 4.0
    )
    assert_one_line_error(res, 2, "interrupted")
    assert json.loads(res.stdout) == {"error": {"kind": "interrupted", "message": "interrupted"}}


def test_an_interrupted_scs_solve_raises_keyboard_interrupt(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """SCS swallows SIGINT and reports status -5; the CLI turns that back into an interrupt."""
    import types

    from vimcert import cli

    class FakeSCS:
        def solve(self, *args: Any) -> dict[str, Any]:
            return {"info": {"status_val": self.status}}

    fake = types.ModuleType("scs")
    fake.SCS = FakeSCS  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "scs", fake)
    cli._interruptible_scs()
    solver = FakeSCS()
    solver.status = 1  # type: ignore[attr-defined]
    assert solver.solve()["info"]["status_val"] == 1
    solver.status = -5  # type: ignore[attr-defined]
    with pytest.raises(KeyboardInterrupt):
        solver.solve()


def test_native_prints_do_not_reach_stdout() -> None:
    """What a C library writes to fd 1 during a command is not part of the JSON document."""
    code = (
        "import os, sys\n"
        "from vimcert.cli import _native_stdout_silenced\n"
        "with _native_stdout_silenced():\n"
        "    os.write(1, b'Failure:interrupted\\n')\n"
        "    print('{\"ok\": true}')\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert json.loads(proc.stdout) == {"ok": True}


def test_simulate_write_failure_leaves_nothing_behind(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "run"
    (out / "summary.json").mkdir(parents=True)  # a directory where a file goes
    res = run_inproc(
        capsys,
        "simulate",
        "--scenario",
        "park-choi-fig3",
        "--t-end",
        "0.02",
        "--backend",
        "pinocchio",
        "--out",
        str(out),
    )
    assert_one_line_error(res, 2, "summary.json")
    assert listing(out) == {"summary.json"}


def test_failed_report_leaves_no_out_directory(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "new" / "reports"
    res = run_inproc(capsys, "report", "--derivation", "nope", "--out", str(out), "--json")
    assert_one_line_error(res, 2, "nope")
    assert json.loads(res.stdout)["error"]["kind"] == "report_input"
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize(("option", "value"), [("--dt", "1e-8"), ("--t-end", "1e5")])
def test_huge_simulation_logs_are_refused_before_allocating(
    capsys: pytest.CaptureFixture[str], option: str, value: str
) -> None:
    res = run_inproc(capsys, "simulate", "--scenario", "park-choi-fig3", option, value)
    assert_one_line_error(res, 2, "GB")


def test_huge_horizon_in_a_scenario_file_is_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    text = (ROOT / "examples" / "scenario-park-choi-fig3.yaml").read_text()
    path = tmp_path / "s.yaml"
    path.write_text(text.replace("t_end: 2.0", "t_end: 1e9"))
    res = run_inproc(capsys, "simulate", "--scenario", str(path))
    assert_one_line_error(res, 2, "shorten t_end or raise dt")


def test_huge_gains_matrix_is_refused_quickly(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    n = 2000
    rows = "[" + ", ".join("[" + ", ".join(["1.0"] * n) + "]" for _ in range(n)) + "]"
    path = tmp_path / "big.yaml"  # 20 MB
    path.write_text(f"robot: planar2\nK0: {rows}\nD: {rows}\n")
    started = time.perf_counter()
    assert_one_line_error(run_inproc(capsys, "verify", str(path)), 2, "bytes")
    small = tmp_path / "wide.json"  # under the byte and node limits, over the joint limit
    wide = [[1.0] * 100 for _ in range(100)]
    small.write_text(json.dumps({"robot": "planar2", "K0": wide, "D": wide}))
    res = run_inproc(capsys, "verify", str(small))
    assert_one_line_error(res, 2, "K0: 100 rows, but the robot has 2 joints")
    (tmp_path / "g64.json").write_text(  # at the joint limit, still checked against the robot
        json.dumps({"robot": "planar2", "K0": [[1.0] * 64] * 64, "D": [1.0] * 64})
    )
    assert_one_line_error(
        run_inproc(capsys, "verify", str(tmp_path / "g64.json")), 2, "has 2 joints"
    )
    small.write_text(json.dumps({"urdf": "arm.urdf", "K0": wide, "D": wide}))
    assert_one_line_error(run_inproc(capsys, "verify", str(small)), 2, "limit of 64 joints")
    assert time.perf_counter() - started < 60


def test_alias_bomb_is_refused_before_expansion(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    lines = ["a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for p, c in zip("abcdefghi", "bcdefghij"):
        lines.append(f"{c}: &{c} [" + ", ".join([f"*{p}"] * 10) + "]")
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\nrobot: planar2\nK0: *j\nD: [1, 1]\n")
    assert len(path.read_bytes()) < 1000
    res = run_inproc(capsys, "verify", str(path))
    assert_one_line_error(res, 2, "aliases are expanded")


def test_tiny_stiffness_is_refused_not_run_past_the_budget(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "g.yaml"
    path.write_text("robot: planar2\ncondition: iss\nK0: [1e-300, 1e-300]\nD: [20, 20]\n")
    res = run_inproc(capsys, "verify", str(path), "--budget", "5")
    assert_one_line_error(res, 2, "physical range")


def test_same_flag_rule_for_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (
        ["verify", str(EXAMPLE), "--tol", "0"],
        ["bounds", "--tol", "0"],
        ["design", "--tol", "0"],
    ):
        assert_one_line_error(run_inproc(capsys, *argv), 2, "'0' is not a number in [1e-12, 1)")


_SCS_SOLVE = """
import cvxpy as cp, numpy as np
from vimcert.cli import _interruptible_scs, _native_stdout_silenced
from vimcert.cli._common import quiet_stdout, result_stream
import scs
_interruptible_scs()
n = 200
X = cp.Variable((n, n), PSD=True)
C = np.random.default_rng(0).standard_normal((n, n))
problem = cp.Problem(cp.Minimize(cp.trace((C + C.T) @ X)), [cp.trace(X) == 1, cp.diag(X) <= 0.5])
print("solving", flush=True)
try:
    with _native_stdout_silenced(), quiet_stdout():
        try:
            problem.solve(solver="SCS", eps=1e-12, max_iters=10**7)
            print("finished", problem.status, file=result_stream())
        except KeyboardInterrupt:
            print("KeyboardInterrupt", file=result_stream())
except KeyboardInterrupt:
    print("late KeyboardInterrupt")
"""


@pytest.mark.slow
def test_sigint_inside_a_real_scs_solve_is_an_interrupt_and_prints_nothing() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-c", _SCS_SOLVE],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "solving"
    time.sleep(3.0)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=300)
    # without the wrapper: "Failure:interrupted" on stdout and cvxpy's generic SolverError
    assert out.strip() == "KeyboardInterrupt", out
