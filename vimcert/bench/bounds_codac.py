"""A certified peer for the bounds bench: Codac (IBEX's interval arithmetic) + bisection.

Codac (``pip install 'vimcert[bench]'``) evaluates an analytic function over a box with
outward rounding. :func:`codac_entries` rebuilds H's upper triangle in Codac from the
instructions of CasADi's SX graph (the same model vimcert bounds, none of vimcert's
enclosures), and :func:`codac_eig_bound` runs a best-first bisection for the same wall time
as vimcert: each box's bound is Gershgorin's disc on Codac's interval H (``lambda_max <=
max_i sup H_ii + sum_j |H_ij|``, ``lambda_min >= min_i inf H_ii - sum_j |H_ij|``, the sums
in Codac's interval arithmetic), every box kept covered, the worst box split along its
widest side. That is what Codac can express about the extreme eigenvalues of H; it has no
spectral norm of an interval matrix, so c_H and zeta are not compared.

Examples
--------
>>> import casadi as ca
>>> q = ca.SX.sym("q", 1)
>>> H = ca.SX(2, 2)
>>> H[0, 0], H[1, 1], H[0, 1], H[1, 0] = 2 + ca.cos(q[0]), 1.0, 0.0, 0.0
>>> if available():
...     up, boxes = codac_eig_bound(H, q, np.array([-1.0]), np.array([1.0]), 0.2, "max")
...     print(3.0 <= up <= 3.01, boxes > 1)
... else:
...     print(True, True)
True True
"""

from __future__ import annotations

import heapq
import time
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.errors import SolverError

__all__ = ["available", "codac_eig_bound", "codac_entries"]

Arr = NDArray[np.float64]


def available() -> bool:
    """Whether Codac is installed (found, not imported: importing IBEX switches this
    process's rounding mode, which vimcert's bounds then refuse)."""
    import importlib.util

    return importlib.util.find_spec("codac") is not None


def _unary(c: Any, op: int, a: Any) -> Any:
    table = {
        ca.OP_NEG: lambda x: -x,
        ca.OP_SIN: c.sin,
        ca.OP_COS: c.cos,
        ca.OP_SQ: c.sqr,
        ca.OP_TWICE: lambda x: 2.0 * x,
        ca.OP_SQRT: c.sqrt,
        ca.OP_EXP: c.exp,
        ca.OP_ASSIGN: lambda x: x,
    }
    if op not in table:
        raise SolverError("codac", f"CasADi operation {op} has no Codac counterpart here", "")
    return table[op](a)


def _binary(op: int, a: Any, b: Any) -> Any:
    if op == ca.OP_ADD:
        return a + b
    if op == ca.OP_SUB:
        return a - b
    if op == ca.OP_MUL:
        return a * b
    if op == ca.OP_DIV:
        return a / b
    raise SolverError("codac", f"CasADi operation {op} has no Codac counterpart here", "")


class _Entries:
    """Codac functions of consecutive runs of H's entries, evaluated as one list."""

    def __init__(self, parts: list[Any]) -> None:
        self.parts = parts

    def eval(self, box: Any) -> list[Any]:
        """The interval entries over ``box``."""
        out: list[Any] = []
        for f in self.parts:
            y = f.eval(box)
            out.extend(y[i] for i in range(y.size()))
        return out


def codac_entries(H: ca.SX, q: ca.SX) -> tuple[Any, int]:
    """H's upper triangle (``numpy.triu_indices`` order) as Codac analytic functions of q.

    This imports Codac into the calling process (see :func:`codac_eig_bound`).

    Returns
    -------
    (entries, k)
        An object whose ``eval(box)`` gives the interval entries (one per upper-triangle
        element, from Codac's functions) and the size of H.

    Raises
    ------
    SolverError
        When the graph uses an operation this translation does not cover.
    """
    return _translate(_upper_function(H, q)), int(H.size1())


def _upper_function(H: ca.SX, q: ca.SX) -> ca.Function:
    iu = np.triu_indices(int(H.size1()))
    return ca.Function("h", [q], [ca.vertcat(*[H[int(i), int(j)] for i, j in zip(*iu)])])


def _translate(fn: ca.Function) -> _Entries:
    import codac as c

    x = c.VectorVar(int(fn.size1_in(0)))
    work: dict[int, Any] = {}
    outs: dict[int, Any] = {}
    for n in range(fn.n_instructions()):
        op = fn.instruction_id(n)
        ins, out = fn.instruction_input(n), fn.instruction_output(n)
        if op == ca.OP_INPUT:
            work[out[0]] = x[int(ins[1])]
        elif op == ca.OP_OUTPUT:
            outs[int(out[1])] = work[ins[0]]
        elif op == ca.OP_CONST:
            work[out[0]] = c.ScalarExpr(float(fn.instruction_constant(n)))
        elif len(ins) == 1:
            work[out[0]] = _unary(c, op, work[ins[0]])
        else:
            work[out[0]] = _binary(op, work[ins[0]], work[ins[1]])
    zero = c.ScalarExpr(0.0)
    entries = [outs.get(i, zero) for i in range(int(fn.size1_out(0)))]
    # Codac's vec() takes at most 10 components: one function per run of 10 entries
    parts = [
        c.AnalyticFunction([x], c.vec(*entries[s : s + 10])) for s in range(0, len(entries), 10)
    ]
    return _Entries(parts)


def _gershgorin(c: Any, y: Any, k: int, sense: str) -> float:
    """The Gershgorin bound of one box's interval H (entries ``y``, upper triangle)."""
    iu = np.triu_indices(k)
    pos = {(int(i), int(j)): n for n, (i, j) in enumerate(zip(*iu))}
    best = -np.inf if sense == "max" else np.inf
    for i in range(k):
        radius = c.Interval(0.0)
        for j in range(k):
            if j != i:
                radius = radius + c.Interval(y[pos[(min(i, j), max(i, j))]].mag())
        if sense == "max":
            best = max(best, float((y[pos[(i, i)]] + radius).ub()))
        else:
            best = min(best, float((y[pos[(i, i)]] - radius).lb()))
    return best


def codac_eig_bound(
    H: ca.SX, q: ca.SX, lo: Arr, hi: Arr, seconds: float, sense: str = "max"
) -> tuple[float, int]:
    """Certified bound of ``max_q lambda_max(H)`` (``"max"``) or ``min_q lambda_min(H)``.

    Best-first bisection for ``seconds`` of wall time (the peer's budget is vimcert's
    time), Gershgorin on Codac's interval H per box. It runs in a child process: importing
    IBEX switches the FPU's rounding mode and leaves it switched, and vimcert's own bounds
    refuse to run in a process whose rounding mode is not round-to-nearest
    (:func:`~vimcert.bounds.interval.arith.require_nearest_rounding`).

    Returns
    -------
    (bound, boxes)
        The certified bound over the whole box and the number of boxes evaluated.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    blob = _upper_function(H, q).serialize()
    args = (blob, int(H.size1()), np.asarray(lo, float), np.asarray(hi, float))
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=ctx) as pool:
        out: tuple[float, int] = pool.submit(_bisect, *args, float(seconds), sense).result()
    return out


def _bisect(blob: str, k: int, lo: Arr, hi: Arr, seconds: float, sense: str) -> tuple[float, int]:
    import codac as c

    fn = _translate(ca.Function.deserialize(blob))
    sign = 1.0 if sense == "max" else -1.0

    def bound(box: Any) -> float:
        return sign * _gershgorin(c, fn.eval(box), k, sense)

    root = c.IntervalVector([[float(a), float(b)] for a, b in zip(lo, hi)])
    heap: list[tuple[float, int, Any]] = [(-bound(root), 0, root)]
    boxes, t0 = 1, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        neg, _, box = heapq.heappop(heap)
        for child in box.bisect(box.max_diam_index(), 0.5):
            b = min(bound(child), -neg)  # a child is inside its parent
            boxes += 1
            heapq.heappush(heap, (-b, boxes, child))
    return sign * -heap[0][0], boxes
