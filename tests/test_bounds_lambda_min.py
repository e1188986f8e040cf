"""certified_lambda_min: true and false threshold variants, sandwiches around sampled values."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.bounds.lambda_min import certified_lambda_min
from vimcert.errors import WorkspaceError

A, B, C = 0.75, 0.25, 0.25  # planar2 with 1 kg tip masses on 0.5 m links


def _planar2_h() -> ca.Function:
    q = ca.SX.sym("q", 2)
    c2 = ca.cos(q[1])
    h = ca.vertcat(ca.horzcat(A + 2 * B * c2, C + B * c2), ca.horzcat(C + B * c2, C))
    return ca.Function("H", [q], [h])


def _planar2_lmin(q2: np.ndarray) -> np.ndarray:
    c2 = np.cos(q2)
    h = np.stack(
        [np.stack([A + 2 * B * c2, C + B * c2], -1), np.stack([C + B * c2, C + 0 * c2], -1)], -2
    )
    return np.linalg.eigvalsh(h)[:, 0]


def test_planar2_inertia_minimum_eigenvalue_is_sandwiched():
    box = ([-np.pi, -2.5], [np.pi, 2.5])
    res = certified_lambda_min(_planar2_h(), *box, tol=1e-3, budget_s=20)
    grid_min = float(np.min(_planar2_lmin(np.linspace(-2.5, 2.5, 20001))))
    assert res.certified and res.converged
    assert res.lower <= grid_min + 1e-12
    assert res.sampled_min >= grid_min - 1e-9
    assert (res.sampled_min - res.lower) / res.sampled_min <= 1e-3
    # The arm is most ill-conditioned stretched out (q2 = 0).
    assert abs(res.argmin[1]) < 1e-3


@pytest.mark.parametrize("factor, expected", [(0.98, True), (1.02, False)])
def test_threshold_question_is_decided_both_ways(factor, expected):
    true_min = float(np.min(_planar2_lmin(np.array([0.0]))))
    res = certified_lambda_min(
        _planar2_h(), [-1.0, -np.pi], [1.0, np.pi], threshold=factor * true_min, budget_s=20
    )
    assert res.holds is expected
    assert res.converged
    if expected:
        assert res.lower >= factor * true_min
    else:
        assert float(_planar2_lmin(np.array([res.argmin[1]]))[0]) < factor * true_min


def _random_matrix_function(seed: int, n: int, k: int) -> ca.Function:
    rng = np.random.default_rng(seed)
    q = ca.SX.sym("q", n)
    base = rng.normal(size=(k, k))
    mat = ca.SX(base @ base.T)
    for j in range(n):
        g = rng.normal(size=(k, k))
        mat = mat + (g + g.T) * ca.sin(q[j] + rng.normal()) * rng.uniform(0.2, 1.0)
        mat = mat + ca.SX(np.diag(rng.normal(size=k))) * q[j] ** 2
    return ca.Function("M", [q], [mat])


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 3), st.integers(1, 4), st.floats(0.05, 2.0))
def test_certified_bound_is_below_every_sampled_value(seed, n, k, half_width):
    fn = _random_matrix_function(seed, n, k)
    rng = np.random.default_rng(seed + 1)
    centre = rng.uniform(-1, 1, n)
    lo, hi = centre - half_width, centre + half_width
    res = certified_lambda_min(fn, lo, hi, tol=0.05, budget_s=3)
    pts = lo + (hi - lo) * rng.uniform(size=(300, n))
    mats = np.array(fn(pts.T)).T.reshape(300, k, k).transpose(0, 2, 1)
    lam = np.linalg.eigvalsh(0.5 * (mats + mats.transpose(0, 2, 1)))[:, 0]
    assert res.certified
    assert res.lower <= np.min(lam) + 1e-12
    assert res.lower <= res.sampled_min


def test_bad_box_is_rejected():
    with pytest.raises(WorkspaceError):
        certified_lambda_min(_planar2_h(), [0.0, 1.0], [1.0, 0.0])
    with pytest.raises(WorkspaceError):
        certified_lambda_min(_planar2_h(), [0.0], [1.0])
