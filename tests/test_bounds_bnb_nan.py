"""Branch and bound when an enclosure comes back NaN: the certified side never drops.

A NaN bound must not be left unsplit (``argsort`` puts it last), nor vanish from
``retired_max`` through ``max(retired_max, nan)``: that would make the upper bound the
other boxes', "converged", and a threshold question "holds". A NaN bound reads as ``+inf``
(the box keeps its parent's bound). The oracle is the function's exact maximum;
the false variant (an enclosure shrunk below the function on the same boxes) is caught by
the same comparison.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.bounds.bnb.maximise import maximise

PEAK = 3.0


def _spike(at: float) -> tuple[object, object]:
    """``g = 0.5`` but ``PEAK`` at ``x_0 = at``; boxes narrower than 0.9 around it bound NaN."""

    def bound(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        inside = (lo[:, 0] <= at) & (hi[:, 0] >= at)
        ub = np.where(inside, PEAK, 0.5)  # exact sup over each box
        small = (hi[:, 0] - lo[:, 0]) < 0.9
        return np.where(inside & small, np.nan, ub), hi - lo

    def value(x: np.ndarray) -> np.ndarray:  # the sampled side never lands on the spike
        return np.full(x.shape[0], 0.5)

    return bound, value


@settings(max_examples=25, deadline=None)
@given(st.floats(0.01, 0.99), st.integers(1, 3), st.integers(3, 300))
def test_a_nan_enclosure_never_lowers_the_certified_side(at: float, dim: int, boxes: int) -> None:
    bound, value = _spike(at)
    lo, hi = np.zeros(dim), np.ones(dim)
    res = maximise(bound, value, lo, hi, tol=0.01, budget_s=30.0, max_boxes=boxes)
    assert res.upper >= PEAK  # the exact maximum
    assert not res.converged
    held = maximise(bound, value, lo, hi, budget_s=30.0, max_boxes=boxes, threshold=1.0)
    assert held.decided != "holds"  # max g = 3 > 1: never proven below it


def test_the_comparison_catches_a_shrunk_enclosure() -> None:
    # false variant: the same boxes with a finite bound below the function
    def shrunk(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        inside = (lo[:, 0] <= 0.7) & (hi[:, 0] >= 0.7)
        small = (hi[:, 0] - lo[:, 0]) < 0.9
        return np.where(inside & ~small, PEAK, 0.5), hi - lo

    res = maximise(shrunk, _spike(0.7)[1], np.zeros(1), np.ones(1), budget_s=30.0, max_boxes=50)
    assert res.upper < PEAK and res.converged
    # and a NaN only on the first box: the whole box is unbounded, so nothing certified
    first = maximise(
        lambda lo, hi: (np.full(lo.shape[0], np.nan), hi - lo),
        _spike(0.7)[1],
        np.zeros(1),
        np.ones(1),
        budget_s=30.0,
        max_boxes=20,
    )
    assert first.upper == np.inf and not first.converged


def test_no_finite_sample_is_not_converged() -> None:
    # every sampled value NaN: lower stays -inf, and an infinite gap is not "within tol"
    res = maximise(
        lambda lo, hi: (np.ones(lo.shape[0]), hi - lo),
        lambda x: np.full(x.shape[0], np.nan),
        np.zeros(1),
        np.ones(1),
        budget_s=30.0,
        max_boxes=20,
    )
    assert res.upper == 1.0 and res.lower == -np.inf and not res.converged
    ok = maximise(  # true variant: a finite sample converges at once
        lambda lo, hi: (np.ones(lo.shape[0]), hi - lo),
        lambda x: np.ones(x.shape[0]),
        np.zeros(1),
        np.ones(1),
        budget_s=30.0,
        max_boxes=20,
    )
    assert ok.converged and ok.upper == 1.0
