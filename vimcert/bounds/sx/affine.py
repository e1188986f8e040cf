"""First-order affine arithmetic: replay an SX program on affine forms, with rounding.

Over a box ``q = c + r * eps`` (``|eps_j| <= 1``) every intermediate value ``x`` is kept as
``x0 + sum_j x_j eps_j`` plus an error radius ``e``: the exact real value lies within
``e`` of the affine form for every ``eps``. Correlations between variables survive through
the whole expression graph (unlike interval arithmetic, where ``x - x`` is not 0), so the
result is a first-order Taylor form whose remainder is second order in the box width and
far tighter than the interval Jacobian's. It feeds the same second-order eigenvalue bounds
(:mod:`vimcert.bounds.taylor.linear`) as :meth:`vimcert.bounds.sx.centred.CentredEnclosure.linearise`.

What makes it rigorous
----------------------
- ``+``, ``-``: coefficients add; each rounded coefficient is off by at most ``u`` times its
  magnitude, so ``2^-52 (|x0| + sum |x_j|)`` joins ``e``.
- ``*``: ``(x0 + X)(y0 + Y) = x0 y0 + x0 Y + y0 X + X Y`` with
  ``X Y = sum_j x_j y_j eps_j^2 + sum_{j != k} x_j y_k eps_j eps_k``; ``eps_j^2`` lies in
  ``[0, 1]`` so half of ``sum_j x_j y_j`` moves to the centre; the rest, the error terms
  and the rounding of the products go into ``e``.
- ``sin``/``cos``: Taylor at the centre, ``f(x) = f(x0) + f'(x0)(x - x0) + rho`` with
  ``|rho| <= M2 R^2 / 2``, ``R`` the form's radius and ``M2`` the maximum of ``|f|`` over
  the form's range (an interval bound); libm errors are covered by
  :data:`~vimcert.bounds.interval.arith.LIBM_MARGIN`-sized absolute terms. When the plain
  interval range is less than half as wide, it is used instead (a constant form).
- Every error radius is multiplied by ``1 + 2^-40`` and increased by the smallest normal
  number, which dominates the rounding of the error computation itself (a few dozen
  operations on nonnegative numbers).

Examples
--------
>>> import casadi as ca, numpy as np
>>> from vimcert.bounds.sx.program import SXProgram
>>> q = ca.SX.sym("q", 1)
>>> prog = SXProgram(ca.Function("f", [q], [q * q - q * q]))
>>> c, a, e = affine_eval(prog, np.array([[0.0]]), np.array([[1.0]]))
>>> bool(abs(c[0, 0]) + abs(a[0, 0, 0]) + e[0, 0] < 1e-12)
True
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.sx.program import SXProgram

__all__ = ["AFFINE_OPS", "Form", "affine_eval", "supports_affine"]

Arr = NDArray[np.float64]
# centre (N,), coefficients (N, n), error radius (N,), cached sum_j |coefficient_j| (N,)
Form = tuple[Arr, Arr, Arr, Arr]

_U2 = 2.0**-52  # u / (1 - u) rounded up: bound of one rounding relative to the result
_SAFE = 1.0 + 2.0**-40
_TINY = 2.0**-1022
_LIBM = 4.0 * iv.LIBM_MARGIN  # absolute libm error allowance for |sin|, |cos| <= 1

AFFINE_OPS = frozenset(
    {
        ca.OP_ADD,
        ca.OP_SUB,
        ca.OP_MUL,
        ca.OP_NEG,
        ca.OP_TWICE,
        ca.OP_SQ,
        ca.OP_SIN,
        ca.OP_COS,
        ca.OP_CONST,
        ca.OP_INPUT,
        ca.OP_OUTPUT,
        ca.OP_ASSIGN,
    }
)


def supports_affine(prog: SXProgram) -> bool:
    """Whether every operation of ``prog`` has an affine rule here."""
    return all(op in AFFINE_OPS for op, *_ in prog.code)


def _err(total: Arr) -> Arr:
    return total * _SAFE + _TINY


def _form(c: Arr, a: Arr, e: Arr) -> Form:
    """A form with its cached coefficient magnitude ``s = sum_j |a_j|`` (rounded sum)."""
    return c, a, e, np.sum(np.abs(a), axis=1)


def _add(x: Form, y: Form, sign: float) -> Form:
    c = x[0] + sign * y[0]
    a = x[1] + sign * y[1]
    f = _form(c, a, x[2])
    e = _err(x[2] + y[2] + _U2 * (np.abs(c) + f[3]))
    return c, a, e, f[3]


def _mul(x: Form, y: Form) -> Form:
    n = x[1].shape[1]
    sx, sy = x[3], y[3]
    diag = x[1] * y[1]
    half_diag = 0.5 * np.sum(diag, axis=1)
    abs_diag = np.sum(np.abs(diag), axis=1)
    c0 = x[0] * y[0]
    c = c0 + half_diag
    a = x[0][:, None] * y[1] + y[0][:, None] * x[1]
    ax0, ay0 = np.abs(x[0]), np.abs(y[0])
    cross = sx * sy - 0.5 * abs_diag  # = sum_{j!=k} |x_j y_k| + half the diagonal
    # c0 and c: 2 roundings; each a_j: 3 (sum_j |x0 y_j| + |y0 x_j| = |x0| sy + |y0| sx);
    # the diagonal sum: n + 1 per term; sx, sy (n roundings each) enter the cross term.
    rounding = _U2 * (
        np.abs(c0)
        + np.abs(c)
        + 2.0 * (ax0 * sy + ay0 * sx)
        + (n + 2.0) * abs_diag
        + (2.0 * n + 2.0) * sx * sy
    )
    e = _err(
        ax0 * y[2] + ay0 * x[2] + np.maximum(cross, 0.0) + x[2] * (sy + y[2]) + y[2] * sx + rounding
    )
    return c, a, e, np.sum(np.abs(a), axis=1)


def _trig(x: Form, f: np.ufunc, df: np.ufunc, df_sign: float, rng: iv.Pair) -> Form:
    """``f(x)`` for ``f`` = sin (``df`` = cos, sign +) or cos (``df`` = sin, sign -)."""
    c0, a0, e0, s0 = x
    rad = s0 + e0
    lo, hi = rng
    m2 = np.maximum(np.abs(lo), np.abs(hi))  # |f''| = |f| for sin and cos
    fc = f(c0)
    slope = df_sign * df(c0)
    a = slope[:, None] * a0
    sa = np.abs(slope) * s0
    e = _err(
        (np.abs(slope) + _LIBM) * e0
        + 0.5 * m2 * rad * rad
        + _LIBM * (1.0 + s0)
        + _U2 * (np.abs(fc) + 2.0 * sa)
    )
    # The plain range as a constant form, only when much narrower: a constant form drops
    # the correlation with the inputs, which costs more downstream than a little width.
    mid = 0.5 * (lo + hi)
    half = _err(np.maximum(hi - mid, mid - lo) + _U2 * np.abs(mid))
    use_range = 2.0 * half <= sa + e
    c = np.where(use_range, mid, fc)
    a = np.where(use_range[:, None], 0.0, a)
    e = np.where(use_range, half, e)
    return c, a, e, np.where(use_range, 0.0, sa * _SAFE)


def affine_eval(prog: SXProgram, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
    """Affine forms of the program's outputs over each box.

    Parameters
    ----------
    prog
        A program whose operations all satisfy :func:`supports_affine`.
    lo, hi
        Box corners ``(N, n)``.

    Returns
    -------
    tuple
        ``(c, a, e)`` of shapes ``(N, m)``, ``(N, m, n)``, ``(N, m)``: for every ``q`` in
        box ``k`` there is ``|eps| <= 1`` with ``q = centre + half * eps`` and
        ``|f_i(q) - c[k, i] - a[k, i] @ eps| <= e[k, i]``.
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    n_box, n = lo.shape
    centre = np.clip(lo + 0.5 * (hi - lo), lo, hi)
    half = np.maximum(iv.rup(hi - centre), iv.rup(centre - lo))
    half = np.where(hi > lo, half, 0.0)
    out_c = np.empty((n_box, prog.n_out))
    out_a = np.empty((n_box, prog.n_out, n))
    out_e = np.empty((n_box, prog.n_out))
    empty = np.empty(0)
    w: list[Form] = [(empty, np.empty((0, 0)), empty, empty)] * max(prog.n_work, 1)
    zero = np.zeros(n_box)
    zero_a = np.zeros((n_box, n))
    with np.errstate(all="ignore"):
        for op, o, a, b, const in prog.code:
            if op == ca.OP_MUL:
                w[o] = _mul(w[a], w[b])
            elif op == ca.OP_ADD:
                w[o] = _add(w[a], w[b], 1.0)
            elif op == ca.OP_SUB:
                w[o] = _add(w[a], w[b], -1.0)
            elif op == ca.OP_SQ:
                w[o] = _mul(w[a], w[a])
            elif op == ca.OP_NEG:
                x = w[a]
                w[o] = (-x[0], -x[1], x[2], x[3])
            elif op == ca.OP_TWICE:
                x = w[a]
                w[o] = (2.0 * x[0], 2.0 * x[1], 2.0 * x[2], 2.0 * x[3])
            elif op in (ca.OP_SIN, ca.OP_COS):
                x = w[a]
                rad = x[3] + x[2]
                rng = (iv.sin if op == ca.OP_SIN else iv.cos)(
                    iv.rdown(x[0] - rad), iv.rup(x[0] + rad)
                )
                if op == ca.OP_SIN:
                    w[o] = _trig(x, np.sin, np.cos, 1.0, rng)
                else:
                    w[o] = _trig(x, np.cos, np.sin, -1.0, rng)
            elif op == ca.OP_INPUT:
                coeff = np.zeros((n_box, n))
                coeff[:, b] = half[:, b]
                w[o] = (centre[:, b].copy(), coeff, zero, half[:, b].copy())
            elif op == ca.OP_CONST:
                w[o] = (zero + const, zero_a, zero, zero)
            elif op == ca.OP_ASSIGN:
                w[o] = w[a]
            elif op == ca.OP_OUTPUT:
                x = w[a]
                out_c[:, o] = x[0]
                out_a[:, o, :] = x[1]
                out_e[:, o] = x[2]
            else:  # pragma: no cover - guarded by supports_affine
                raise ValueError(f"no affine rule for operation {op}")
    bad = ~(np.isfinite(out_c) & np.isfinite(out_e) & np.all(np.isfinite(out_a), axis=2))
    out_e = np.where(bad, np.inf, out_e)
    out_c = np.where(bad, 0.0, out_c)
    out_a = np.where(bad[:, :, None], 0.0, out_a)
    return out_c, out_a, out_e
