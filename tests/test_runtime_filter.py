"""The run-time stiffness filter keeps every hypothesis of the certificate, whatever is asked."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, find, given, settings
from hypothesis import strategies as st
from runtime_support import envelopes, requests, run_and_check

from vimcert.conditions import Gains
from vimcert.runtime import SafeStiffness, dense, kernel
from vimcert.runtime.filter import envelope_factor
from vimcert.simulate.policies import generalized_scale_limit

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
DTS = st.sampled_from([1e-3, 1e-4, 0.01, 0.5])


@st.composite
def cases(draw: st.DrawFn) -> tuple[Gains, np.ndarray, float]:
    g = draw(envelopes())
    return g, draw(requests(g.n, gains=g)), draw(DTS)


@SETTINGS
@given(cases())
def test_any_request_sequence_keeps_every_hypothesis(case: tuple[Gains, np.ndarray, float]) -> None:
    g, R, dt = case
    held = run_and_check(SafeStiffness.from_gains(g), R, dt, g)
    assert all(held.values()), held


def test_the_check_catches_a_filter_without_its_rate_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    # the false variant: the same filter with step 3 (the rate limit) removed
    monkeypatch.setattr(kernel, "_rate_scale", lambda K, Delta, a, n, W: 1.0)

    def breaks_a_hypothesis(case: tuple[Gains, np.ndarray, float]) -> bool:
        g, R, dt = case
        return not all(run_and_check(SafeStiffness.from_gains(g), R, dt, g).values())

    g, R, dt = find(cases(), breaks_a_hypothesis, settings=settings(max_examples=500))
    assert not run_and_check(SafeStiffness.from_gains(g), R, dt, g)["rate"]


def test_the_check_catches_a_filter_without_its_envelope(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(kernel, "_project_envelope", lambda S, K_lo, Ls, Lp, n, W: (list(S), False))

    def breaks(case: tuple[Gains, np.ndarray, float]) -> bool:
        g, R, dt = case
        return not run_and_check(SafeStiffness.from_gains(g), R, dt, g)["envelope"]

    find(cases(), breaks, settings=settings(max_examples=500))


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 7), st.integers(0, 2**31 - 1), st.floats(1e-3, 1e3))
def test_jacobi_agrees_with_lapack(n: int, seed: int, scale: float) -> None:
    A = np.random.default_rng(seed).normal(size=(n, n)) * scale
    A = A + A.T
    D, V = dense.jacobi([float(v) for v in A.ravel()], n, True)
    assert V is not None
    lam = np.diag(np.array(D).reshape(n, n))
    Vm = np.array(V).reshape(n, n)
    tol = 1e-12 * max(np.abs(A).max(), 1e-300) * n
    assert np.allclose(np.sort(lam), np.linalg.eigvalsh(A), atol=tol, rtol=0)
    assert np.allclose(Vm @ np.diag(lam) @ Vm.T, A, atol=10 * tol, rtol=0)
    assert np.allclose(Vm.T @ Vm, np.eye(n), atol=1e-13 * n)


def _oracle_projection(S: np.ndarray, g: Gains) -> np.ndarray:
    """The same projection through LAPACK's eigh (an independent implementation)."""
    Ls, Lp = envelope_factor(g.k_lo, g.k_hi)
    Y = Lp @ (S - g.k_lo) @ Lp.T
    w, V = np.linalg.eigh(0.5 * (Y + Y.T))
    return g.k_lo + Ls @ (V * np.clip(w, 0.0, 1.0)) @ V.T @ Ls.T


@settings(max_examples=80, deadline=None)
@given(envelopes(), st.integers(0, 2**31 - 1), st.floats(0.01, 10.0))
def test_envelope_step_is_the_weighted_projection(g: Gains, seed: int, spread: float) -> None:
    n = g.n
    R = g.k_lo + np.random.default_rng(seed).normal(size=(n, n)) * spread * np.abs(g.k_hi).max()
    S = 0.5 * (R + R.T)
    flt = SafeStiffness(g.k_lo, g.k_hi, 1e9, g.K0)  # a rate limit that never binds at dt=1
    K = flt.step(R, 1.0)
    assert "rate" not in flt.last_status
    assert np.allclose(K, _oracle_projection(S, g), atol=1e-9 * np.abs(g.k_hi).max())


def test_scalar_envelope_projection_is_the_frobenius_projection() -> None:
    # against a semidefinite program: min ||K - S||_F subject to K_lo <= K <= K_hi
    import cvxpy as cp

    rng = np.random.default_rng(3)
    for _ in range(5):
        n = 3
        K_lo, K_hi = 50.0 * np.eye(n), 200.0 * np.eye(n)
        R = rng.normal(size=(n, n)) * 300.0
        flt = SafeStiffness(K_lo, K_hi, 1e9, 100.0 * np.eye(n))
        K = flt.step(R, 1.0)
        X = cp.Variable((n, n), symmetric=True)
        S = 0.5 * (R + R.T)
        prob = cp.Problem(cp.Minimize(cp.norm(X - S, "fro")), [X >> K_lo, K_hi - X >> 0])
        prob.solve(solver=cp.CLARABEL)
        assert np.linalg.norm(K - S) <= prob.value * (1 + 1e-6) + 1e-6
        assert X.value is not None  # the interior-point solution is ~1e-3 from the exact one
        assert np.allclose(K, X.value, atol=1e-2)


@settings(max_examples=80, deadline=None)
@given(envelopes(), st.integers(0, 2**31 - 1), st.sampled_from([1e-4, 1e-3, 0.05]))
def test_rate_step_is_the_largest_admissible_and_never_more(g: Gains, seed: int, dt: float) -> None:
    # oracle: the safe policy's generalised scale limit (LAPACK Cholesky and eigvalsh)
    n = g.n
    rng = np.random.default_rng(seed)
    K = g.K0
    E = g.k_lo + rng.random() * (g.k_hi - g.k_lo)
    Delta = E - K
    a = 2.0 * max(g.mu, 0.1) * dt
    s = kernel._rate_scale(list(K.ravel()), list(Delta.ravel()), a, n, kernel.initial_state(n))
    assert s is not None
    oracle = min(1.0, generalized_scale_limit(Delta, a * K, 0.0))
    assert s <= oracle * (1 + 1e-12) + 1e-300
    assert s >= oracle * (1 - 1e-6) - 1e-12 * (np.abs(K).max() / max(np.abs(Delta).max(), 1e-300))


def test_garbage_is_held_and_said() -> None:
    g = Gains(K0=100.0 * np.eye(2), D=np.eye(2), mu=1.0, K_lo=50 * np.eye(2), K_hi=200 * np.eye(2))
    flt = SafeStiffness.from_gains(g)
    before = flt.K.copy()
    for bad in (np.nan, np.inf, -np.inf, 1e300):
        R = np.full((2, 2), 120.0)
        R[1, 0] = bad
        assert np.array_equal(flt.step(R, 1e-3), before)
        assert flt.last_status == ["held: request"]
    for dt in (0.0, -1e-3, np.nan, np.inf):
        assert np.array_equal(flt.step(150.0 * np.eye(2), dt), before)
        assert flt.last_status == ["held: dt"]
    flt.step(150.0 * np.eye(2), 1e-3)
    assert flt.last_status == ["rate"]
    with pytest.raises(ValueError, match="shape"):
        flt.step(np.eye(3), 1e-3)


def test_a_request_inside_the_envelope_and_rate_is_applied_as_given() -> None:
    g = Gains(K0=100.0 * np.eye(2), D=np.eye(2), mu=1.0, K_lo=50 * np.eye(2), K_hi=200 * np.eye(2))
    flt = SafeStiffness.from_gains(g)
    R = np.array([[100.1, 0.02], [0.0, 99.9]])
    K = flt.step(R, 1e-3)
    assert flt.last_status == []
    assert np.array_equal(K, 0.5 * (R + R.T))


def test_from_gains_reads_the_validated_file(tmp_path) -> None:
    from vimcert.errors import GainsError

    good = tmp_path / "g.yaml"
    good.write_text(
        "robot: planar2\ncondition: iss\neps: 0.5\nmu: 0.5\nmargin: 0.01\n"
        "K0: [[180, 0], [0, 120]]\nD: [[2, 0], [0, 1]]\nK_hi: [[240, 0], [0, 200]]\n"
    )
    flt = SafeStiffness.from_gains(good)
    assert np.array_equal(flt.K_lo, np.diag([180.0, 120.0]))  # no K_lo: the file's K0
    assert flt.mu == 0.5
    bad = tmp_path / "bad.yaml"
    bad.write_text("robot: planar2\nK0: !!python/object/apply:os.system ['true']\nD: [[1]]\n")
    with pytest.raises(GainsError):
        SafeStiffness.from_gains(bad)


@settings(max_examples=60, deadline=None)
@given(
    envelopes(),
    st.integers(0, 2**31 - 1),
    st.sampled_from([1e-4, 1e-3, 0.05]),
    st.sampled_from([0.0, 0.3, 1.0, 3.0]),
)
def test_rate_step_is_decided_by_its_test_not_by_the_ritz_estimate(
    g: Gains, seed: int, dt: float, factor: float
) -> None:
    # the Lanczos estimate only steers the search: made wrong (low, high or 0), the step is
    # still admissible (by LAPACK's eigvalsh); made low or 0, the bisection still finds the
    # largest step (too high would only make it smaller)
    n = g.n
    rng = np.random.default_rng(seed)
    K = g.K0
    Delta = g.k_lo + rng.random() * (g.k_hi - g.k_lo) - K
    a = 2.0 * max(g.mu, 0.1) * dt
    true_ritz = kernel._ritz_top
    try:
        kernel._ritz_top = lambda M, n: factor * true_ritz(M, n)  # type: ignore[assignment]
        s = kernel._rate_scale(list(K.ravel()), list(Delta.ravel()), a, n, kernel.initial_state(n))
    finally:
        kernel._ritz_top = true_ritz  # type: ignore[assignment]
    assert s is not None and 0.0 <= s <= 1.0
    scale = max(np.abs(K).max(), np.abs(Delta).max())
    assert np.linalg.eigvalsh(a * K - s * Delta)[0] >= -1e-12 * scale
    if factor <= 1.0:  # a Ritz value is at most lambda_max: too low or 0 only costs tests
        oracle = min(1.0, generalized_scale_limit(Delta, a * K, 0.0))
        floor = 1e-12 * (np.abs(K).max() / max(np.abs(Delta).max(), 1e-300))
        assert s >= oracle * (1 - 1e-6) - floor


@settings(max_examples=30, deadline=None)
@given(envelopes(), st.integers(0, 2**31 - 1))
def test_warm_started_projections_stay_the_weighted_projection(g: Gains, seed: int) -> None:
    # a slowly moving request outside the envelope: the warm-start branch of the projection
    n = g.n
    rng = np.random.default_rng(seed)
    base = g.k_lo + rng.normal(size=(n, n)) * 2.0 * np.abs(g.k_hi).max()
    drift = rng.normal(size=(n, n)) * 1e-3 * np.abs(g.k_hi).max()
    flt = SafeStiffness(g.k_lo, g.k_hi, 1e9, g.K0)
    for k in range(6):
        R = base + k * drift
        K = flt.step(R, 1.0)
        assert "rate" not in flt.last_status
        target = _oracle_projection(0.5 * (R + R.T), g)
        assert np.allclose(K, target, atol=1e-9 * np.abs(g.k_hi).max())
