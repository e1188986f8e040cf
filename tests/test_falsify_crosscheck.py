"""The simulation cross-check of certified gains (vimcert.crosscheck).

Oracles: the certified ISS bound itself (a trajectory above it is a bug), an intentionally
wrong bound (the check must then fail), SciPy's adaptive integrator on Pinocchio's inertia
for the batch integrator, the scalar Mathieu multipliers of vimcert.refute for the n-dim
Floquet sweep, and a dense sampling of the rate condition for the admissible amplitude.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from conftest import CliResult, run_inproc, run_verify_simulate
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.crosscheck import FalsifyBudget, falsify_gains
from vimcert.crosscheck.batch import integrate_batch
from vimcert.crosscheck.families import RATE_SAFETY, parametric_amplitude
from vimcert.design import DesignSpec, design_gains, save_gains
from vimcert.design.gainsfile import gains_from_dict
from vimcert.refute.floquet import floquet_multipliers, mathieu_multipliers


def _design(condition: str) -> dict:
    spec = DesignSpec(
        condition=condition,
        objective="damping-only",
        k_min=(180.0, 120.0),
        margin=0.01 if condition == "iss" else 0.0,
    )
    res = design_gains(spec, robot="planar2")
    assert res.certified
    return res.gains_document(robot_key="robot", robot_value="planar2")


@pytest.fixture(scope="module")
def iss_doc(planar2_iss_design: Any) -> dict:
    # the spec of _design("iss"), designed once for the session
    return planar2_iss_design.gains_document(robot_key="robot", robot_value="planar2")


@pytest.fixture(scope="module")
def iss_verify_simulate(
    tmp_path_factory: pytest.TempPathFactory, iss_doc: dict
) -> tuple[CliResult, Any]:
    """``verify --simulate --no-bisect --json`` on the saved design, and its falsification."""
    path = tmp_path_factory.mktemp("iss") / "iss.yaml"
    save_gains(path, iss_doc)
    return run_verify_simulate(path, "--no-bisect")


@pytest.fixture(scope="module")
def iss_result(iss_verify_simulate: tuple[CliResult, Any]):
    return iss_verify_simulate[1]


def test_iss_design_stays_inside_its_certified_bound(iss_result) -> None:
    r = iss_result
    assert r.condition == "iss" and r.bound is not None
    assert len(r.scenarios) >= 20
    # every family is present: disturbances and initial states on the region's boundary
    kinds = {s["disturbance"] for s in r.scenarios}
    assert {"d = 0", "constant", "energy feedback"} <= kinds
    assert any(s["initial_state"].startswith("x0 on top") for s in r.scenarios)
    assert all(math.isclose(s["x0_norm"], r.bound.x0_max) or s["x0_norm"] == 0 for s in r.scenarios)
    for s in r.scenarios:
        assert s["ratio"] <= 1.0, s  # a trajectory above its certified bound is a bug
        assert not s["left_region"], s
    assert r.ok and r.violations == []
    assert r.worst is not None and 0.0 < r.worst["ratio"] <= 1.0
    assert not r.divergence.found and r.divergence.multiplier_fine < 1.0


def test_a_wrong_certified_bound_is_caught(iss_doc: dict, iss_result) -> None:
    assert iss_result.bound is not None
    wrong = replace(iss_result.bound, overshoot=iss_result.bound.overshoot / 100, gamma=1.0)
    r = falsify_gains(
        gains_from_dict(iss_doc),
        bound=wrong,
        budget=FalsifyBudget(max_scenarios=16, steps=400, divergence_steps=10),
    )
    assert not r.ok and r.violations
    assert all(v["ratio"] > 1.0 for v in r.violations)
    assert r.verdict.startswith("VIOLATION")


def test_same_inputs_same_numbers(iss_doc: dict) -> None:
    budget = FalsifyBudget(max_scenarios=12, steps=300, divergence_steps=10)
    a = falsify_gains(gains_from_dict(iss_doc), budget=budget).to_dict()
    b = falsify_gains(gains_from_dict(iss_doc), budget=budget).to_dict()
    a.pop("wall_s")
    b.pop("wall_s")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_paper_eq37_design_diverges_and_iss_with_same_k0_does_not(iss_result) -> None:
    r = falsify_gains(gains_from_dict(_design("paper-eq37")))
    d = r.divergence
    assert d.found, d.reason
    assert d.multiplier > 1.0 and d.multiplier_fine > 1.0
    assert d.growth_factor >= 2.0 and d.inside_region
    assert all(v >= 0 for v in d.margins.values()), d.margins  # Theorem 2's hypotheses hold
    assert r.verdict == "diverges inside the assumptions (finding)"
    assert not r.ok  # verify --simulate exits 1 on it
    # the schedule respects (12): a is the admissible amplitude at its frequency
    alpha = d.system["alpha"]
    assert d.schedule["a"] <= parametric_amplitude(
        (1 - alpha) / alpha, d.schedule["w_rad_s"], 1, math.inf
    )
    assert iss_result.stiffness.base.tolist() == d.schedule["K_base"]
    assert not iss_result.divergence.found


@settings(max_examples=40, deadline=None)
@given(
    rate=st.floats(0.01, 5.0),
    w=st.floats(0.1, 50.0),
    f_hi=st.one_of(st.just(math.inf), st.floats(1.001, 3.0)),
)
def test_parametric_amplitude_is_the_largest_admissible(rate: float, w: float, f_hi: float) -> None:
    theta = np.linspace(0.0, 2.0 * math.pi, 20001)

    def admissible(a: float) -> bool:
        f = 1.0 + a * (1.0 + np.cos(theta))
        fdot = -2.0 * a * w * np.sin(theta)
        return bool(np.all(fdot <= rate * f) and np.all(f <= f_hi + 1e-12))

    a = parametric_amplitude(rate, w, 1.0, f_hi)
    assert admissible(a)
    assert not admissible(a / RATE_SAFETY * 1.01)


def test_floquet_matches_the_scalar_mathieu_oracle() -> None:
    h, delta, k, a, w = 2.0, 0.01, 3.0, 0.05, math.sqrt(3.0 * 1.05 / 2.0)
    mine = floquet_multipliers(
        np.array([[h]]), np.array([[delta]]), np.array([[k]]), np.array([a]), np.array([w]), 400
    )[0]
    oracle = mathieu_multipliers(
        np.array([h]),
        np.array([delta]),
        np.array([k * (1 + a)]),
        np.array([a / (1 + a)]),
        np.array([w]),
        steps=400,
    )[0]
    assert mine > 1.0 and abs(mine - oracle) < 1e-7


def test_batch_integrator_matches_scipy_on_pinocchio_inertia() -> None:
    from scipy.integrate import solve_ivp

    from vimcert.design.context import load_context
    from vimcert.robot import load_robot
    from vimcert.simulate.rigid_body import RigidBody

    ctx = load_context("planar2")
    robot = load_robot("planar2")
    body = RigidBody(robot.model.copy(), robot.to_pinocchio_q)
    q_d, D, B = np.array([0.3, -0.5]), np.diag([0.7, 0.3]), np.diag([180.0, 120.0])
    x0 = np.array([0.1, -0.05, 0.0, 0.2])
    d = np.array([0.5, -0.2])
    params = {
        "k_kind": np.array([0]),
        "f0": np.array([1.0]),
        "amp": np.array([0.01]),
        "w": np.array([7.0]),
        "f_cap": np.array([1.02]),
        "d_kind": np.array([1]),
        "d_dir": d[None] / np.linalg.norm(d),
        "d_freq": np.zeros(1),
        "d_bar": np.array([np.linalg.norm(d)]),
        "x0": x0[None],
    }
    run = integrate_batch(
        ctx.dyn,
        q_d,
        D,
        B,
        0.0,
        params,
        eps=0.0,
        dt=1e-3,
        steps=1000,
        v_max=ctx.ws.v_max,
        q_min=ctx.ws.q_min,
        q_max=ctx.ws.q_max,
        keep_states=True,
    )

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        e, v = y[:2], y[2:]
        K = (1.0 + 0.01 * (1.0 + math.cos(14.0 * t))) * B
        return np.concatenate([v, np.linalg.solve(body.mass(q_d + e), d - D @ v - K @ e)])

    sol = solve_ivp(rhs, (0.0, 1.0), x0, method="DOP853", rtol=1e-11, atol=1e-13, t_eval=run.t)
    assert run.states is not None
    # RK4 at omega dt ~ 0.05: a wrong model or tableau would be off by far more
    assert np.max(np.abs(run.states[0] - sol.y.T)) < 1e-5


def test_verify_simulate_cli_json_and_violation_exit(
    capsys: pytest.CaptureFixture[str],
    tmp_path,
    iss_doc: dict,
    iss_verify_simulate: tuple[CliResult, Any],
) -> None:
    out = iss_verify_simulate[0]
    assert out.code == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["simulation"]["ok"] and doc["simulation"]["verdict"] == "inside the certified bound"
    # a file whose stated bound is far too tight: the simulation contradicts it
    bad = {**iss_doc, "iss": {**iss_doc["iss"], "gamma": 1e-3, "p2": iss_doc["iss"]["p1"]}}
    path = tmp_path / "iss.yaml"
    save_gains(path, bad)
    out = run_inproc(capsys, "verify", str(path), "--simulate", "--no-bisect", "--json")
    assert out.code == 1, out.stderr
    assert json.loads(out.stdout)["simulation"]["violations"] > 0


def test_schedules_stay_inside_the_envelope_and_rate() -> None:
    """Every sampled K(t) = f(t) K_lo of a varying design obeys 1 <= f <= f_hi and f' <= r f."""
    doc = {
        "robot": "planar2",
        "workspace": {"vmax": [6.0, 15.0]},
        "condition": "iss",
        "K0": [[90.0, 0.0], [0.0, 90.0]],
        "D": [[20.0, 0.0], [0.0, 20.0]],
        "K_lo": [[90.0, 0.0], [0.0, 90.0]],
        "K_hi": [[240.0, 0.0], [0.0, 240.0]],
        "eps": 2.0,
        "mu": 1.0,
        "margin": 0.01,
        # a deliberately generous bound: this test is about the schedules, not the bound
        "iss": {"gamma": 1e6, "p1": 1.0, "p2": 1.0, "d_max": 0.5, "x0_max": 0.05},
    }
    r = falsify_gains(
        gains_from_dict(doc),
        budget=FalsifyBudget(max_scenarios=400, steps=1500, divergence_steps=10),
    )
    assert r.run is not None
    kinds = {s["stiffness"].split(" mode")[0] for s in r.scenarios}
    assert {"K_lo constant", "K_hi constant", "parametric", "extreme switching"} <= kinds
    f, dt = r.run.factors, float(r.work["dt_s"])
    assert np.nanmin(f) >= 1.0 - 1e-12 and np.nanmax(f) <= r.stiffness.f_hi * (1 + 1e-12)
    rate = r.stiffness.rate
    assert rate == pytest.approx(2.0)
    growth = np.diff(f, axis=1) / dt
    # between samples: growth at most r f (to RK4's local error), any drop allowed
    assert np.nanmax(growth - rate * f[:, 1:]) <= 1e-6 * rate
    switching = [i for i, s in enumerate(r.scenarios) if s["stiffness"] == "extreme switching"]
    assert switching and np.nanmax(f[switching]) > 1.5  # it really pumps up to its cap
    assert np.any(np.diff(f[switching], axis=1) < -0.1)  # and drops


@pytest.mark.parametrize("gamma", ["abc", -1.0])
def test_a_nonsense_bound_is_one_line_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path, iss_doc: dict, gamma
) -> None:
    from conftest import assert_one_line_error

    path = tmp_path / "bad.yaml"
    save_gains(path, {**iss_doc, "iss": {**iss_doc["iss"], "gamma": gamma}})
    assert_one_line_error(
        run_inproc(capsys, "verify", str(path), "--simulate", "--no-bisect"), 2, "iss block"
    )
