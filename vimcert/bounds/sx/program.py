"""Evaluate a CasADi SX function's instruction list on interval arrays (or plain floats).

A :class:`SXProgram` reads the algorithm of an SX-based :class:`casadi.Function` (one
input, one output) once, through ``instruction_id``/``instruction_input``/
``instruction_output``/``instruction_constant``, and replays it with numpy arrays whose
leading axis runs over many boxes (or points) at once. The interval replay uses the
outward-rounded operations of :mod:`vimcert.bounds.interval.arith`, so its result encloses the
exact real value of the function's expression graph for every input in the input box
(the graph's double constants taken as exact). Unsupported operations are refused when
the program is built, never skipped.

Examples
--------
>>> import casadi as ca, numpy as np
>>> q = ca.SX.sym("q", 2)
>>> prog = SXProgram(ca.Function("f", [q], [ca.sin(q[0]) * q[1]]))
>>> lo, hi = prog.interval(np.array([[0.0, 1.0]]), np.array([[0.1, 2.0]]))
>>> bool(lo[0, 0] <= 0.0 <= np.sin(0.1) * 2.0 <= hi[0, 0])
True
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.errors import SolverError

__all__ = ["SXProgram", "as_sx_function"]

Arr = NDArray[np.float64]

_UNARY: dict[int, Callable[[Arr, Arr], iv.Pair]] = {
    ca.OP_NEG: iv.neg,
    ca.OP_SQ: iv.sq,
    ca.OP_TWICE: iv.twice,
    ca.OP_SQRT: iv.sqrt,
    ca.OP_SIN: iv.sin,
    ca.OP_COS: iv.cos,
    ca.OP_EXP: iv.exp,
    ca.OP_LOG: iv.log,
    ca.OP_FABS: iv.fabs,
}
_BINARY: dict[int, Callable[[Arr, Arr, Arr, Arr], iv.Pair]] = {
    ca.OP_ADD: iv.add,
    ca.OP_SUB: iv.sub,
    ca.OP_MUL: iv.mul,
    ca.OP_DIV: iv.div,
    ca.OP_FMIN: iv.fmin,
    ca.OP_FMAX: iv.fmax,
}
_FLOAT_UNARY: dict[int, Callable[[Arr], Arr]] = {
    ca.OP_NEG: np.negative,
    ca.OP_SQ: np.square,
    ca.OP_TWICE: lambda x: 2.0 * x,
    ca.OP_SQRT: np.sqrt,
    ca.OP_SIN: np.sin,
    ca.OP_COS: np.cos,
    ca.OP_EXP: np.exp,
    ca.OP_LOG: np.log,
    ca.OP_FABS: np.abs,
    ca.OP_INV: np.reciprocal,
    ca.OP_ASSIGN: lambda x: x,
}
_FLOAT_BINARY: dict[int, Callable[[Arr, Arr], Arr]] = {
    ca.OP_ADD: np.add,
    ca.OP_SUB: np.subtract,
    ca.OP_MUL: np.multiply,
    ca.OP_DIV: np.divide,
    ca.OP_FMIN: np.fmin,
    ca.OP_FMAX: np.fmax,
    ca.OP_POW: np.power,
    ca.OP_CONSTPOW: np.power,
}
_SPECIAL = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_ASSIGN, ca.OP_INV}
_POWERS = {ca.OP_POW, ca.OP_CONSTPOW}
_OP_NAMES = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}


def as_sx_function(fn: ca.Function) -> ca.Function:
    """Return ``fn`` as an SX function (expanding an MX one), or raise :class:`SolverError`."""
    if fn.is_a("SXFunction"):
        return fn
    try:
        return fn.expand()
    except RuntimeError as exc:  # casadi raises RuntimeError for non-expandable graphs
        raise SolverError("casadi", str(exc).splitlines()[0], "expanding to SX") from exc


class SXProgram:
    """An SX function's algorithm, replayable on interval or float arrays.

    Parameters
    ----------
    fn
        A CasADi function with one dense vector input and one output; MX functions are
        expanded to SX first.

    Attributes
    ----------
    n_in
        Length of the input vector.
    n_out
        Number of structural nonzeros of the output (column-major order).
    """

    def __init__(self, fn: ca.Function) -> None:
        fn = as_sx_function(fn)
        if fn.n_in() != 1 or fn.n_out() != 1:
            raise SolverError("casadi", "expected one input and one output", "compiling SX")
        self.n_in = int(fn.nnz_in(0))
        self.n_out = int(fn.nnz_out(0))
        self.n_work = int(fn.sz_w())
        self._code: list[tuple[int, int, int, int, float]] = []
        for k in range(fn.n_instructions()):
            op = int(fn.instruction_id(k))
            ins = list(fn.instruction_input(k))
            outs = list(fn.instruction_output(k))
            const = float(fn.instruction_constant(k))
            if op not in _UNARY and op not in _BINARY and op not in _SPECIAL | _POWERS:
                name = _OP_NAMES.get(op, str(op))
                raise SolverError(
                    "casadi", f"operation {name} has no interval rule", "compiling SX"
                )
            if op == ca.OP_INPUT:
                self._code.append((op, outs[0], ins[1], ins[1], 0.0))
            elif op == ca.OP_OUTPUT:
                self._code.append((op, outs[1], ins[0], 0, 0.0))
            elif op == ca.OP_CONST:
                self._code.append((op, outs[0], 0, 0, const))
            else:
                a = ins[0]
                b = ins[1] if len(ins) > 1 else 0
                self._code.append((op, outs[0], a, b, 0.0))

    @property
    def code(self) -> list[tuple[int, int, int, int, float]]:
        """The instructions ``(op, out, a, b, const)``; for OP_INPUT ``b`` is the nonzero."""
        return self._code

    def interval(self, lo: Arr, hi: Arr) -> iv.Pair:
        """Enclose the function over each box.

        Parameters
        ----------
        lo, hi
            Box corners, shape ``(N, n_in)``.

        Returns
        -------
        tuple
            ``(lo, hi)`` of shape ``(N, n_out)``, enclosing the output over each box.
        """
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        n = lo.shape[0]
        out_lo = np.empty((n, self.n_out))
        out_hi = np.empty((n, self.n_out))
        wl: list[Arr] = [np.empty(0)] * max(self.n_work, 1)
        wh: list[Arr] = [np.empty(0)] * max(self.n_work, 1)
        zero = np.zeros(n)
        with np.errstate(all="ignore"):
            self._run_interval(lo, hi, out_lo, out_hi, wl, wh, zero)
        return iv.sanitize(out_lo, out_hi)

    def _run_interval(
        self,
        lo: Arr,
        hi: Arr,
        out_lo: Arr,
        out_hi: Arr,
        wl: list[Arr],
        wh: list[Arr],
        zero: Arr,
    ) -> None:
        for op, o, a, b, c in self._code:
            if op in _BINARY:
                wl[o], wh[o] = _BINARY[op](wl[a], wh[a], wl[b], wh[b])
            elif op in _UNARY:
                wl[o], wh[o] = _UNARY[op](wl[a], wh[a])
            elif op == ca.OP_INPUT:
                wl[o], wh[o] = lo[:, a], hi[:, a]
            elif op == ca.OP_OUTPUT:
                out_lo[:, o] = wl[a]
                out_hi[:, o] = wh[a]
            elif op == ca.OP_CONST:
                wl[o] = wh[o] = zero + c
            elif op == ca.OP_ASSIGN:
                wl[o], wh[o] = wl[a], wh[a]
            elif op == ca.OP_INV:
                one = zero + 1.0
                wl[o], wh[o] = iv.div(one, one, wl[a], wh[a])
            else:  # OP_POW / OP_CONSTPOW
                wl[o], wh[o] = self._pow(wl[a], wh[a], wl[b], wh[b])

    @staticmethod
    def _pow(al: Arr, ah: Arr, bl: Arr, bh: Arr) -> iv.Pair:
        """``[a]^[b]``: constant exponents exactly, otherwise ``exp(b log a)``."""
        if bl.size and np.all(bl == bl[0]) and np.all(bh == bl[0]):
            return iv.pow_const(al, ah, float(bl[0]))
        ll, lh = iv.log(al, ah)
        ml, mh = iv.mul(ll, lh, bl, bh)
        return iv.exp(ml, mh)

    def floats(self, x: Arr) -> Arr:
        """Evaluate the function at each row of ``x`` (shape ``(N, n_in)``) in floats."""
        x = np.asarray(x, dtype=np.float64)
        n = x.shape[0]
        out = np.empty((n, self.n_out))
        w: list[Arr] = [np.empty(0)] * max(self.n_work, 1)
        zero = np.zeros(n)
        with np.errstate(all="ignore"):
            for op, o, a, b, c in self._code:
                if op in _FLOAT_BINARY:
                    w[o] = _FLOAT_BINARY[op](w[a], w[b])
                elif op in _FLOAT_UNARY:
                    w[o] = _FLOAT_UNARY[op](w[a])
                elif op == ca.OP_INPUT:
                    w[o] = x[:, a]
                elif op == ca.OP_OUTPUT:
                    out[:, o] = w[a]
                else:  # OP_CONST
                    w[o] = zero + c
        return out
