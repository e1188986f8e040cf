"""The C filter agrees with the Python kernel to 1e-12 (to the bit, in fact) on any sequence."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from runtime_support import envelopes, requests, schedule_holds

from vimcert.conditions import Gains
from vimcert.runtime import SafeStiffness
from vimcert.runtime.csource import CFilter

pytestmark = pytest.mark.gcc


@st.composite
def cases(draw: st.DrawFn) -> tuple[Gains, np.ndarray, float]:
    g = draw(envelopes(n_max=7))
    return g, draw(requests(g.n, length=8, gains=g)), draw(st.sampled_from([1e-3, 1e-4, 0.02]))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases())
def test_c_agrees_with_python_step_by_step(case: tuple[Gains, np.ndarray, float]) -> None:
    g, R, dt = case
    py = SafeStiffness.from_gains(g)
    c = CFilter(py)
    applied = [py.K]
    for r in R:
        a, b = py.step(r, dt), c.step(r, dt)
        assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(a).max())
        assert py.last_status == c.last_status
        applied.append(b)
    assert all(schedule_holds(np.array(applied), dt, g).values())


def test_c_sequence_call_matches_single_steps() -> None:
    rng = np.random.default_rng(5)
    n = 7
    A = rng.normal(size=(n, n))
    K_lo = A @ A.T + 10 * np.eye(n)
    g = Gains(K0=K_lo + np.eye(n), D=np.eye(n), mu=2.0, K_lo=K_lo, K_hi=K_lo + 80 * np.eye(n))
    R = K_lo + rng.normal(size=(200, n, n)) * 100
    one = CFilter(SafeStiffness.from_gains(g))
    many = CFilter(SafeStiffness.from_gains(g))
    steps = np.array([one.step(r, 1e-3) for r in R])
    K, status = many.run(R, 1e-3)
    assert np.array_equal(K, steps)
    assert status.shape == (200,) and set(status.tolist()) <= set(range(16))


def test_bench_helper_compares_the_same_answers() -> None:
    from vimcert.bench.runtime import time_filters

    for kind in ("smooth", "worst"):
        r = time_filters(2, kind, steps=40, python_steps=10)
        assert r["agree"] == 0.0
        assert r["c_us"] > 0 and r["python_us"] > 0
        assert 0.0 <= r["envelope_share"] <= 1.0 and 0.0 <= r["rate_share"] <= 1.0
