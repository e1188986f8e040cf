"""The preparation's bounds of H by the workspace engine, against sampled eigenvalues."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.conditions.inertia_search import engine_lambda_min_holds
from vimcert.design.context import load_context


@pytest.fixture(scope="module")
def planar() -> object:
    return load_context("planar2")


def _sampled_min(ctx: object, scale: np.ndarray) -> float:
    ws, dyn = ctx.ws, ctx.dyn  # type: ignore[attr-defined]
    q = np.random.default_rng(1).uniform(ws.q_min, ws.q_max, size=(4000, ws.n))
    H = np.asarray(dyn.H_batch(q)) * np.outer(scale, scale)
    return float(np.min(np.linalg.eigvalsh(H)[:, 0]))


@settings(max_examples=6, deadline=None)
@given(
    fraction=st.floats(0.2, 0.9),
    scale=st.sampled_from([(1.0, 1.0), (0.5, 2.0), (2.0, 4.0)]),
)
def test_proves_below_the_sampled_minimum_and_never_above(
    planar: object, fraction: float, scale: tuple[float, float]
) -> None:
    s = np.asarray(scale)
    dyn, ws = planar.dyn, planar.ws  # type: ignore[attr-defined]
    lam = _sampled_min(planar, s)
    expr = ca.times(dyn.H_expr, ca.DM(np.outer(s, s)))

    def holds(t: float) -> bool:
        shifted = expr - t * ca.DM(np.eye(ws.n))
        out = engine_lambda_min_holds(dyn, shifted, ws.q_min, ws.q_max, max_boxes=4000, tol=1e-3)
        assert np.all(out.worst_lo >= ws.q_min - 1e-9) and np.all(out.worst_hi <= ws.q_max + 1e-9)
        return out.holds

    assert holds(fraction * lam)  # true variant: well below the sampled minimum
    assert not holds(1.01 * lam)  # false variant: a sample refutes it
