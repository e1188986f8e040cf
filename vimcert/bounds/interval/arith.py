"""Interval arithmetic with outward rounding on numpy arrays (vectorised over many boxes).

An interval array is a pair ``(lo, hi)`` of float64 arrays of the same shape; entry ``k``
stands for the real interval ``[lo[k], hi[k]]``. Every operation returns a pair that
contains the exact real result of the operation for every choice of real arguments in
the argument intervals.

What makes it rigorous
----------------------
- ``+ - * /`` and ``sqrt`` are correctly rounded in IEEE 754 (round to nearest), so the
  computed endpoint is within half an ulp of the exact one (or, on underflow, within
  2^-1075); moving it outwards by at least one ulp plus the smallest normal
  (:func:`rup`, :func:`rdown`) gives a guaranteed bound.
- ``sin``, ``cos``, ``exp``, ``log`` and ``pow`` come from the platform's libm, which is
  not correctly rounded but is accurate to about one ulp; the endpoints are widened by
  :data:`LIBM_MARGIN` (2^-48, i.e. 16 ulp of 1) relative, plus an absolute floor for
  ``sin``/``cos``. This assumption (libm error <= 16 ulp) is the only one not checked by
  IEEE semantics.
- Extrema of ``sin``/``cos`` inside an interval are detected with a slack of 1e-9, so an
  ambiguous case always includes the extremum (the enclosure only gets wider).
- A division by an interval containing 0 returns ``[-inf, inf]``; NaN endpoints (which
  only arise from unbounded arguments) are turned into ``[-inf, inf]`` by :func:`sanitize`.
- Square roots and logarithms use the natural-domain convention: the enclosure is over the
  part of the argument interval where the function is real.

Examples
--------
>>> import numpy as np
>>> lo, hi = mul(np.array([-1.0]), np.array([2.0]), np.array([3.0]), np.array([4.0]))
>>> bool(lo[0] <= -4.0 and hi[0] >= 8.0)
True
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vimcert.errors import SolverError

__all__ = [
    "LIBM_MARGIN",
    "Pair",
    "add",
    "contains",
    "cos",
    "div",
    "exp",
    "fabs",
    "fmax",
    "fmin",
    "gamma",
    "log",
    "mul",
    "neg",
    "point",
    "pow_const",
    "rdown",
    "require_nearest_rounding",
    "rounds_to_nearest",
    "rup",
    "sanitize",
    "sin",
    "sq",
    "sqrt",
    "sub",
    "sum_last",
    "twice",
]

Arr = NDArray[np.float64]
Pair = tuple[Arr, Arr]

#: Relative widening of libm results (16 ulp of 1).
LIBM_MARGIN = 2.0**-48
_INF = np.inf
_TWO_PI = 2.0 * np.pi
_SLACK = 1e-9
# Beyond this magnitude the phase test is not trusted and sin/cos return [-1, 1].
_TRIG_MAX_ARG = 1e6


_UP = 1.0 + 2.0**-52
_DOWN = 1.0 - 2.0**-52
_TINY = 2.0**-1022  # smallest normal: covers any underflow error; never a slow subnormal
_MAX = float(np.finfo(np.float64).max)
#: Unit roundoff of IEEE double precision (round to nearest).
UNIT_ROUNDOFF = 2.0**-53


def gamma(k: int, safety: float = 1.0) -> float:
    """Higham's ``gamma_k = k u / (1 - k u)``: the relative error bound of ``k`` float operations.

    A sum or product of ``k`` terms computed in any order differs from the exact one by at
    most ``gamma_k`` times the sum of the magnitudes (Higham, *Accuracy and Stability of
    Numerical Algorithms*, 2nd ed., Lemma 3.1). ``safety`` scales it for callers that also
    cover the rounding of the bound itself.

    >>> gamma(2) > 2 * 2.0**-53
    True
    """
    return safety * k * UNIT_ROUNDOFF / (1.0 - k * UNIT_ROUNDOFF)


def rounds_to_nearest() -> bool:
    """Whether binary64 arithmetic in this thread rounds to nearest, ties to even, now.

    The operands are built at run time so that no compiler folds the sums; the cases
    separate round-to-nearest from each directed mode (up, down, towards zero) for Python
    floats and for numpy arrays, which do not share an implementation.
    """
    one, u = float(np.float64(1.0)), float(np.float64(2.0**-53))
    scalar = (
        (one + u == one) and (one + 1.5 * u == one + 2 * u) and (-one - 1.5 * u == -one - 2 * u)
    )
    a, b = np.array([one, -one]), np.array([u, -u])
    vector = bool(np.all(a + b == a)) and bool(np.all(a + 1.5 * b == a + 2 * b))
    return scalar and vector


def require_nearest_rounding() -> None:
    """Raise unless :func:`rounds_to_nearest`: every certified bound assumes it.

    A library loaded into the process that calls ``fesetround`` and does not restore the
    mode would make every outward-rounded bound meaningless (docs/rigour.md, assumption 1).

    Raises
    ------
    SolverError
        The rounding mode is not round-to-nearest.
    """
    if not rounds_to_nearest():
        raise SolverError(
            "floating point",
            "the rounding mode is not round-to-nearest (a library changed it with "
            "fesetround?); no bound can be certified",
            "checking the arithmetic before bounding boxes",
        )


def rup(x: Arr) -> Arr:
    """A float >= ``x`` and >= every real number that rounds to ``x``.

    ``x (1 +- 2^-52)`` moves a nonzero ``x`` up by at least one ulp (the product is
    exact up to one more rounding, which is monotone); the smallest normal added covers
    underflow. Faster than :func:`numpy.nextafter` by two orders of magnitude.
    """
    return np.maximum(np.maximum(x * _UP, x * _DOWN) + _TINY, -_MAX)


def rdown(x: Arr) -> Arr:
    """A float <= ``x`` and <= every real number that rounds to ``x``.

    An overflow rounds a finite real above the largest float to ``inf``; as a lower end that
    would exclude the real itself, so ``inf`` comes back as the largest float (and ``-inf``
    from :func:`rup` as its negative).
    """
    return np.minimum(np.minimum(x * _UP, x * _DOWN) - _TINY, _MAX)


def point(x: Arr) -> Pair:
    """The degenerate interval ``[x, x]``."""
    x = np.asarray(x, dtype=np.float64)
    return x, x


def contains(iv: Pair, x: Arr) -> NDArray[np.bool_]:
    """Whether ``x`` lies in the interval, entrywise."""
    return (iv[0] <= x) & (x <= iv[1])


def sanitize(lo: Arr, hi: Arr) -> Pair:
    """Replace NaN endpoints by infinite ones (a NaN means "no information")."""
    bad = np.isnan(lo) | np.isnan(hi)
    if np.any(bad):
        lo = np.where(bad, -_INF, lo)
        hi = np.where(bad, _INF, hi)
    return lo, hi


def add(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> Pair:
    """``[a] + [b]``."""
    return rdown(al + bl), rup(ah + bh)


def sub(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> Pair:
    """``[a] - [b]``."""
    return rdown(al - bh), rup(ah - bl)


def neg(al: Arr, ah: Arr) -> Pair:
    """``-[a]`` (exact)."""
    return -ah, -al


def twice(al: Arr, ah: Arr) -> Pair:
    """``2 [a]`` (exact barring overflow, which gives inf and stays valid)."""
    return 2.0 * al, 2.0 * ah


def mul(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> Pair:
    """``[a] * [b]``.

    ``fmin``/``fmax`` skip the NaN of ``0 * inf``, whose real meaning is 0 (a real
    number times 0); an all-NaN product stays NaN and is sanitised later.
    """
    p1 = al * bl
    p2 = al * bh
    p3 = ah * bl
    p4 = ah * bh
    lo = np.fmin(np.fmin(p1, p2), np.fmin(p3, p4))
    hi = np.fmax(np.fmax(p1, p2), np.fmax(p3, p4))
    return rdown(lo), rup(hi)


def div(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> Pair:
    """``[a] / [b]``; ``[-inf, inf]`` when ``[b]`` contains 0."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        p1 = al / bl
        p2 = al / bh
        p3 = ah / bl
        p4 = ah / bh
    lo = np.fmin(np.fmin(p1, p2), np.fmin(p3, p4))
    hi = np.fmax(np.fmax(p1, p2), np.fmax(p3, p4))
    straddles = (bl <= 0.0) & (bh >= 0.0)
    lo = np.where(straddles, -_INF, rdown(lo))
    hi = np.where(straddles, _INF, rup(hi))
    return lo, hi


def sq(al: Arr, ah: Arr) -> Pair:
    """``[a]^2`` (tight: never negative)."""
    l2 = al * al
    h2 = ah * ah
    lo = np.where(al > 0.0, l2, np.where(ah < 0.0, h2, 0.0))
    return np.maximum(rdown(lo), 0.0), rup(np.maximum(l2, h2))


def sqrt(al: Arr, ah: Arr) -> Pair:
    """``sqrt([a])`` over the part of ``[a]`` that is >= 0 (correctly rounded)."""
    with np.errstate(invalid="ignore"):
        lo = np.maximum(rdown(np.sqrt(np.maximum(al, 0.0))), 0.0)
        hi = rup(np.sqrt(ah))
    return lo, hi


def _widen_rel(lo: Arr, hi: Arr) -> Pair:
    """Widen libm results by :data:`LIBM_MARGIN` relative (plus the smallest normal)."""
    tiny = np.finfo(np.float64).tiny
    return (
        rdown(lo - LIBM_MARGIN * np.abs(lo) - tiny),
        rup(hi + LIBM_MARGIN * np.abs(hi) + tiny),
    )


def _hits(lo: Arr, hi: Arr, phase: float) -> NDArray[np.bool_]:
    """Whether ``[lo, hi]`` (conservatively) contains ``phase + 2 k pi`` for an integer k.

    ``k`` is rounded towards smaller values and the comparison has slack, so the test
    errs towards "yes", which only widens the enclosure.
    """
    with np.errstate(invalid="ignore"):
        k = np.ceil((lo - phase) / _TWO_PI - _SLACK)
        return k * _TWO_PI + phase <= hi + _SLACK * (1.0 + np.abs(hi))


def _trig(al: Arr, ah: Arr, f: np.ufunc, top: float, bottom: float) -> Pair:
    """Range of a 2 pi periodic ``f`` with maximum 1 at ``top`` and minimum -1 at ``bottom``."""
    with np.errstate(invalid="ignore"):
        fa = f(al)
        fb = f(ah)
    margin = LIBM_MARGIN * 4.0  # absolute: 64 ulp of 1, covers any |result| <= 1
    lo = np.minimum(fa, fb) - margin
    hi = np.maximum(fa, fb) + margin
    wide = ~((ah - al) < _TWO_PI) | ~(np.abs(al) < _TRIG_MAX_ARG) | ~(np.abs(ah) < _TRIG_MAX_ARG)
    hi = np.where(wide | _hits(al, ah, top), 1.0, np.minimum(hi, 1.0))
    lo = np.where(wide | _hits(al, ah, bottom), -1.0, np.maximum(lo, -1.0))
    return lo, hi


def sin(al: Arr, ah: Arr) -> Pair:
    """``sin([a])``."""
    return _trig(al, ah, np.sin, 0.5 * np.pi, -0.5 * np.pi)


def cos(al: Arr, ah: Arr) -> Pair:
    """``cos([a])``."""
    return _trig(al, ah, np.cos, 0.0, np.pi)


def exp(al: Arr, ah: Arr) -> Pair:
    """``exp([a])``."""
    with np.errstate(over="ignore"):
        lo, hi = _widen_rel(np.exp(al), np.exp(ah))
    return np.maximum(lo, 0.0), hi


def log(al: Arr, ah: Arr) -> Pair:
    """``log([a])`` over the part of ``[a]`` that is > 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = np.where(al > 0.0, np.log(np.maximum(al, 0.0)), -_INF)
        hi = np.log(ah)
    return _widen_rel(lo, hi)


def fabs(al: Arr, ah: Arr) -> Pair:
    """``|[a]|`` (exact)."""
    lo = np.where(al >= 0.0, al, np.where(ah <= 0.0, -ah, 0.0))
    return lo, np.maximum(np.abs(al), np.abs(ah))


def fmin(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> Pair:
    """``min([a], [b])`` (exact)."""
    return np.minimum(al, bl), np.minimum(ah, bh)


def fmax(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> Pair:
    """``max([a], [b])`` (exact)."""
    return np.maximum(al, bl), np.maximum(ah, bh)


def pow_const(al: Arr, ah: Arr, p: float) -> Pair:
    """``[a]^p`` for a constant exponent ``p``.

    Integer ``p``: monotone in ``|a|`` (even) or in ``a`` (odd), negative ``p`` through
    a division. Other ``p``: over the part of ``[a]`` that is >= 0 (monotone).
    """
    if p == 0.0:
        one = np.ones_like(al)
        return one, one
    if float(p).is_integer():
        k = int(abs(p))
        if k % 2 == 0:
            ml, mh = fabs(al, ah)
        else:
            ml, mh = al, ah
        lo, hi = _widen_rel(np.power(ml, k), np.power(mh, k))
        if k % 2 == 0:
            lo = np.maximum(lo, 0.0)
        if p < 0:
            one = np.ones_like(al)
            return div(one, one, lo, hi)
        return lo, hi
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        bl = np.maximum(al, 0.0)
        vl = np.power(bl, p)
        vh = np.power(np.maximum(ah, 0.0), p)
    lo, hi = (vl, vh) if p > 0 else (vh, vl)
    lo, hi = _widen_rel(lo, hi)
    return np.maximum(lo, 0.0), hi


def sum_last(lo: Arr, hi: Arr) -> Pair:
    """Enclosure of the sum over the last axis, rounding outwards after every addition."""
    slo = lo[..., 0]
    shi = hi[..., 0]
    for j in range(1, lo.shape[-1]):
        slo, shi = add(slo, shi, lo[..., j], hi[..., j])
    return slo, shi
