"""Centred (mean-value) enclosures of a vector SX expression over many boxes at once.

For a C^1 expression ``f(q)`` and a box ``X`` with centre ``c``, the mean value theorem
gives, componentwise, ``f(X) ⊆ f(c) + J(X) (X - c)`` where ``J(X)`` encloses the Jacobian
over ``X``. The over-estimation of this form shrinks quadratically with the box width,
while the natural interval extension ``f(X)`` shrinks only linearly; the enclosure
returned is the intersection of the two, so it is never worse than either.

``f(c)`` is enclosed by the interval replay on the degenerate box ``[c, c]`` (so it
carries its rounding errors), ``J`` is CasADi's exact symbolic Jacobian of the same graph,
and ``X - c`` is rounded outwards. The per-dimension split scores
``sum_k |J_kj(X)| (hi_j - lo_j)`` tell branch and bound which variable the width comes
from (a variable the expression does not depend on scores 0 and is never split).

Examples
--------
>>> import casadi as ca, numpy as np
>>> q = ca.SX.sym("q", 1)
>>> enc = CentredEnclosure(ca.sin(q), q)
>>> lo, hi, _ = enc.enclose(np.array([[0.4]]), np.array([[0.6]]))
>>> bool(lo[0, 0] <= np.sin(0.4) and np.sin(0.6) <= hi[0, 0])
True
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.sx.affine import affine_eval, supports_affine
from vimcert.bounds.sx.program import SXProgram

__all__ = ["CentredEnclosure", "Linearisation"]

Arr = NDArray[np.float64]


@dataclass(frozen=True)
class Linearisation:
    """``f(c + d) = value + jac @ d + e`` with ``|e| <= rem`` for every ``|d_j| <= half_j``.

    Over each box, with ``c`` its float centre. ``value`` and ``jac`` are plain floats (the
    rounding errors of ``f(c)`` are inside ``rem``); ``rem`` is entrywise and second order
    in the box width: ``rad f(c) + sum_j sup_X |J_j - jac_j| half_j``, using the interval
    Jacobian over the box (mean value theorem per entry).

    Attributes
    ----------
    value
        ``(N, m)``.
    jac
        ``(N, m, n)``.
    rem
        ``(N, m)``, nonnegative.
    half
        ``(N, n)``: half-widths (rounded up) of the box about ``c``.
    score
        ``(N, n)``: split scores as in :meth:`CentredEnclosure.enclose`.
    """

    value: Arr
    jac: Arr
    rem: Arr
    half: Arr
    score: Arr


class CentredEnclosure:
    """Mean-value enclosure of a vector expression ``f(q)`` over boxes of ``q``.

    Parameters
    ----------
    expr
        SX column (or matrix, read column-major) of expressions in ``q``.
    q
        The SX symbol vector the boxes are over.

    Attributes
    ----------
    n
        Number of variables.
    m
        Number of expression entries.
    """

    def __init__(self, expr: ca.SX, q: ca.SX) -> None:
        flat = ca.densify(ca.vec(expr))
        jac = ca.densify(ca.jacobian(flat, q))
        self.n = int(q.numel())
        self.m = int(flat.numel())
        self._fn = ca.Function("f", [q], [flat])
        self._value = SXProgram(self._fn)
        # One graph for f and J so shared subexpressions are evaluated once.
        self._both = SXProgram(ca.Function("fj", [q], [ca.vertcat(flat, ca.vec(jac))]))
        self._affine = supports_affine(self._value)

    def points(self, x: Arr) -> Arr:
        """Float values at the rows of ``x``: shape ``(N, m)``.

        Few points go through CasADi's virtual machine (little per-call overhead), many
        through the vectorised numpy replay.
        """
        x = np.asarray(x, dtype=np.float64)
        if x.shape[0] <= 64:
            return np.asarray(self._fn(x.T)).reshape(self.m, x.shape[0]).T.copy()
        return self._value.floats(x)

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
        """Enclose ``f`` over each box.

        Parameters
        ----------
        lo, hi
            Box corners, shape ``(N, n)``.

        Returns
        -------
        tuple
            ``(flo, fhi, score)``: ``flo <= f(q) <= fhi`` for every ``q`` in box ``k``
            (shape ``(N, m)``), and per-variable split scores, shape ``(N, n)``.
        """
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        c = np.clip(lo + 0.5 * (hi - lo), lo, hi)
        fcl, fch = self._value.interval(c, c)
        both_l, both_h = self._both.interval(lo, hi)
        m, n = self.m, self.n
        nat_l, nat_h = both_l[:, :m], both_h[:, :m]
        # ca.vec of an (m, n) Jacobian is column-major: entry (k, j) sits at j*m + k.
        jl = both_l[:, m:].reshape(-1, n, m).transpose(0, 2, 1)
        jh = both_h[:, m:].reshape(-1, n, m).transpose(0, 2, 1)
        dl = iv.rdown(lo - c)[:, None, :]
        dh = iv.rup(hi - c)[:, None, :]
        pl, ph = iv.mul(jl, jh, dl, dh)
        sl, sh = iv.sum_last(pl, ph)
        mvl, mvh = iv.add(fcl, fch, sl, sh)
        flo = np.maximum(mvl, nat_l)
        fhi = np.minimum(mvh, nat_h)
        jmag = np.maximum(np.abs(jl), np.abs(jh))
        jmag = np.where(np.isfinite(jmag), jmag, np.finfo(np.float64).max)
        score = np.sum(jmag, axis=1) * (hi - lo)
        return flo, fhi, score

    def linearise(self, lo: Arr, hi: Arr) -> Linearisation:
        """First-order Taylor form with a rigorous second-order remainder, per box.

        Uses affine arithmetic (:mod:`vimcert.bounds.sx.affine`) when every operation of the
        expression has an affine rule (then ``half`` is 1 for every variable of nonzero
        width and ``jac`` holds the coefficients of the normalised variables), and the
        interval Jacobian (:meth:`linearise_jacobian`) otherwise.
        """
        if self._affine:
            c, a, e = affine_eval(self._value, lo, hi)
            half = np.where(np.asarray(hi) > np.asarray(lo), 1.0, 0.0)
            score = np.sum(np.abs(a), axis=1)
            return Linearisation(value=c, jac=a, rem=e, half=half, score=score)
        return self.linearise_jacobian(lo, hi)

    def linearise_jacobian(self, lo: Arr, hi: Arr) -> Linearisation:
        """First-order Taylor form from the interval Jacobian over the box (mean value).

        Parameters
        ----------
        lo, hi
            Box corners, shape ``(N, n)``.
        """
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        m, n = self.m, self.n
        c = np.clip(lo + 0.5 * (hi - lo), lo, hi)
        cl, ch = self._both.interval(c, c)
        value = cl[:, :m] + 0.5 * (ch[:, :m] - cl[:, :m])
        vrad = np.maximum(iv.rup(ch[:, :m] - value), iv.rup(value - cl[:, :m]))
        jac = cl[:, m:] + 0.5 * (ch[:, m:] - cl[:, m:])
        jac = jac.reshape(-1, n, m).transpose(0, 2, 1)
        both_l, both_h = self._both.interval(lo, hi)
        jl = both_l[:, m:].reshape(-1, n, m).transpose(0, 2, 1)
        jh = both_h[:, m:].reshape(-1, n, m).transpose(0, 2, 1)
        half = np.maximum(iv.rup(hi - c), iv.rup(c - lo))
        dev = np.maximum(iv.rup(jh - jac), iv.rup(jac - jl))
        dev = np.where(np.isfinite(dev), dev, np.inf)
        rem = _upper_sum(np.concatenate([vrad[:, :, None], dev * half[:, None, :]], axis=2))
        jmag = np.maximum(np.abs(jl), np.abs(jh))
        jmag = np.where(np.isfinite(jmag), jmag, np.finfo(np.float64).max)
        score = np.sum(jmag, axis=1) * (hi - lo)
        bad = ~np.all(np.isfinite(jac), axis=2) | ~np.isfinite(value)
        value = np.where(bad, 0.0, value)
        jac = np.where(bad[:, :, None], 0.0, jac)
        rem = np.where(bad, np.inf, rem)
        return Linearisation(value=value, jac=jac, rem=rem, half=half, score=score)


def _upper_sum(terms: Arr) -> Arr:
    """Upper bound of the exact sum of nonnegative terms over the last axis."""
    k = terms.shape[-1]
    # k - 1 additions and one multiplication per term, each within a relative u.
    return iv.rup(np.sum(terms, axis=-1) * (1.0 + 2.0 * (k + 2) * 2.0**-53))
