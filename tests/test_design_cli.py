"""`vimcert design` / `vimcert verify`: round trip, exit codes, bad files, solver failures."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cvxpy as cp
import numpy as np
import pytest
import yaml
from conftest import assert_one_line_error, run_cli, run_inproc

from vimcert.conditions import IssCertificate
from vimcert.design import DesignSpec, gains_from_dict, load_gains, solve
from vimcert.design.context import load_context
from vimcert.design.sdp import DesignSDP
from vimcert.design.synthesis import design_samples
from vimcert.errors import GainsError, SolverError

ROOT = Path(__file__).resolve().parents[1]


def test_design_then_verify_round_trip(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "g.yaml"
    res = run_inproc(
        capsys,
        "design",
        "--robot",
        "planar2",
        "--condition",
        "iss",
        "--k-min",
        "180,120",
        "--objective",
        "damping-only",
        "--margin",
        "0.01",
        "--eps",
        "0.002",
        "--budget",
        "20",
        "-o",
        str(out),
        "--json",
    )
    assert res.code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["certified"] is True and doc["status"] == "certified"
    for key in (
        "robot",
        "workspace",
        "condition",
        "eps",
        "mu",
        "K0",
        "D",
        "margins",
        "status",
        "certified",
        "iterations",
        "solvers",
        "iss",
        "eps_table",
    ):
        assert key in doc, key
    assert (
        doc["solvers"]["clarabel"]["objective"] is not None
        and doc["solvers"]["scs"]["objective"] is not None
    )
    saved = yaml.safe_load(out.read_text())
    assert saved["D"] == doc["D"]
    ver = run_inproc(capsys, "verify", str(out), "--json", "--budget", "5")
    assert ver.code == 0, ver.stdout
    vdoc = json.loads(ver.stdout)
    assert vdoc["ok"] is True
    (check,) = vdoc["checks"]
    assert check["condition"] == "iss" and check["vmax_range"]["certified_vmax"] >= 2.0 * 0.98


def test_verify_fails_with_worst_state(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc = yaml.safe_load((ROOT / "examples" / "park-choi-2link.yaml").read_text())
    doc["D"] = [[0.05, 0.0], [0.0, 0.05]]
    doc["K0"] = [[1.0, 0.0], [0.0, 1.0]]
    path = tmp_path / "weak.yaml"
    path.write_text(yaml.safe_dump(doc))
    res = run_inproc(capsys, "verify", str(path), "--condition", "paper-eq34", "--budget", "10")
    assert res.code == 1
    assert "paper-eq34 fails; worst state q=" in " ".join(res.stdout.split())
    js = run_inproc(
        capsys, "verify", str(path), "--condition", "paper-eq34", "--budget", "10", "--json"
    )
    check = json.loads(js.stdout)["checks"][0]
    assert check["ok"] is False and check["worst_state"]["qd"] is not None
    assert 0 < check["vmax_range"]["certified_vmax"] < 2.0  # a smaller speed bound does certify


def test_paper_2link_verifies_with_vmax_ranges(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(
        capsys,
        "verify",
        str(ROOT / "examples" / "park-choi-2link.yaml"),
        "--condition",
        "paper-eq34",
        "--condition",
        "paper-eq12",
        "--json",
        "--budget",
        "10",
    )
    doc = json.loads(res.stdout)
    assert res.code == 0
    eq34, eq12 = doc["checks"]
    assert eq34["vmax_range"]["certified_vmax"] > 2.0
    assert eq34["vmax_range"]["certified_vmax"] < eq34["vmax_range"]["refuted_vmax"]
    assert eq12["vmax_range"]["certified_vmax"] == "inf"


def test_infeasible_design_exits_1_with_binding_message(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(
        capsys,
        "design",
        "--robot",
        "planar2",
        "--condition",
        "iss",
        "--k-min",
        "180,120",
        "--margin",
        "5",
        "--eps",
        "0.1",
        "--budget",
        "10",
    )
    assert_one_line_error(res, code=1, contains="margin binds")
    assert "--margin <=" in res.stderr


def test_infeasible_alpha_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(
        capsys, "design", "--condition", "paper-eq34", "--alpha", "0.9", "--kdot-max", "0.5"
    )
    assert_one_line_error(res, code=1, contains="Eq. (12) binds")
    assert "alpha <= 0.5" in res.stderr


BAD = [
    ({"K0": [[1.0, 0.5], [0.0, 1.0]]}, "not symmetric"),
    ({"D": [[1.0, 0.0], [0.0, -1.0]]}, "not positive definite"),
    ({"alpha": 1.5}, "outside (0, 1)"),
    ({"eps": -0.1}, "must be > 0"),
    (
        {
            "K0": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            "D": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        },
        "joints",
    ),
    ({"robot": None}, "missing 'robot'"),
    ({"robot": "no-such-arm"}, "unknown robot"),
    ({"bogus": 1}, "unknown key"),
]


@pytest.mark.parametrize(("patch", "message"), BAD)
def test_bad_gains_files_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], patch: dict[str, Any], message: str
) -> None:
    doc = yaml.safe_load((ROOT / "examples" / "park-choi-2link.yaml").read_text())
    doc.update(patch)
    doc = {k: v for k, v in doc.items() if v is not None}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    res = run_inproc(capsys, "verify", str(path), "--no-bisect")
    assert_one_line_error(res, code=2, contains=message)


def test_bad_file_exit_2_as_a_process(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("robot: planar2\nK0: [[1, 2], [3, 4]]\nD: [[1, 0], [0, 1]]\nalpha: 0.5\n")
    assert_one_line_error(run_cli("verify", str(path)), code=2, contains="not symmetric")


def test_missing_file_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "verify", str(tmp_path / "missing.yaml"))
    assert_one_line_error(res, code=2, contains="missing.yaml")


def test_gains_file_validation_accepts_the_examples() -> None:
    two = load_gains(ROOT / "examples" / "park-choi-2link.yaml", n=2)
    assert np.allclose(two.gains.K0, np.diag([180.0, 120.0])) and np.allclose(
        two.gains.D, 20 * np.eye(2)
    )
    six = load_gains(ROOT / "examples" / "park-choi-6dof.yaml", n=6)
    assert np.allclose(six.gains.K0, 80 * np.eye(6)) and np.allclose(six.gains.D, 0.8 * np.eye(6))
    assert six.gains.alpha == 0.75
    with pytest.raises(GainsError, match="envelope"):
        gains_from_dict(
            {
                "robot": "planar2",
                "K0": [[1, 0], [0, 1]],
                "D": [[1, 0], [0, 1]],
                "K_lo": [[2, 0], [0, 2]],
            }
        )


@pytest.fixture(scope="module")
def small_sdp() -> DesignSDP:
    ctx = load_context("planar2")
    spec = DesignSpec("iss", k_min=(50.0,), margin=0.01)
    return DesignSDP(IssCertificate(), spec, 2, design_samples(ctx, 3, 0))


def test_forced_clarabel_failure_is_wrapped(small_sdp: DesignSDP) -> None:
    with pytest.raises(
        SolverError,
        match=r"CLARABEL failed.*(max|iter|inaccurate|infeasible_inaccurate|user_limit)",
    ):
        small_sdp.solve(0.05, options={"max_iter": 1}, fallback=None)


def test_clarabel_exception_is_wrapped_and_scs_falls_back(
    small_sdp: DesignSDP, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = cp.Problem.solve

    def broken(self: cp.Problem, *args: Any, **kwargs: Any) -> Any:
        if kwargs.get("solver") == "CLARABEL":
            raise cp.error.SolverError("Solver 'CLARABEL' failed. Try another solver.")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(cp.Problem, "solve", broken)
    sol = small_sdp.solve(0.05)  # falls back to SCS
    assert sol.stats.solver == "SCS" and sol.gains is not None
    with pytest.raises(SolverError, match="CLARABEL"):
        small_sdp.solve(0.05, fallback=None)
    x = cp.Variable()
    with pytest.raises(SolverError):
        solve(cp.Problem(cp.Minimize(x), [x >= 1]), fallback=None)


def test_user_urdf_design_and_verify(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text((ROOT / "tests" / "data" / "serial_rpy.urdf").read_text())
    out = tmp_path / "arm-gains.yaml"
    res = run_inproc(
        capsys,
        "design",
        "--urdf",
        str(urdf),
        "--vmax",
        "0.5",
        "--condition",
        "paper-eq34",
        "--alpha",
        "0.5",
        "--budget",
        "40",
        "-o",
        str(out),
        "--json",
    )
    assert res.code == 0, res.stdout[-2000:]
    doc = yaml.safe_load(out.read_text())
    assert doc["urdf"] == str(urdf) and doc["certified"] is True
    ver = run_inproc(capsys, "verify", str(out), "--budget", "40", "--no-bisect", "--json")
    assert ver.code == 0, ver.stdout[-2000:]
