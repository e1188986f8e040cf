"""`refute` on Park–Choi Theorem 2: it must find diverging systems that meet every hypothesis."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import assert_one_line_error, run_inproc
from scipy.integrate import solve_ivp

from vimcert.errors import InputError
from vimcert.refute import ParametricSchedule, max_amplitude, refute_theorem
from vimcert.refute.search import verify_scalar_counterexample

THM = "park-choi-2020/theorem-2"


@pytest.mark.parametrize("alpha", [0.25, 0.5, 0.75, 0.9])
@pytest.mark.parametrize("damping", [0.01, 2.0])
def test_refute_finds_divergence(alpha: float, damping: float) -> None:
    r = refute_theorem(THM, alpha=alpha, damping=damping, target_growth=100.0)
    assert r.verdict == "refuted", r.reason
    assert set(r.hypotheses_margin) >= {"cond12", "cond13", "K_symmetric_pd", "H_spd"}
    assert all(m >= 0 for m in r.hypotheses_margin.values())
    assert all(m >= 0 for m in r.analytic_margin.values())
    assert r.dt_check["rel_change"] < 0.01
    assert r.system["D"] == [[damping]]
    # Independent re-check: SciPy's integrator on the reported system, and (12) on a dense
    # grid straight from the formula (not from the engine's samples).
    s = r.schedule
    assert s is not None
    h, k0, c = r.system["H"][0][0], s.K0[0, 0], (1 - alpha) / alpha
    t = np.linspace(0, r.horizon_s, 200001)
    K = k0 * (1 + s.a * np.cos(2 * s.w * t + s.phi))
    Kdot = -2 * s.a * s.w * k0 * np.sin(2 * s.w * t + s.phi)
    assert np.all(Kdot - c * K <= 0)
    sol = solve_ivp(
        lambda tt, y: [
            y[1],
            -(k0 * (1 + s.a * math.cos(2 * s.w * tt + s.phi)) * y[0] + damping * y[1]) / h,
        ],
        (0, r.horizon_s),
        [0.1, 0.0],
        rtol=1e-10,
        atol=1e-12,
        dense_output=True,
    )
    period = math.pi / s.w
    tail = np.linspace(r.horizon_s - period, r.horizon_s, 400)
    growth = np.abs(sol.sol(tail)[0]).max() / 0.1
    assert growth > 100.0
    assert abs(growth - r.growth_factor) / r.growth_factor < 0.01


def test_amplitude_limit_is_exact() -> None:
    alpha, w = 0.6, 1.3
    c = (1 - alpha) / alpha
    a = max_amplitude(alpha, w)
    t = np.linspace(0, math.pi / w, 100001)
    for factor, ok in ((1 - 1e-6, True), (1 + 1e-3, False)):
        s = ParametricSchedule(np.array([[2.0]]), a * factor, w)
        rate = (s.Kdot(t) - c * s.K(t))[:, 0, 0]
        assert bool(np.all(rate <= 0)) is ok
        assert (s.analytic_rate_margin(alpha) >= 0) is ok


def test_audit_counterexample_grows_as_stated() -> None:
    s = ParametricSchedule(np.array([[1.0]]), 0.1357, 1.0)
    r = verify_scalar_counterexample(0.75, 1.0, 0.01, s, horizon=400.0, dt=0.02)
    assert r.verdict == "refuted"
    assert 3e3 < 0.1 * r.growth_factor < 2e4  # |e| from 0.1 to about 7e3


def test_violating_or_stable_candidates_are_not_refutations() -> None:
    too_big = ParametricSchedule(np.array([[1.0]]), 0.2, 1.0)  # a_max(0.75, 1) = 0.1644
    r = verify_scalar_counterexample(0.75, 1.0, 0.01, too_big, horizon=100.0, dt=0.02)
    assert r.verdict == "not refuted" and "cond12" in r.reason
    flat = ParametricSchedule(np.array([[1.0]]), 0.0, 1.0)
    r = verify_scalar_counterexample(0.75, 1.0, 0.01, flat, horizon=100.0, dt=0.02)
    assert r.verdict == "not refuted" and r.growth_factor < 1.0


def test_bad_inputs_raise() -> None:
    with pytest.raises(InputError):
        refute_theorem(THM, alpha=1.0)
    with pytest.raises(InputError):
        refute_theorem(THM, alpha=0.5, damping=0.0)
    with pytest.raises(InputError):
        refute_theorem("park-choi-2020/theorem-9", alpha=0.5)


def test_cli_refute_json_and_errors(capsys: pytest.CaptureFixture[str]) -> None:
    r = run_inproc(
        capsys,
        "refute",
        THM,
        "--alpha",
        "0.3",
        "--damping",
        "0.5",
        "--target-growth",
        "100",
        "--json",
    )
    assert r.code == 0, r.stderr
    doc = r.json()
    assert doc["verdict"] == "refuted"
    for key in (
        "system",
        "K_schedule",
        "hypotheses_margin",
        "growth_factor",
        "horizon_s",
        "dt_check",
    ):
        assert key in doc
    assert_one_line_error(
        run_inproc(capsys, "refute", "nobody/theorem-1", "--json"), 2, "unknown theorem"
    )
    assert_one_line_error(run_inproc(capsys, "refute", THM, "--alpha", "1.5"), 2, "alpha")


def test_refute_on_planar2_uses_the_full_inertia() -> None:
    from vimcert.refute import refute_on_robot

    r = refute_on_robot(THM, "planar2", alpha=0.5, damping=0.01, target_growth=20.0)
    assert r.verdict == "refuted", r.reason
    assert r.system["robot"] == "planar2-tips"
    assert all(m >= 0 for m in r.hypotheses_margin.values())
    assert r.hypotheses_margin["cond13"] >= 0  # state-dependent: sampled along the motion
    assert r.growth_factor >= 20.0 and r.dt_check["rel_change"] < 0.01


def test_refute_on_planar2_reports_not_refuted_when_damping_wins() -> None:
    from vimcert.refute import refute_on_robot

    # Rate allowed by (12) at alpha = 0.9 is too small against D = 1 on a 1.46 kg m^2 mode.
    r = refute_on_robot(THM, "planar2", alpha=0.9, damping=1.0, target_growth=20.0)
    assert r.verdict == "not refuted"
    assert "verified" not in r.to_dict()["verdict"]
