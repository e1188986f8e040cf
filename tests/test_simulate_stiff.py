"""The stiff integrator (Radau IIA, vimcert.simulate.stiff) and the batch's choice of it.

Oracles: the matrix exponential of the linear constant-coefficient closed loop
``H e'' + D e' + K e = d`` (exact, with a wrong-damping variant the comparison must reject),
fixed-step RK4 at a fine step on a non-stiff nonlinear arm (planar2), and, on a stiff wrist,
RK4 given the same number of right-hand-side evaluations (it must fail where Radau holds).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.crosscheck.batch import STIFF_RTOL, IntegrationPlan, integrate_batch, plan_integration
from vimcert.simulate.stiff import RadauBatch


class _ConstantH:
    """A dynamics stand-in with a constant inertia (the linear closed loop)."""

    def __init__(self, H: np.ndarray) -> None:
        self.H = H

    def H_batch(self, Q: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.H, (Q.shape[0], *self.H.shape)).copy()


def _params(x0: np.ndarray, d: np.ndarray, kind: int = 1, freq: float = 0.0) -> dict:
    """One scenario: constant K_lo (f = 1) and a constant (kind 1) or sine (3) disturbance."""
    bar = float(np.linalg.norm(d))
    return {
        "k_kind": np.array([0]),
        "f0": np.array([1.0]),
        "amp": np.array([0.0]),
        "w": np.array([0.0]),
        "f_cap": np.array([1.0]),
        "d_kind": np.array([kind]),
        "d_dir": (d / bar)[None] if bar > 0 else np.zeros((1, d.size)),
        "d_freq": np.array([freq]),
        "d_bar": np.array([bar]),
        "x0": x0[None],
    }


def _exact(H: np.ndarray, D: np.ndarray, K: np.ndarray, d: np.ndarray, x0: np.ndarray, t: float):
    """``x(t)`` of ``H e'' + D e' + K e = d`` by the matrix exponential (input as a state)."""
    n = H.shape[0]
    Hi = np.linalg.inv(H)
    A = np.zeros((2 * n + 1, 2 * n + 1))
    A[:n, n : 2 * n] = np.eye(n)
    A[n : 2 * n, :n], A[n : 2 * n, n : 2 * n], A[n : 2 * n, -1] = -Hi @ K, -Hi @ D, Hi @ d
    return (scipy.linalg.expm(A * t) @ np.concatenate([x0, [1.0]]))[: 2 * n]


def _run(dyn, D, K, params, horizon: float, *, stiff: bool, dt: float = 0.0, steps: int = 20000):
    n = K.shape[0]
    plan = (
        IntegrationPlan("radau-iia", horizon / 50, steps, horizon, 0.0, 0.0, horizon, "test", 1e-8)
        if stiff
        else None
    )
    return integrate_batch(
        dyn,
        np.zeros(n),
        D,
        K,
        0.0,
        params,
        eps=0.0,
        dt=plan.dt if plan else dt,
        steps=steps,
        v_max=np.full(n, 1e9),
        q_min=np.full(n, -1e9),
        q_max=np.full(n, 1e9),
        keep_states=True,
        plan=plan,
    )


@settings(max_examples=6, deadline=None)
@given(
    h=st.lists(st.floats(0.05, 2.0), min_size=2, max_size=2),
    k=st.lists(st.floats(20.0, 300.0), min_size=2, max_size=2),
    zeta=st.lists(st.floats(0.05, 30.0), min_size=2, max_size=2),
    d=st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2),
)
def test_radau_matches_the_matrix_exponential_and_rejects_a_wrong_damping(h, k, zeta, d) -> None:
    H, K = np.diag(h), np.diag(k)
    D = np.diag([2 * z * np.sqrt(kk * hh) for z, kk, hh in zip(zeta, k, h, strict=True)])
    H[0, 1] = H[1, 0] = 0.3 * min(h)  # coupled, still positive definite
    x0, dv = np.array([0.05, -0.02, 0.1, 0.0]), np.array(d)
    run = _run(_ConstantH(H), D, K, _params(x0, dv), 0.5, stiff=True)
    assert run.states is not None and run.t[-1] == 0.5  # it lands on the horizon
    got = run.states[0, -1]
    scale = max(np.max(np.abs(x0)), np.max(np.abs(dv)) / min(k))
    exact = _exact(H, D, K, dv, x0, 0.5)
    assert np.max(np.abs(got - exact)) <= 1e-5 * scale
    # the false variant: 2 % more damping is a different system, and the check sees it
    wrong = _exact(H, 1.02 * D, K, dv, x0, 0.5)
    if np.max(np.abs(exact - wrong)) > 1e-3 * scale:
        assert np.max(np.abs(got - wrong)) > 1e-5 * scale
    # every sample on the way, not just the end, follows the exact solution
    k_mid = run.t.size // 2
    mid = _exact(H, D, K, dv, x0, float(run.t[k_mid]))
    assert np.max(np.abs(run.states[0, k_mid] - mid)) <= 1e-5 * scale


def test_radau_agrees_with_rk4_on_a_non_stiff_nonlinear_arm() -> None:
    """planar2, configuration-dependent H, a sine disturbance: Radau and fine RK4 agree."""
    from vimcert.design.context import load_context

    ctx = load_context("planar2")
    D, K = np.diag([3.0, 1.5]), np.diag([180.0, 120.0])
    params = _params(np.array([0.1, -0.05, 0.0, 0.2]), np.array([2.0, -1.0]), kind=3, freq=9.0)
    q_d = np.array([0.3, -0.5])
    common = {
        "eps": 0.0,
        "v_max": ctx.ws.v_max * 1e3,
        "q_min": ctx.ws.q_min - 10,
        "q_max": ctx.ws.q_max + 10,
        "keep_states": True,
    }
    plan = IntegrationPlan("radau-iia", 0.02, 4000, 1.0, 0.0, 0.0, 1.0, "test", 1e-8)
    stiff = integrate_batch(
        ctx.dyn, q_d, D, K, 0.0, params, dt=0.02, steps=4000, plan=plan, **common
    )
    rk4 = integrate_batch(ctx.dyn, q_d, D, K, 0.0, params, dt=1.0 / 4000, steps=4000, **common)
    assert stiff.states is not None and rk4.states is not None
    assert stiff.t[-1] == pytest.approx(1.0) and rk4.t[-1] == pytest.approx(1.0)
    assert np.max(np.abs(stiff.states[0, -1] - rk4.states[0, -1])) < 1e-6
    assert stiff.work["method"] == "radau-iia" and stiff.work["steps"] < 4000


def test_a_stiff_wrist_radau_holds_where_rk4_at_the_same_work_fails() -> None:
    # a 0.005 kg m^2 wrist damped at 150 N m s/rad: D / H = 3e4 1/s beside a 1 kg m^2 joint
    H, D, K = np.diag([1.0, 0.005]), np.diag([4.0, 150.0]), np.diag([200.0, 200.0])
    x0, d = np.array([0.05, 0.02, 0.0, 0.0]), np.array([0.5, 0.2])
    plan = plan_integration(H, D, K, 2 * np.pi / 200 / 40, 4000)
    assert plan.method == "radau-iia" and plan.rtol == STIFF_RTOL
    assert plan.stiffness_ratio == pytest.approx(3e4 * plan.wanted_horizon_s, rel=1e-6)
    assert plan.wanted_horizon_s >= 5.0
    T = plan.wanted_horizon_s
    dyn = _ConstantH(H)
    stiff = _run(dyn, D, K, _params(x0, d), T, stiff=True, steps=plan.steps)
    assert stiff.states is not None and stiff.t[-1] == pytest.approx(T)
    exact = _exact(H, D, K, d, x0, T)
    assert np.max(np.abs(stiff.states[0, -1] - exact)) <= 1e-6
    work = stiff.work["rhs_evaluations"]
    rk4_steps = work // 4  # four right-hand sides per RK4 step: the same work
    rk4 = _run(dyn, D, K, _params(x0, d), T, stiff=False, dt=T / rk4_steps, steps=rk4_steps)
    assert rk4.states is not None
    last = rk4.states[0, -1]
    assert not np.all(np.isfinite(last)) or np.max(np.abs(last - exact)) > 1.0


def test_the_plan_keeps_rk4_when_its_step_budget_reaches_the_horizon() -> None:
    plan = plan_integration(
        np.diag([1.0, 0.5]), np.diag([3.0, 2.0]), np.diag([180.0, 120.0]), 2 * np.pi / 20 / 40, 4000
    )
    assert plan.method == "rk4" and plan.rtol is None
    assert plan.horizon_s == pytest.approx(plan.steps * plan.dt)


def test_rows_that_blow_up_are_dropped_not_averaged_away() -> None:
    """A row whose right-hand side turns non-finite is dropped (NaN); the others go on."""

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        out = -y
        out[1] = np.inf if t > 0.3 else y[1]
        return out

    s = RadauBatch(rhs, 0.0, np.array([[1.0], [1.0]]), rtol=1e-8, atol=1e-12)
    while s.t < 1.0:
        s.step(1.0)
    assert abs(s.y[0, 0] - np.exp(-1.0)) < 1e-7
    assert not np.isfinite(s.y[1, 0])  # reported as not integrated, never as fine
