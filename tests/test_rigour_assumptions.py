"""The floating-point assumptions behind "certified", checked on this machine (docs/rigour.md).

The interval arithmetic of :mod:`vimcert.bounds.interval.arith` assumes IEEE 754 binary64 with
round-to-nearest, and that the elementary functions numpy calls are accurate to within its
widening margins. These tests check both here, against an independent oracle: Arb ball
arithmetic (python-flint) at 4096 bits, on generated points.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import platform

import flint
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.bounds.bnb.maximise import maximise
from vimcert.bounds.interval import arith as iv
from vimcert.errors import SolverError

# Enough bits to separate cos(x) from 1 for the smallest normal x (1 - x^2/2, x ~ 1e-308).
flint.ctx.prec = 4096


def _contains(lo: float, hi: float, exact: flint.arb) -> bool:
    """Whether the real value ``exact`` lies in ``[lo, hi]``, decided rigorously by Arb."""
    return bool(flint.arb(lo) <= exact) and bool(exact <= flint.arb(hi))


def test_arithmetic_rounds_to_nearest_even() -> None:
    one, u = np.float64(1.0), np.float64(2.0**-53)
    for x, y in ((one, u), (np.array([1.0]), np.array([2.0**-53]))):
        assert (x + y) == 1.0  # a tie: to even, not up
        assert (x + 1.5 * y) == 1.0 + 2.0**-52  # above the tie: up, not towards zero
        assert (-x - 1.5 * y) == -(1.0 + 2.0**-52)  # the same below zero: not towards +inf
        assert ((x + 2 * y) + y) == 1.0 + 2.0**-51  # a tie on an odd mantissa: to even


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=-1e300, max_value=1e300, allow_nan=False, allow_infinity=False))
def test_rup_and_rdown_cover_every_real_that_rounds_to_x(x: float) -> None:
    half_ulp = flint.arb(float(np.spacing(abs(x)))) / 2
    up, down = float(iv.rup(np.array([x]))[0]), float(iv.rdown(np.array([x]))[0])
    assert flint.arb(up) >= flint.arb(x) + half_ulp
    assert flint.arb(down) <= flint.arb(x) - half_ulp


@settings(max_examples=400, deadline=None)
@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_sin_and_cos_enclosures_contain_the_exact_values(x: float) -> None:
    a = np.array([x])
    for fn, exact in ((iv.sin, flint.arb(x).sin()), (iv.cos, flint.arb(x).cos())):
        lo, hi = fn(a, a)
        assert _contains(float(lo[0]), float(hi[0]), exact), (fn.__name__, x)


@pytest.mark.gcc
@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_compiled_kernel_sin_and_cos_contain_the_exact_values(x: float) -> None:
    # The compiled kernel calls the C library's sin/cos itself (not numpy's): the same
    # widening must cover them (vimcert/bounds/trig/kernel.py).
    from vimcert.bounds.trig import kernel as trig_kernel

    a = np.array([x])
    for which, exact in (("sin", flint.arb(x).sin()), ("cos", flint.arb(x).cos())):
        lo, hi = trig_kernel.trig(a, a, which)
        assert _contains(float(lo[0]), float(hi[0]), exact), (which, x)


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=-700.0, max_value=700.0, allow_nan=False))
def test_exp_enclosure_contains_the_exact_value(x: float) -> None:
    lo, hi = iv.exp(np.array([x]), np.array([x]))
    assert _contains(float(lo[0]), float(hi[0]), flint.arb(x).exp()), x


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=1e-300, max_value=1e300, allow_nan=False))
def test_log_enclosure_contains_the_exact_value(x: float) -> None:
    lo, hi = iv.log(np.array([x]), np.array([x]))
    assert _contains(float(lo[0]), float(hi[0]), flint.arb(x).log()), x


@pytest.mark.parametrize("x", [1.0, 0.1, 2.5, 1e5])
def test_unwidened_libm_results_are_not_enclosures(x: float) -> None:
    # The false variant: numpy's value alone, as a degenerate interval, misses the real one
    # (the oracle can tell), which is why the margins exist.
    raw = float(np.sin(x))
    assert not _contains(raw, raw, flint.arb(x).sin())


# fenv.h's FE_UPWARD / FE_DOWNWARD / FE_TOWARDZERO on x86_64 glibc
_MODES = {"upward": 0x800, "downward": 0x400, "towards zero": 0xC00}


@pytest.mark.skipif(platform.machine() != "x86_64", reason="fenv constants for x86_64 only")
@pytest.mark.parametrize("mode", sorted(_MODES))
def test_a_directed_rounding_mode_stops_the_branch_and_bound(mode: str) -> None:
    libm = ctypes.CDLL(ctypes.util.find_library("m"))
    box = np.array([0.0]), np.array([1.0])
    assert iv.rounds_to_nearest()
    assert libm.fesetround(_MODES[mode]) == 0
    try:
        directed = iv.rounds_to_nearest()
        with pytest.raises(SolverError, match="round-to-nearest"):
            maximise(lambda lo, hi: (hi[:, 0], np.ones_like(lo)), lambda x: x[:, 0], *box)
    finally:
        libm.fesetround(0)
    assert not directed and iv.rounds_to_nearest()
    iv.require_nearest_rounding()  # back to nearest: no error
