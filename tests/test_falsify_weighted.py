"""The simulation cross-check of ``iss-weighted`` gains (issue 11's planar2 requirement).

Oracles: the certified bound itself, in the energy norm it is proved in (a trajectory above
it is a bug); deliberately shrunken claims through a modified gains file (the check must
then fail, and a 10x shrink that the Euclidean form alone misses must be caught by the
weighted form); the certified floor ``|x|_W^2 >= w |x|^2`` on every sample; and the design's
own infeasibility verdict for a requirement ten times larger.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from conftest import CliResult, run_inproc, run_verify_simulate

from vimcert.crosscheck import FalsifyBudget, falsify_gains
from vimcert.design.gainsfile import load_gains

#: The user's command (issue 11): planar2, |d| <= 5 N m, |x(0)| <= 0.2.
_DESIGN = ("design", "--robot", "planar2", "--k-min", "30", "--vmax", "16")
_OBJECTIVE = ("--objective", "damping-only")


@pytest.fixture(scope="module")
def gains_path(planar2_weighted_design: tuple[Path, int, Any]) -> Path:
    # _DESIGN with --d-max 5 --x0-max 0.2 and _OBJECTIVE, designed once for the session
    path, code, _ = planar2_weighted_design
    assert code == 0
    return path


@pytest.fixture(scope="module")
def verify_simulate(gains_path: Path) -> tuple[CliResult, Any]:
    """``verify --simulate --json`` on the design, and the falsification it ran (one run)."""
    return run_verify_simulate(gains_path)


@pytest.fixture(scope="module")
def result(verify_simulate: tuple[CliResult, Any]):
    return verify_simulate[1]


#: Without the worst-case batch: for checks of the norm bound, or of a claim the ordinary
#: scenarios already contradict (the worst-case inputs are tested where they are the point).
_NO_WORST_CASE = FalsifyBudget(worst_case_steps=0)


def _shrunk(gains_path: Path, tmp_path: Path, factor: float) -> Path:
    doc = yaml.safe_load(gains_path.read_text())
    doc["region"]["gamma"] /= factor
    doc["region"]["overshoot"] /= factor
    out = tmp_path / f"shrunk{factor:g}.yaml"
    out.write_text(yaml.safe_dump(doc))
    return out


def test_design_meets_the_requirement(gains_path: Path) -> None:
    doc = yaml.safe_load(gains_path.read_text())
    assert doc["condition"] == "iss-weighted" and doc["certified"] is True
    region = doc["region"]
    assert region["d_max"] >= 5.0 and region["x0_max"] >= 0.2
    assert region["gamma"] > 0 and region["decay_rate"] > 0 and region["w"] > 0


def test_every_scenario_inside_the_weighted_bound(result) -> None:
    bound = result.bound
    assert result.condition == "iss-weighted" and bound is not None
    assert bound.weight_floor is not None
    assert result.d_bar < bound.d_max and result.d_bar > 0.99 * bound.d_max
    assert result.scenarios and result.ok, result.verdict
    for row in result.scenarios:
        assert row["ratio_W"] <= 1.0 and row["ratio_euclidean"] <= 1.0, row
        assert row["ratio"] == max(row["ratio_W"], row["ratio_euclidean"])
        if row["x0_norm"] > 0:  # initial states on the certified boundary
            assert row["x0_norm"] == pytest.approx(bound.x0_max, rel=1e-12)
        assert row["d_sup_Nm"] <= result.d_bar
    # the certified floor |x|_W^2 >= w |x|^2 on every sample (the true H(q(t)) is used)
    run = result.run
    assert run is not None and run.w_norm is not None
    finite = np.isfinite(run.w_norm)
    assert np.all(run.w_norm[finite] ** 2 >= bound.weight_floor * run.x_norm[finite] ** 2)


def test_cli_verify_simulate_reports_inside(verify_simulate: tuple[CliResult, Any]) -> None:
    r = verify_simulate[0]
    assert r.code == 0, r.stderr
    sim = json.loads(r.stdout)["simulation"]
    assert sim["ok"] and sim["violations"] == 0
    assert sim["certified_bound"]["weight_floor"] > 0 and "|x|_W" in sim["assumptions"]["norm"]


@pytest.mark.slow  # the 10x smaller claim below is caught by default, with the same checks
def test_shrunken_claim_is_a_violation(gains_path: Path, tmp_path: Path) -> None:
    bad = falsify_gains(load_gains(_shrunk(gains_path, tmp_path, 100.0)))
    assert not bad.ok and bad.violations
    assert "VIOLATION" in bad.verdict


def test_weighted_form_is_the_sharper_test(gains_path: Path, tmp_path: Path, result) -> None:
    # a 10x smaller claim: the Euclidean form (measured worst ~0.02 of its bound) still
    # passes, the energy-norm form the certificate proves (worst ~0.5) must not
    worst_e = max(r["ratio_euclidean"] for r in result.scenarios)
    worst_w = max(r["ratio_W"] for r in result.scenarios)
    assert worst_e * 10 < 1.0 < worst_w * 10
    bad = falsify_gains(load_gains(_shrunk(gains_path, tmp_path, 10.0)), budget=_NO_WORST_CASE)
    assert not bad.ok and bad.violations
    assert "VIOLATION" in bad.verdict
    assert all(r["ratio_euclidean"] <= 1.0 for r in bad.scenarios)
    assert any(r["ratio_W"] > 1.0 for r in bad.violations)


def test_ten_times_the_requirement_is_infeasible(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "g10.yaml"
    r = run_inproc(capsys, *_DESIGN, "--d-max", "50", "--x0-max", "2", *_OBJECTIVE, "-o", str(out))
    assert r.code == 1, (r.code, r.stderr)
    line = r.stderr.strip()
    assert "infeasible" in line and "binds" in line and "\n" not in line
    assert not out.exists()
    rj = run_inproc(capsys, *_DESIGN, "--d-max", "50", "--x0-max", "2", *_OBJECTIVE, "--json")
    assert rj.code == 1
    doc = json.loads(rj.stdout)
    assert doc["status"] == "infeasible" and doc["certified"] is False
    assert "binds" in doc["binding"]


def test_variable_stiffness_envelope_inside_the_bound(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    # K in [30, 45] N m/rad with Kdot <= 2 mu K, mu = 0.5 1/s: the parametric and switching
    # families now run, all inside the envelope and rate the file states
    path = tmp_path / "gv.yaml"
    r = run_inproc(
        capsys,
        *_DESIGN, "--k-max", "45", "--kdot-max", "0.5", "--d-max", "2", "--x0-max", "0.2",
        *_OBJECTIVE, "-o", str(path),
    )  # fmt: skip
    assert r.code == 0, r.stderr
    res = falsify_gains(path, budget=_NO_WORST_CASE)
    assert res.stiffness.f_hi == pytest.approx(1.5) and res.stiffness.rate == pytest.approx(1.0)
    families: dict[str, float] = defaultdict(float)
    for row in res.scenarios:
        families[row["scenario"].split(" | ")[0]] = max(
            families[row["scenario"].split(" | ")[0]], row["ratio"]
        )
    assert any(k.startswith("parametric") for k in families)
    assert "extreme switching" in families
    assert res.ok, res.verdict


def test_energy_norm_matches_pinocchio_inertia() -> None:
    # |x|_W recorded by the batch against e^T K_lo e + e'^T H(q) e' with Pinocchio's CRBA
    from vimcert.crosscheck.batch import integrate_batch
    from vimcert.design.context import load_context
    from vimcert.robot import load_robot
    from vimcert.simulate.rigid_body import RigidBody

    ctx = load_context("planar2")
    robot = load_robot("planar2")
    body = RigidBody(robot.model.copy(), robot.to_pinocchio_q)
    q_d, D, B = np.array([0.3, -0.5]), np.diag([3.0, 2.0]), np.diag([30.0, 20.0])
    params = {
        "k_kind": np.array([0, 0]),
        "f0": np.array([1.0, 1.0]),
        "amp": np.array([0.0, 0.1]),
        "w": np.array([0.0, 5.0]),
        "f_cap": np.array([1.0, 1.2]),
        "d_kind": np.array([0, 3]),
        "d_dir": np.array([[0.0, 0.0], [0.6, 0.8]]),
        "d_freq": np.array([0.0, 4.0]),
        "d_bar": np.array([0.0, 2.0]),
        "x0": np.array([[0.2, -0.1, 0.0, 1.0], [0.0, 0.3, -1.5, 0.0]]),
    }
    kw = {"eps": 0.5, "dt": 1e-3, "steps": 300, "v_max": ctx.ws.v_max}
    run = integrate_batch(
        ctx.dyn, q_d, D, B, 0.0, params, q_min=ctx.ws.q_min, q_max=ctx.ws.q_max,
        keep_states=True, energy_weight=B, **kw,
    )  # fmt: skip
    assert run.states is not None and run.w_norm is not None
    for m in range(2):
        for k in range(0, 301, 50):
            e, v = run.states[m, k, :2], run.states[m, k, 2:]
            want = np.sqrt(e @ B @ e + v @ body.mass(q_d + e) @ v)
            assert run.w_norm[m, k] == pytest.approx(want, rel=1e-9)


def test_joint_bounds_hold_and_a_shrunken_one_is_caught(
    gains_path: Path, tmp_path: Path, result
) -> None:
    # the true per-joint bounds hold from rest, with each joint's peak within the target 5x
    # on at least the first joint's position (measured 0.47)
    joints = result.joints
    assert joints is not None and joints["violations"] == [] and joints["scenarios"] > 0
    assert 0.0 < joints["worst_ratio"] <= 1.0
    assert joints["ratio_position"][0] >= 0.2, joints
    # the speeds: the kinetic-energy bound (with the certified H <= H_up) against the linear
    # worst-case inputs (measured 0.216 and 0.144), which beat the reversed pushes on every
    # joint
    assert min(joints["ratio_speed"]) >= 0.13, joints["ratio_speed"]
    n = len(joints["ratio_position"])
    assert all("worst case for" in name for name in joints["worst_scenario"][n:]), joints
    # a claim twice too small for joint 1's position is a violation (the other joints kept)
    doc = yaml.safe_load(gains_path.read_text())
    doc["region"]["gamma_position"][0] *= 0.5 * joints["ratio_position"][0]
    bad_path = tmp_path / "joint.yaml"
    bad_path.write_text(yaml.safe_dump(doc))
    bad = falsify_gains(load_gains(bad_path), budget=_NO_WORST_CASE)
    assert bad.joints is not None and bad.joints["violations"] and not bad.ok
    assert bad.joints["ratio_position"][0] > 1.0
