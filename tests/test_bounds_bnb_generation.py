"""How many boxes a generation bisects (:func:`vimcert.bounds.bnb.state.generation_size`).

The rule only orders work, so the tests check its range and that a search under it stays
sound against the exact maximum of a function with a known supremum (and that a bound
made 1 % too small is caught by the same comparison).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.bounds.bnb.maximise import maximise
from vimcert.bounds.bnb.state import MIN_SPLIT, SPLIT_FRACTION, generation_size


@given(n=st.integers(1, 10**7), batch=st.integers(1, 4096))
def test_generation_size_is_a_share_of_the_active_boxes(n: int, batch: int) -> None:
    k = generation_size(n, batch)
    assert 1 <= k <= min(n, batch)
    assert k >= min(n, batch, MIN_SPLIT)
    assert k >= min(batch, int(np.ceil(SPLIT_FRACTION * n)))


def _bound(shrink: float):  # type: ignore[no-untyped-def]
    def bound(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # sup over the box of sum_j cos(3 x_j): exact per coordinate (cos peaks at 0, 2pi/3, ...)
        peak = np.where(np.floor(3 * hi / (2 * np.pi)) >= np.ceil(3 * lo / (2 * np.pi)), 1.0, 0.0)
        ends = np.maximum(np.cos(3 * lo), np.cos(3 * hi))
        sup = np.maximum(peak, ends).sum(axis=1) + 1e-12
        return sup * shrink, hi - lo

    return bound


@settings(max_examples=6, deadline=None)
@given(dim=st.integers(1, 3), boxes=st.integers(64, 1200))
def test_search_under_the_rule_stays_above_the_true_maximum(dim: int, boxes: int) -> None:
    def value(x: np.ndarray) -> np.ndarray:
        return np.asarray(np.cos(3 * x).sum(axis=1))

    lo, hi = np.full(dim, 0.1), np.full(dim, 2.5)  # max = dim at x_j = 2 pi / 3
    res = maximise(_bound(1.0), value, lo, hi, max_boxes=boxes, budget_s=60.0, samples=16)
    assert res.upper >= dim - 1e-9 >= res.lower - 1e-9
    bad = maximise(_bound(0.99), value, lo, hi, max_boxes=boxes, budget_s=60.0, samples=16)
    assert bad.upper < dim  # the false variant: a shrunk bound is seen below the maximum
