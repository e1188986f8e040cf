"""Prove from an SX graph that each output is a trigonometric polynomial in its inputs.

A walk over the instruction list of an :class:`~vimcert.bounds.sx.program.SXProgram`
assigns every intermediate value a per-variable *trigonometric degree*: ``sin(q_k)`` and
``cos(q_k)`` of an input have degree 1 in ``q_k``, constants degree 0, a sum has the
entrywise maximum of its operands' degrees, a product their sum, a square twice the
degree, and division or any other operation is allowed only on a constant (degree-zero)
operand. An output of degree ``m_k`` in ``q_k`` then lies, as an exact real expression
of the graph, in the span of ``prod_k phi_k(q_k)`` with ``phi_k`` in
``{1, cos j q_k, sin j q_k : 1 <= j <= m_k}`` (products of ``cos``/``sin`` powers reduce
to these by the product-to-sum identities). That span is what
:mod:`vimcert.bounds.trig.poly` interpolates exactly.

The walk refuses (returns None) when an input is used other than through ``sin``/``cos``
(a prismatic coordinate, for instance) or when an operation other than ``+ - *`` touches
a non-constant value.

Examples
--------
>>> import casadi as ca
>>> q = ca.SX.sym("q", 3)
>>> f = ca.Function("f", [q], [ca.vertcat(ca.cos(q[1]) ** 2 * ca.sin(q[2]), 2.0)])
>>> trig_degrees(f).tolist()
[[0, 2, 1], [0, 0, 0]]
>>> trig_degrees(ca.Function("g", [q], [q[0] * ca.sin(q[1])])) is None
True
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.sx.program import SXProgram

__all__ = ["trig_degrees"]

IntArr = NDArray[np.int64]

_LINEAR = {ca.OP_ADD, ca.OP_SUB, ca.OP_FMIN, ca.OP_FMAX}
_SAME = {ca.OP_NEG, ca.OP_TWICE, ca.OP_ASSIGN}
_TRIG = {ca.OP_SIN, ca.OP_COS}
_BINARY = _LINEAR | {ca.OP_MUL, ca.OP_DIV, ca.OP_POW, ca.OP_CONSTPOW}


def trig_degrees(fn: ca.Function | SXProgram) -> IntArr | None:
    """Per-output, per-input trigonometric degrees, or None when not a trig polynomial.

    Parameters
    ----------
    fn
        An SX function of one vector input and one output (or its program).

    Returns
    -------
    numpy.ndarray or None
        ``(n_out, n_in)`` nonnegative integers: output ``i`` is a trigonometric
        polynomial of degree ``deg[i, k]`` in input ``k``.
    """
    prog = fn if isinstance(fn, SXProgram) else SXProgram(fn)
    n = prog.n_in
    zero = np.zeros(n, dtype=np.int64)
    # Per work slot: its degree vector and, for a bare input, the input's index.
    deg: list[IntArr] = [zero] * max(prog.n_work, 1)
    var: list[int] = [-1] * max(prog.n_work, 1)
    out = np.zeros((prog.n_out, n), dtype=np.int64)
    fixed = np.zeros(prog.n_out, dtype=bool)
    for op, o, a, b, _ in prog.code:
        if op == ca.OP_INPUT:
            deg[o], var[o] = zero, b
            continue
        if op == ca.OP_OUTPUT:
            if var[a] >= 0:
                return None  # a bare input as output is not a trig polynomial
            out[o], fixed[o] = deg[a], True
            continue
        if op == ca.OP_CONST:
            deg[o], var[o] = zero, -1
            continue
        da, va = deg[a], var[a]
        db, vb = (deg[b], var[b]) if op in _BINARY else (zero, -1)
        if op in _TRIG:
            if va < 0:
                if np.any(da):
                    return None  # sin of a non-constant expression
                deg[o] = zero
            else:
                d = zero.copy()
                d[va] = 1
                deg[o] = d
            var[o] = -1
            continue
        if va >= 0 or vb >= 0:
            return None  # an input used raw (not through sin/cos)
        if op in _LINEAR:
            if op in (ca.OP_FMIN, ca.OP_FMAX) and (np.any(da) or np.any(db)):
                return None
            deg[o] = np.maximum(da, db)
        elif op == ca.OP_MUL:
            deg[o] = da + db
        elif op == ca.OP_SQ:
            deg[o] = 2 * da
        elif op in _SAME:
            deg[o] = da
        elif op == ca.OP_DIV:
            if np.any(db):
                return None
            deg[o] = da
        else:
            if np.any(da) or np.any(db):
                return None
            deg[o] = zero
        var[o] = -1
    return out
