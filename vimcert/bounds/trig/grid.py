"""Interpolation of one group of outputs on its own tensor grid, with a certified residual.

Also the bookkeeping of the groups: :func:`group_degrees` (outputs of equal degrees),
:func:`grid_size` and :func:`merge_groups` (one monomial table for all outputs).

:func:`~vimcert.bounds.trig.poly.fit_trig_poly` groups the outputs of an SX function by
their trigonometric degrees (:func:`~vimcert.bounds.trig.degree.trig_degrees`) and fits
each group here, on the grid of its own variables and degrees only: an entry ``H_ij`` of
a serial chain's mass matrix depends on the joints after ``min(i, j)`` alone, so most
groups need far fewer than the ``prod_k (2 m_k + 1)`` points of the union of all
variables (the Panda's 28 entries: 5^6 = 15625 points for ``H_00``, 1 for ``H_66``).

For a group of degrees ``m_k`` in its variables (the span
``T = prod_k span{1, cos j q_k, sin j q_k : j <= m_k}``):

1. :func:`tensor_coefficients` interpolates on the grid ``theta_kj = 2 pi j / (2 m_k + 1)``
   (a real discrete Fourier transform per axis);
2. the caller drops coefficients below a threshold (they are set to exact zeros, which the
   residual accounts for);
3. :func:`residual` bounds ``sup_q |f - P|``: ``E = f - P`` lies in ``T`` too, so it
   equals its own interpolant, ``E(q) = sum_p E(q_p) prod_k l_{p_k}(q_k)`` with the
   Lagrange functions ``l_j(t) = D_m(t - theta_j) / (2 m + 1)``, ``|D_m| <= 2 m + 1``,
   hence ``sup |E| <= prod_k (2 m_k + 1) max_p |E(q_p)|``. ``f`` at the exact nodes is
   enclosed by interval replay of the graph over tiny boxes that contain them.

What makes it rigorous
----------------------
``P`` at the nodes is evaluated by the inverse transform, axis by axis, in floats
(:func:`nodal_values`), and :func:`nodal_error` bounds its error a priori. With the exact
basis matrices ``B_k`` (``|B_k| <= 1`` entrywise, the values of ``1, cos, sin`` at the
exact nodes), their float values ``B^_k = B_k + D_k``, ``|D_k| <= eta``
(:data:`BASIS_ERR`), and each float contraction a dot product of length ``L = 2 m + 1``
(within ``gamma_L |B^| |y|`` of the exact one, in any order, with or without fused
multiply-adds), induction over the ``d`` axes gives
``|fl(P) - P| <= ((1 + gamma_L)^d (1 + eta)^d - 1) sum |a|``, below
``1.02 d (gamma_L + eta) sum |a|`` while ``d (gamma_L + eta) < 0.01``.

Examples
--------
>>> import numpy as np
>>> t = grid_nodes(1)
>>> vals = (2 + np.cos(t) - 3 * np.sin(t))[:, None]  # one output, one axis of degree 1
>>> c = tensor_coefficients(vals, [1])
>>> np.round(c[:, 0], 12).tolist()  # 1, cos, sin
[2.0, 1.0, -3.0]
>>> bool(np.allclose(nodal_values(c, [1]), vals))
True
"""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.arith import gamma
from vimcert.bounds.sx.program import SXProgram

__all__ = [
    "BASIS_ERR",
    "OutputSlice",
    "basis_at_nodes",
    "grid_nodes",
    "grid_points",
    "grid_size",
    "group_degrees",
    "merge_groups",
    "nodal_error",
    "nodal_values",
    "replay_on_grid",
    "residual",
    "tensor_coefficients",
    "unravel",
]

Arr = NDArray[np.float64]
IntArr = NDArray[np.int64]

#: Absolute error bound of one float basis value ``cos(j t)``/``sin(j t)`` at a float node
#: against the exact value at the exact node: libm (16 ulp of 1) plus ``j`` times the
#: node's own error (a few ulp of 2 pi); generous.
BASIS_ERR = 1e-13

#: Points per chunk of the graph replays (bounds the memory of the work arrays).
_CHUNK = 8192


def grid_nodes(m: int) -> Arr:
    """The ``2 m + 1`` float nodes ``2 pi j / (2 m + 1)`` of one axis."""
    return 2.0 * np.pi * np.arange(2 * m + 1) / (2 * m + 1)


def basis_at_nodes(m: int) -> Arr:
    """``(nodes, basis)``: ``1, cos t, sin t, .., cos m t, sin m t`` at the float nodes.

    Computed as :meth:`~vimcert.bounds.trig.poly.TrigPoly.values` computes a basis value
    (``cos(j * t)`` of the float product), so within :data:`BASIS_ERR` of the exact value.
    """
    t = grid_nodes(m)
    cols = [np.ones_like(t)]
    for j in range(1, m + 1):
        cols += [np.cos(j * t), np.sin(j * t)]
    return np.stack(cols, axis=1)


def _transform(m: int) -> Arr:
    """Matrix mapping values at the ``2m + 1`` nodes to the coefficients (real DFT)."""
    w = np.full(2 * m + 1, 2.0 / (2 * m + 1))
    w[0] = 1.0 / (2 * m + 1)
    return w[:, None] * basis_at_nodes(m).T


def grid_points(n: int, dims: IntArr, degree: IntArr) -> Arr:
    """``(prod (2 m + 1), n)`` float nodes of the tensor grid, row-major, zero off ``dims``."""
    nodes = [grid_nodes(int(m)) for m in degree]
    total = int(np.prod([2 * int(m) + 1 for m in degree])) if degree.size else 1
    grid = np.zeros((total, n))
    if degree.size:
        grid[:, dims] = np.array(list(itertools.product(*nodes)), dtype=np.float64)
    return grid


def _contract(mats: list[Arr], tensor: Arr) -> Arr:
    """Apply ``mats[k]`` along axis ``k`` of ``tensor`` (the last axis runs over outputs)."""
    for axis, mat in enumerate(mats):
        tensor = np.moveaxis(np.tensordot(mat, tensor, axes=([1], [axis])), 0, axis)
    return tensor


def tensor_coefficients(values: Arr, degree: IntArr | list[int]) -> Arr:
    """``(S, E)`` coefficients (row-major basis multi-indices) of values on the grid.

    ``values`` is ``(prod (2 m + 1), E)`` in the row order of :func:`grid_points`.
    """
    shape = tuple(2 * int(m) + 1 for m in degree)
    tensor = values.reshape(*shape, values.shape[1])
    out = _contract([_transform(int(m)) for m in degree], tensor)
    return out.reshape(values.shape[0], values.shape[1])


def nodal_values(coef: Arr, degree: IntArr | list[int]) -> Arr:
    """Float values ``(prod (2 m + 1), E)`` at the grid nodes of the full coefficient tensor.

    :func:`nodal_error` bounds their distance to the exact values at the exact nodes.
    """
    shape = tuple(2 * int(m) + 1 for m in degree)
    tensor = coef.reshape(*shape, coef.shape[1])
    out = _contract([basis_at_nodes(int(m)) for m in degree], tensor)
    return out.reshape(coef.shape[0], coef.shape[1])


def nodal_error(coef: Arr, degree: IntArr | list[int]) -> Arr:
    """``(E,)`` bound of ``|nodal_values - P(exact nodes)|`` (module docstring)."""
    d = len(degree)
    if d == 0:
        return np.zeros(coef.shape[1])
    length = 2 * int(max(degree)) + 1
    rate = d * (gamma(length, 1.01) + BASIS_ERR)
    assert rate < 0.01  # the linearised bound's premise (d below 10^10)
    return iv.rup(np.sum(np.abs(coef), axis=0) * (1.02 * rate) * 1.01)


#: The instructions that read a second operand ``b`` (the others read ``a`` only; an input
#: instruction's ``a`` is the input's index, not a work slot).
_TWO_OPERANDS = {
    ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_FMIN, ca.OP_FMAX, ca.OP_POW, ca.OP_CONSTPOW
}  # fmt: skip


class OutputSlice(SXProgram):
    """The instructions of ``prog`` that its outputs ``outputs`` depend on, unchanged.

    A backward liveness pass over the work slots keeps exactly the instructions in the
    outputs' dependency cone, in their order, so the selected outputs' float and interval
    values are those of the full program, bit for bit; output ``outputs[i]`` becomes ``i``.

    Parameters
    ----------
    prog
        The full program.
    outputs
        Indices of the outputs to keep.
    """

    def __init__(self, prog: SXProgram, outputs: IntArr) -> None:
        # Not SXProgram.__init__: the instructions come from ``prog``, not from a Function.
        self.n_in, self.n_work, self.n_out = prog.n_in, prog.n_work, len(outputs)
        new = {int(o): i for i, o in enumerate(outputs)}
        live: set[int] = set()
        kept: list[tuple[int, int, int, int, float]] = []
        for op, o, a, b, c in reversed(prog.code):
            if op == ca.OP_OUTPUT:
                if o in new:
                    kept.append((op, new[o], a, b, c))
                    live.add(a)
                continue
            if o not in live:
                continue
            live.discard(o)  # an earlier write to this slot is another value
            kept.append((op, o, a, b, c))
            if op not in (ca.OP_INPUT, ca.OP_CONST):
                live.add(a)
                if op in _TWO_OPERANDS:
                    live.add(b)
        self._code = kept[::-1]


def replay_on_grid(prog: SXProgram, grid: Arr) -> tuple[Arr, Arr, Arr]:
    """``(values, lo, hi)``, each ``(P, E)``: the program's float values at the float nodes
    and its interval enclosures at the exact nodes (in chunks)."""
    vals, los, his = [], [], []
    for s in range(0, grid.shape[0], _CHUNK):
        pts = grid[s : s + _CHUNK]
        vals.append(prog.floats(pts))
        # Tiny boxes around the float nodes that contain the exact ones (a few ulps off).
        glo, ghi = pts.copy(), pts.copy()
        for _ in range(4):
            glo, ghi = iv.rdown(glo), iv.rup(ghi)
        glo = np.where(pts == 0.0, 0.0, glo)
        ghi = np.where(pts == 0.0, 0.0, ghi)
        flo, fhi = prog.interval(glo, ghi)
        los.append(flo)
        his.append(fhi)
    return np.vstack(vals), np.vstack(los), np.vstack(his)


def residual(coef: Arr, degree: IntArr | list[int], flo: Arr, fhi: Arr) -> Arr:
    """``(E,)`` rigorous ``sup_q |f(q) - P(q)|`` of one group.

    Parameters
    ----------
    coef
        The full coefficient tensor ``(S, E)`` as kept (dropped entries exact zeros).
    degree
        The group's degrees.
    flo, fhi
        Enclosures ``(S, E)`` of ``f`` at the exact grid nodes.
    """
    p_float = nodal_values(coef, degree)
    delta = nodal_error(coef, degree)
    with np.errstate(invalid="ignore"):
        gap = np.maximum(iv.rup(fhi - p_float), iv.rup(p_float - flo)) + delta
    lebesgue = float(np.prod([2 * int(m) + 1 for m in degree])) if len(degree) else 1.0
    return iv.rup(np.max(gap, axis=0) * lebesgue * (1.0 + 1e-12))


def group_degrees(deg: IntArr) -> list[tuple[IntArr, IntArr]]:
    """``(degrees, outputs)`` per distinct row of ``deg`` (``(E, n)``), in order of rows."""
    rows, inverse = np.unique(deg, axis=0, return_inverse=True)
    inverse = np.asarray(inverse).reshape(-1)
    return [(rows[g].astype(np.int64), np.nonzero(inverse == g)[0]) for g in range(rows.shape[0])]


def grid_size(degrees: IntArr) -> int:
    """Points of the tensor grid of these degrees: ``prod (2 m + 1)``."""
    return int(np.prod(2 * np.asarray(degrees, dtype=np.int64) + 1))


def merge_groups(
    blocks: list[tuple[IntArr, IntArr, Arr]], degree: IntArr, n_out: int
) -> tuple[IntArr, Arr]:
    """One monomial table (row-major order) and ``(S, E)`` coefficients from the groups'.

    Each block is ``(index, outputs, coef)``; the groups' outputs are disjoint.
    """
    radix = 2 * degree + 1
    strides = np.ones(degree.size, dtype=np.int64)
    for a in range(degree.size - 2, -1, -1):
        strides[a] = strides[a + 1] * radix[a + 1]
    codes = [b[0] @ strides for b in blocks]
    allc = np.concatenate([*codes, np.zeros(1, dtype=np.int64)])  # the constant: S >= 1
    uniq, inv = np.unique(allc, return_inverse=True)
    coef = np.zeros((uniq.size, n_out))
    at = 0
    for (_, outputs, c), code in zip(blocks, codes, strict=True):
        coef[np.ix_(inv[at : at + code.size], outputs)] = c
        at += code.size
    used = np.any(coef != 0.0, axis=1)
    if not np.any(used):
        used[0] = True  # the zero polynomial keeps one (constant) monomial
    uniq = uniq[used]
    return unravel(uniq, radix), coef[used]


def unravel(codes: IntArr, radix: IntArr) -> IntArr:
    """``(len(codes), len(radix))`` row-major multi-indices of flat positions."""
    if radix.size == 0:
        return np.zeros((codes.size, 0), dtype=np.int64)
    return np.array(np.unravel_index(codes, tuple(int(r) for r in radix)), dtype=np.int64).T
