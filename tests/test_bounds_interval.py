"""Interval arithmetic and the SX interval replay enclose exact and sampled values."""

from __future__ import annotations

from fractions import Fraction

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.sx.program import SXProgram
from vimcert.errors import SolverError

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


def _in(lo: np.ndarray, exact: Fraction, hi: np.ndarray) -> bool:
    """Whether the exact rational lies in ``[lo[0], hi[0]]`` (infinite ends allowed)."""
    low_ok = lo[0] == -np.inf or Fraction(float(lo[0])) <= exact
    high_ok = hi[0] == np.inf or exact <= Fraction(float(hi[0]))
    return bool(low_ok and high_ok)


def _swap(pair: tuple[np.ndarray, np.ndarray], exact: Fraction):
    return pair[0], exact, pair[1]


def _ordered(a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([min(a, b)]), np.array([max(a, b)])


@settings(max_examples=200, deadline=None)
@given(finite, finite, finite, finite, st.floats(0, 1), st.floats(0, 1))
def test_arithmetic_encloses_exact_rational_results(a, b, c, d, s, t):
    al, ah = _ordered(a, b)
    bl, bh = _ordered(c, d)
    # A point of each interval, as an exact rational.
    x = Fraction(float(al[0])) + Fraction(s) * (Fraction(float(ah[0])) - Fraction(float(al[0])))
    y = Fraction(float(bl[0])) + Fraction(t) * (Fraction(float(bh[0])) - Fraction(float(bl[0])))
    for op, exact in [(iv.add, x + y), (iv.sub, x - y), (iv.mul, x * y)]:
        assert _in(*_swap(op(al, ah, bl, bh), exact))
    if y != 0:
        assert _in(*_swap(iv.div(al, ah, bl, bh), x / y))
    assert _in(*_swap(iv.sq(al, ah), x * x))


def test_overflow_keeps_the_exact_result_inside():
    # 1e300 / 2.2e-308 is a finite real above the largest float: the lower end must not be inf.
    big, tiny = np.array([1e300]), np.array([2.2e-308])
    with np.errstate(over="ignore"):
        products = (iv.div(big, big, tiny, tiny), iv.mul(big, big, big, big))
    for lo, hi in products:
        assert lo[0] == np.finfo(np.float64).max and hi[0] == np.inf
    lo, hi = iv.div(-big, -big, tiny, tiny)
    assert lo[0] == -np.inf and hi[0] == -np.finfo(np.float64).max


def test_rounding_is_outward_where_round_to_nearest_is_not_enough():
    # 0.1 + 0.2 rounds to a float above the exact sum of the two doubles; the
    # enclosure must still contain the exact sum (a plain float sum would not, from below).
    lo, hi = iv.add(*iv.point(np.array([0.1])), *iv.point(np.array([0.2])))
    exact = Fraction(0.1) + Fraction(0.2)
    assert Fraction(float(lo[0])) <= exact <= Fraction(float(hi[0]))
    assert Fraction(0.1 + 0.2) != exact


@settings(max_examples=150, deadline=None)
@given(st.floats(-20, 20), st.floats(0, 7), st.lists(st.floats(0, 1), min_size=5, max_size=5))
def test_elementary_functions_enclose_samples(a, w, fracs):
    lo, hi = np.array([a]), np.array([a + w])
    xs = a + w * np.asarray(fracs)
    for op, f in [(iv.sin, np.sin), (iv.cos, np.cos), (iv.exp, np.exp), (iv.fabs, np.abs)]:
        if op is iv.exp and a + w > 30:
            continue
        rl, rh = op(lo, hi)
        assert np.all(rl[0] <= f(xs)) and np.all(f(xs) <= rh[0]), op.__name__
    pl, ph = iv.sqrt(np.abs(lo), np.abs(lo) + w)
    ys = np.sqrt(np.abs(a) + w * np.asarray(fracs))
    assert np.all(pl[0] <= ys) and np.all(ys <= ph[0])


def test_sin_range_includes_interior_extrema_and_is_tight_otherwise():
    lo, hi = iv.sin(np.array([1.0, 0.0]), np.array([2.0, 0.5]))
    assert hi[0] == 1.0  # pi/2 inside [1, 2]
    assert lo[0] <= np.sin(1.0) and lo[0] > np.sin(1.0) - 1e-13
    assert hi[1] < 1.0 and hi[1] >= np.sin(0.5)


def test_division_by_interval_containing_zero_is_unbounded():
    lo, hi = iv.div(np.array([1.0]), np.array([2.0]), np.array([-1.0]), np.array([1.0]))
    assert lo[0] == -np.inf and hi[0] == np.inf


def _random_expression(rng: np.random.Generator, q: ca.SX, depth: int) -> ca.SX:
    if depth == 0:
        return q[int(rng.integers(q.numel()))] if rng.random() < 0.7 else ca.SX(rng.normal())
    a = _random_expression(rng, q, depth - 1)
    b = _random_expression(rng, q, depth - 1)
    k = int(rng.integers(8))
    return [a + b, a - b, a * b, ca.sin(a), ca.cos(b) * a, a**2, a / (2.5 + ca.cos(b)), -a][k]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.001, 2.0))
def test_sx_replay_encloses_sampled_values(seed, width):
    rng = np.random.default_rng(seed)
    q = ca.SX.sym("q", 3)
    expr = ca.vertcat(*[_random_expression(rng, q, 4) for _ in range(3)])
    prog = SXProgram(ca.Function("f", [q], [expr]))
    centre = rng.uniform(-2, 2, (4, 3))
    lo, hi = centre - width, centre + width
    flo, fhi = prog.interval(lo, hi)
    pts = lo[:, None, :] + (hi - lo)[:, None, :] * rng.uniform(size=(4, 50, 3))
    vals = prog.floats(pts.reshape(-1, 3)).reshape(4, 50, 3)
    ref = np.array(ca.Function("f", [q], [expr])(pts.reshape(-1, 3).T)).T.reshape(4, 50, 3)
    np.testing.assert_allclose(vals, ref, rtol=1e-12, atol=1e-12)
    assert np.all(flo[:, None, :] <= vals) and np.all(vals <= fhi[:, None, :])


def test_unsupported_operation_is_refused():
    q = ca.SX.sym("q", 1)
    with pytest.raises(SolverError, match="OP_ATAN"):
        SXProgram(ca.Function("f", [q], [ca.atan(q)]))
