"""Sampled lower bounds of a maximum over a box: quasi-random sampling plus local ascent.

Everything here is *sampled*: the value returned is attained at the returned point (up to
floating-point evaluation), so it is a lower bound of the supremum, never a certificate.

Examples
--------
>>> import numpy as np
>>> best = sample_and_polish(lambda x: -np.sum((x - 0.3) ** 2, axis=1), np.zeros(2), np.ones(2))
>>> bool(abs(best.value) < 1e-8)
True
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["FD_STEP", "Attained", "halton_points", "local_ascent", "sample_and_polish"]

Arr = NDArray[np.float64]
ValueFn = Callable[[Arr], Arr]


@dataclass(frozen=True)
class Attained:
    """A value attained at a point.

    Attributes
    ----------
    value
        The function value at ``x``.
    x
        The point.
    """

    value: float
    x: Arr


def halton_points(lo: Arr, hi: Arr, count: int, seed: int = 0) -> Arr:
    """``count`` well-spread points in the box: a scrambled Halton sequence.

    (Written here because importing ``scipy.stats.qmc`` costs seconds, which would count
    against a bound's time budget.)
    """
    n = lo.size
    primes = _primes(n)
    rng = np.random.default_rng(seed)
    idx = np.arange(1, count + 1)
    unit = np.empty((count, n))
    for j, base in enumerate(primes):
        # Radical inverse of idx in this base, with a random digit permutation (scrambling).
        perm = rng.permutation(base)
        value = np.zeros(count)
        scale = 1.0 / base
        rest = idx.copy()
        while np.any(rest > 0):
            value += perm[rest % base] * scale
            rest //= base
            scale /= base
        unit[:, j] = value
    return lo + np.clip(unit, 0.0, 1.0) * (hi - lo)


def _primes(count: int) -> list[int]:
    out: list[int] = []
    k = 2
    while len(out) < count:
        if all(k % p for p in out):
            out.append(k)
        k += 1
    return out


def _safe(values: Arr) -> Arr:
    return np.where(np.isfinite(values), values, -np.inf)


#: Relative step of the forward differences of :func:`local_ascent` (scipy's default).
FD_STEP = float(np.sqrt(np.finfo(np.float64).eps))


def local_ascent(value: ValueFn, x0: Arr, lo: Arr, hi: Arr, max_iter: int = 60) -> Attained:
    """Polish ``x0`` with bounded L-BFGS-B on ``-value`` (forward-difference gradients).

    The value and its ``n`` forward differences are one vectorised call of ``value`` (one
    row per point), not ``n + 1`` calls: the enclosures evaluate rows in bulk, so this is
    several times faster on the 6/7-DoF arms. A step that would leave the box goes
    backwards. Returns the better of ``x0`` and the optimiser's point, evaluated by
    ``value``.
    """
    from scipy.optimize import minimize  # deferred: slow to import

    start = float(_safe(value(x0[None, :]))[0])
    free = hi > lo
    if not np.any(free):
        return Attained(start, x0.copy())
    cols = np.nonzero(free)[0]
    f_lo, f_hi = lo[free], hi[free]
    rows = np.arange(1, cols.size + 1)

    def negative_and_gradient(z: Arr) -> tuple[float, Arr]:
        h = FD_STEP * np.maximum(1.0, np.abs(z))
        h = np.where(z + h <= f_hi, h, -h)
        pts = np.repeat(x0[None, :], cols.size + 1, axis=0)
        pts[:, cols] = z
        pts[rows, cols] += h
        v = _safe(value(pts))
        neg = np.where(np.isfinite(v), -v, 1e300)
        grad = (neg[1:] - neg[0]) / h
        return float(neg[0]), np.where(np.isfinite(grad), grad, 0.0)

    res = minimize(
        negative_and_gradient,
        x0[free],
        jac=True,
        method="L-BFGS-B",
        bounds=list(zip(f_lo, f_hi)),
        options={"maxiter": max_iter},
    )
    x = x0.copy()
    x[free] = np.clip(res.x, f_lo, f_hi)
    v = float(_safe(value(x[None, :]))[0])
    if v > start:
        return Attained(v, x)
    return Attained(start, x0.copy())


def sample_and_polish(
    value: ValueFn,
    lo: Arr,
    hi: Arr,
    samples: int = 1024,
    starts: int = 3,
    seed: int = 0,
) -> Attained:
    """Best of ``samples`` Halton points (plus the centre), polished from the ``starts`` best.

    Parameters
    ----------
    value
        Vectorised function, rows of points to values.
    lo, hi
        The box.
    samples
        Number of sample points.
    starts
        Number of best samples the local ascent starts from.
    seed
        Scrambling seed.
    """
    pts = np.vstack([lo + 0.5 * (hi - lo), halton_points(lo, hi, samples, seed)])
    vals = _safe(value(pts))
    order = np.argsort(-vals)[:starts]
    best = Attained(float(vals[order[0]]), pts[order[0]].copy())
    for k in order:
        cand = local_ascent(value, pts[k], lo, hi)
        if cand.value > best.value:
            best = cand
    return best
