"""The nested (Horner) interval enclosure of a trigonometric polynomial over boxes.

:meth:`~vimcert.bounds.trig.poly.TrigPoly.enclose` sums the ranges of the monomials, so
the correlation between monomials that share factors is lost. Grouping the monomials by
their factors axis by axis,

``P(q) = sum_b phi_b(q_1) sum_c phi_c(q_2) ... sum_z phi_z(q_d) a_{b c ... z}``,

and evaluating the groups from the innermost axis outwards in interval arithmetic gives
an enclosure contained in the monomial sum's (subdistributivity: ``X (Y + Z)`` is a subset
of ``X Y + X Z``), often much narrower on wide boxes: on the Panda's dH/dq stack, boxes of
half-width 0.35 rad, the median entry width fell from 3.2-4.6 to 2.4-2.7 times the
sampled range (docs/bounds-tuning.md).

The compiled form (gcc, as for :mod:`vimcert.bounds.trig.kernel`) walks the pairs in one
loop per box and rounds every product and every addition outward; the NumPy form sums
each level at once and widens each sum by its ``gamma`` bound instead. Both are
rigorous; they differ only in the last bits.

Rigour: the basis ranges are those of
:meth:`~vimcert.bounds.trig.poly.TrigPoly._basis` (interval ``cos``/``sin``, outward
rounded); every interval product is outward rounded (:func:`~vimcert.bounds.interval.arith.mul`);
every float sum of ``k`` terms is widened by ``gamma_k`` times the sum of the terms'
magnitudes (Higham, Lemma 3.1), with a 1 % margin for the rounding of that bound; the
polynomial's certified residual ``eps`` is added last, so the result encloses ``f``, not
only ``P``.

Examples
--------
>>> import casadi as ca
>>> from vimcert.bounds.trig.poly import fit_trig_poly
>>> q = ca.SX.sym("q", 2)
>>> f = ca.Function("f", [q], [ca.cos(q[0]) * (ca.cos(q[1]) - ca.sin(q[1]))])
>>> p = fit_trig_poly(f)
>>> lo, hi = np.array([[0.0, 0.0]]), np.array([[0.5, 1.5]])
>>> nl, nh = NestedForm.of(p).enclose(lo, hi)
>>> ml, mh = p.enclose(lo, hi)
>>> bool(nl[0, 0] >= ml[0, 0] - 1e-12 and nh[0, 0] <= mh[0, 0] + 1e-12), bool(nh[0, 0] - nl[0, 0] < mh[0, 0] - ml[0, 0])
(True, True)
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import sparse

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.arith import gamma
from vimcert.bounds.trig.kernel import FLAGS
from vimcert.bounds.trig.poly import TrigPoly
from vimcert.cbuild import build_library, find_compiler
from vimcert.errors import SolverError

__all__ = ["NestedForm"]

Arr = NDArray[np.float64]
IntArr = NDArray[np.int64]


@dataclass(frozen=True)
class _Level:
    """One axis of the nested form: its groups' basis functions and where they sum to.

    ``basis[g]`` is the basis index (on ``axis``) of pair ``g`` of this level, ``up`` the
    0/1 matrix ``(pairs here, pairs one level out)`` that sums them into the next level
    out, ``terms`` the largest number of terms one of those sums has.
    """

    axis: int
    basis: IntArr
    up: sparse.csr_array
    terms: int


@dataclass(frozen=True)
class NestedForm:
    """The nested form of a :class:`~vimcert.bounds.trig.poly.TrigPoly`, ready to enclose.

    A *pair* of level ``L`` is a group of monomials that agree on their first ``L + 1``
    basis indices, and one output with a nonzero coefficient in it. Build with :meth:`of`.
    """

    poly: TrigPoly
    coef: Arr
    levels: tuple[_Level, ...]
    out_of_root: IntArr
    #: The pairs of all levels in one sequence, innermost first, for the compiled loop:
    #: each pair's basis column (into the concatenated basis ranges) and the index of the
    #: pair it is added to (a later pair, or ``n_pairs + e`` for output ``e``).
    flat_col: IntArr = field(repr=False)
    flat_parent: IntArr = field(repr=False)

    @classmethod
    def of(cls, poly: TrigPoly) -> NestedForm:
        """The nested form of ``poly`` (axes in the polynomial's order, the first outermost)."""
        index = np.asarray(poly.index, dtype=np.int64)
        s_idx, e_idx = np.nonzero(poly.coef)
        coef = np.asarray(poly.coef[s_idx, e_idx], dtype=np.float64)
        d = index.shape[1]
        # the pairs of the innermost level are the nonzero coefficients themselves
        key = np.concatenate([index[s_idx], e_idx[:, None]], axis=1)
        levels: list[_Level] = []
        offsets = np.concatenate([[0], np.cumsum(2 * np.asarray(poly.degree, np.int64) + 1)])
        cols: list[IntArr] = []
        ups: list[IntArr] = []
        for axis in range(d - 1, -1, -1):
            basis = key[:, axis].copy()
            outer = np.concatenate([key[:, :axis], key[:, -1:]], axis=1)
            uniq, inv = np.unique(outer, axis=0, return_inverse=True)
            inv = np.asarray(inv, dtype=np.int64).reshape(-1)
            up = sparse.csr_array(
                (np.ones(inv.size), (np.arange(inv.size), inv)), shape=(inv.size, uniq.shape[0])
            )
            terms = int(np.max(np.bincount(inv))) if inv.size else 1
            levels.append(_Level(axis, basis, up, terms))
            cols.append(offsets[axis] + basis)
            ups.append(inv)
            key = uniq
        out_of_root = np.asarray(key[:, -1], dtype=np.int64)
        sizes = np.array([c.size for c in cols], dtype=np.int64)
        starts = np.concatenate([[0], np.cumsum(sizes)])
        n_pairs = int(starts[-1])
        parents = [starts[i + 1] + ups[i] for i in range(len(ups) - 1)]
        if ups:
            parents.append(n_pairs + out_of_root[ups[-1]])
        flat_col = np.ascontiguousarray(np.concatenate(cols) if cols else np.zeros(0), np.int64)
        flat_parent = np.ascontiguousarray(
            np.concatenate(parents) if parents else np.zeros(0), np.int64
        )
        return cls(poly, coef, tuple(levels), out_of_root, flat_col, flat_parent)

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """Rigorous enclosures ``(N, E)`` of ``f`` (the residual included) over each box."""
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        n_box, n_out = lo.shape[0], self.poly.n_out
        blo, bhi = self.poly._basis(lo, hi)
        lib = _library()
        if lib is not None and self.levels:
            return self._compiled(lib, blo, bhi, n_box, n_out)
        vlo = np.broadcast_to(self.coef, (n_box, self.coef.size))
        vhi = vlo
        for lev in self.levels:
            plo, phi = iv.mul(blo[lev.axis][:, lev.basis], bhi[lev.axis][:, lev.basis], vlo, vhi)
            vlo, vhi = _sum_into(plo, phi, lev.up, lev.terms)
        root = sparse.csr_array(
            (
                np.ones(self.out_of_root.size),
                (np.arange(self.out_of_root.size), self.out_of_root),
            ),
            shape=(self.out_of_root.size, n_out),
        )
        terms = int(np.max(np.bincount(self.out_of_root))) if self.out_of_root.size else 1
        vlo, vhi = _sum_into(vlo, vhi, root, terms)
        eps = self.poly.eps[None, :]
        return iv.rdown(vlo - eps), iv.rup(vhi + eps)

    def _compiled(
        self, lib: Any, blo: list[Arr], bhi: list[Arr], n_box: int, n_out: int
    ) -> tuple[Arr, Arr]:
        """:meth:`enclose` in the compiled loop, from the basis ranges of each axis."""
        b_lo = np.ascontiguousarray(np.concatenate(blo, axis=1), np.float64)
        b_hi = np.ascontiguousarray(np.concatenate(bhi, axis=1), np.float64)
        n_pairs = int(self.flat_col.size)
        out_lo = np.empty((n_box, n_out))
        out_hi = np.empty((n_box, n_out))
        work = np.empty(2 * (n_pairs + n_out) * _BLOCK)
        eps = np.ascontiguousarray(self.poly.eps, np.float64)
        coef = np.ascontiguousarray(self.coef, np.float64)
        lib.vn_nested(
            n_box, b_lo.shape[1], _ptr(b_lo), _ptr(b_hi), n_pairs, coef.size,
            _ptr(self.flat_col), _ptr(self.flat_parent), _ptr(coef), n_out, _ptr(eps),
            _ptr(work), _ptr(out_lo), _ptr(out_hi),
        )  # fmt: skip
        return out_lo, out_hi


#: Boxes per block of the compiled loop (``BLOCK`` in its source).
_BLOCK = 16

_SOURCE = r"""
#include <stdint.h>
#include <float.h>
/* rup/rdown as vimcert.bounds.interval.arith (round to nearest, then x (1 +- 2^-52) and
   the smallest normal): each covers the exact result of the one operation before it. */
static const double UP = 1.0 + 0x1p-52;
static const double DOWN = 1.0 - 0x1p-52;
static const double TINY = 0x1p-1022;
static inline double np_max(double a, double b) { return (a >= b || a != a) ? a : b; }
static inline double np_min(double a, double b) { return (a <= b || a != a) ? a : b; }
static inline double np_fmax(double a, double b) { return (a >= b || b != b) ? a : b; }
static inline double np_fmin(double a, double b) { return (a <= b || b != b) ? a : b; }
static inline double rup(double x) { return np_max(np_max(x * UP, x * DOWN) + TINY, -DBL_MAX); }
static inline double rdown(double x) { return np_min(np_min(x * UP, x * DOWN) - TINY, DBL_MAX); }

/* The nested form, in blocks of BLOCK boxes (each pair's tables read once per block, the
   boxes innermost): pair g's value (its coefficient for the innermost pairs, else the sum
   of its children) times its basis range is added to pair parent[g] (always later in
   the sequence); the outputs are the last n_out slots. Per box the operations are the
   same as one box at a time, in the same order. */
#define BLOCK 16
void vn_nested(int64_t n_box, int64_t n_basis, const double* blo, const double* bhi,
               int64_t n_pairs, int64_t n_inner, const int64_t* col, const int64_t* parent,
               const double* coef, int64_t n_out, const double* eps, double* work,
               double* out_lo, double* out_hi) {
    double* wl = work;
    double* wh = work + (n_pairs + n_out) * BLOCK;
    for (int64_t b0 = 0; b0 < n_box; b0 += BLOCK) {
        int64_t nb = n_box - b0 < BLOCK ? n_box - b0 : BLOCK;
        for (int64_t g = n_inner * BLOCK; g < (n_pairs + n_out) * BLOCK; ++g) {
            wl[g] = 0.0; wh[g] = 0.0;
        }
        /* the innermost pairs hold a point (their coefficient): of the four products
           two pairs are equal, so this is the general step below, bit for bit */
        for (int64_t g = 0; g < n_inner; ++g) {
            const double c = coef[g];
            double* tl = wl + parent[g] * BLOCK;
            double* th = wh + parent[g] * BLOCK;
            for (int64_t l = 0; l < nb; ++l) {
                const int64_t at = (b0 + l) * n_basis + col[g];
                double p1 = blo[at] * c, p3 = bhi[at] * c;
                tl[l] = rdown(tl[l] + rdown(np_fmin(p1, p3)));
                th[l] = rup(th[l] + rup(np_fmax(p1, p3)));
            }
        }
        for (int64_t g = n_inner; g < n_pairs; ++g) {
            const double* vl = wl + g * BLOCK;
            const double* vh = wh + g * BLOCK;
            double* tl = wl + parent[g] * BLOCK;
            double* th = wh + parent[g] * BLOCK;
            for (int64_t l = 0; l < nb; ++l) {
                const int64_t at = (b0 + l) * n_basis + col[g];
                double al = blo[at], ah = bhi[at];
                double p1 = al * vl[l], p2 = al * vh[l], p3 = ah * vl[l], p4 = ah * vh[l];
                double pl = rdown(np_fmin(np_fmin(p1, p2), np_fmin(p3, p4)));
                double ph = rup(np_fmax(np_fmax(p1, p2), np_fmax(p3, p4)));
                tl[l] = rdown(tl[l] + pl);
                th[l] = rup(th[l] + ph);
            }
        }
        for (int64_t e = 0; e < n_out; ++e) {
            for (int64_t l = 0; l < nb; ++l) {
                out_lo[(b0 + l) * n_out + e] = rdown(wl[(n_pairs + e) * BLOCK + l] - eps[e]);
                out_hi[(b0 + l) * n_out + e] = rup(wh[(n_pairs + e) * BLOCK + l] + eps[e]);
            }
        }
    }
}
"""


@cache
def _library() -> Any:
    """The compiled nested form, or None (no compiler, or it failed: NumPy then)."""
    if find_compiler() is None:
        return None
    try:
        lib = build_library(
            {"vimcert_nested.c": _SOURCE},
            area="bounds",
            prefix="nested",
            context="compiling the nested trig enclosure",
            flags=FLAGS,
        )
    except SolverError:
        return None
    d, i, n = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int64), ctypes.c_int64
    lib.vn_nested.argtypes = [n, n, d, d, n, n, i, i, d, n, d, d, d, d]
    lib.vn_nested.restype = None
    return lib


def _ptr(a: NDArray[Any]) -> Any:
    kind = ctypes.c_double if a.dtype == np.float64 else ctypes.c_int64
    return a.ctypes.data_as(ctypes.POINTER(kind))


def _sum_into(plo: Arr, phi: Arr, up: sparse.csr_array, terms: int) -> tuple[Arr, Arr]:
    """Interval sums ``plo @ up``, ``phi @ up`` widened by their float rounding."""
    slo = np.asarray(up.T @ plo.T, dtype=np.float64).T
    shi = np.asarray(up.T @ phi.T, dtype=np.float64).T
    mag = np.asarray(up.T @ np.maximum(np.abs(plo), np.abs(phi)).T, dtype=np.float64).T
    err = iv.rup(mag * gamma(terms + 1, 1.01))
    return iv.rdown(slo - err), iv.rup(shi + err)
