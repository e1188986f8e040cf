"""An exact vertex certificate for planar two-link arms (the oracle of the generic path).

For a planar 2R arm ``H(q) = A + B cos q2`` and hence ``Hdot = -B sin(q2) qdot2``. Every
condition matrix is affine in ``(c, s) = (cos q2, sin(q2) qdot2)``, and over the region
``(c, s)`` ranges exactly over the convex set
``S = {(c, s): c in cos([a, b]), |s| <= v2 sqrt(1 - c^2)}`` (``[a, b]`` the q2 range, ``v2``
the speed bound of joint 2; ``qdot2`` spans ``[-v2, v2]`` so both signs of ``s`` occur). A
matrix affine in ``(c, s)`` is ``>= t I`` on ``S`` iff it is so at the extreme points of
any polytope containing ``S``; :func:`cover_vertices` covers ``S`` by ``slabs`` rectangles
in ``c``, whose union tends to ``S`` as ``slabs`` grows. Conditions depending on ``s``
alone (Eq. 34) or on ``c`` alone (P) are checked at exact extreme points.

The structure is proven, not fitted (:func:`planar2_structure`): the SX program of ``H`` is
replayed with every ``cos(q2)`` node replaced by a fresh symbol ``c``; the result must not
depend on ``q`` any more and its Jacobian in ``c`` must not depend on ``c`` (structural
CasADi dependencies, exact), so ``H = A + B cos q2`` holds identically in real arithmetic with
``A = H|_{c=0}`` and ``B = dH/dc`` (then ``Hdot = -B sin(q2) qdot2`` exactly). A robot whose
H is not literally affine in ``cos q2`` (another trigonometric form, a ``q1`` dependence)
raises :class:`vimcert.errors.InputError`, and callers use the generic enclosure instead.
``A`` and ``B`` are constant expressions, enclosed with outward rounding
(:class:`vimcert.bounds.sx.symmetric.SymStackEnclosure`); their interval radii ``rA, rB`` bound
the perturbation ``|dH| <= rA + rB``, ``|dHdot| <= rB v2`` entrywise.

The verdict at each vertex is decided in exact rational arithmetic
(:func:`vimcert.conditions.linalg.exact_pd`) on the float vertex matrices. Charged against the
margin through Weyl's inequality (``||E||_2 <= ||E||_F <= 2n max|E_ij|``): the enclosure radii
above (entries of P, Q, Eq. 34 are combinations of H, Hdot with weights at most ``1 + eps``),
and the rounding of the float vertex matrices, at most 6 rounded operations per entry, hence
``|E_ij| <= 16 u`` times the sum of the absolute values of the terms (``u = 2^-53``).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import casadi as ca
import numpy as np

from vimcert.conditions.base import Certificate, Gains, MissingValue, StateBatch
from vimcert.conditions.linalg import exact_pd, lambda_min
from vimcert.errors import InputError

__all__ = ["Planar2Structure", "cos_range", "cover_vertices", "planar2_structure", "vertex_certify"]


class Planar2Structure:
    """``H(q) = A + B cos q2`` (proven), with the enclosure radii of ``A`` and ``B``."""

    def __init__(self, A: np.ndarray, B: np.ndarray, radius_A: float, radius_B: float) -> None:
        self.A = A
        self.B = B
        self.radius_A = radius_A
        self.radius_B = radius_B

    def batch(self, c: np.ndarray, s: np.ndarray) -> StateBatch:
        """States given by ``(cos q2, sin(q2) qdot2)`` (q, qd are representative)."""
        c = np.asarray(c, dtype=float)
        s = np.asarray(s, dtype=float)
        H = self.A + c[:, None, None] * self.B
        Hdot = -s[:, None, None] * self.B
        q2 = np.arccos(np.clip(c, -1.0, 1.0))
        sin = np.sin(q2)
        qd2 = np.divide(s, sin, out=np.zeros_like(s), where=np.abs(sin) > 1e-12)
        q = np.stack([np.zeros_like(c), q2], axis=1)
        qd = np.stack([np.zeros_like(c), qd2], axis=1)
        return StateBatch(q=q, qd=qd, H=H, Hdot=Hdot)


def _replace_cos(expr: ca.SX, q: ca.SX, index: int, c: ca.SX) -> ca.SX:
    """Replay the SX program of ``expr(q)`` with each ``cos(q[index])`` replaced by ``c``."""
    f = ca.Function("h", [q], [ca.vec(expr)])
    work: dict[int, ca.SX] = {}
    out = [ca.SX(0)] * int(f.nnz_out(0))
    target = q[index]
    for k in range(f.n_instructions()):
        op, args, res = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            work[res[0]] = q[args[1]]
        elif op == ca.OP_OUTPUT:
            out[res[1]] = work[args[0]]
        elif op == ca.OP_CONST:
            work[res[0]] = ca.SX(f.instruction_constant(k))
        elif op == ca.OP_COS and ca.is_equal(work[args[0]], target):
            work[res[0]] = c
        elif len(args) == 1:
            work[res[0]] = ca.SX.unary(op, work[args[0]])
        elif len(args) == 2:
            work[res[0]] = ca.SX.binary(op, work[args[0]], work[args[1]])
        else:  # an operation this replay does not know: no structural proof
            raise InputError(f"H uses an unsupported SX operation ({op}); no vertex certificate")
    flat = ca.vertcat(*out)
    return ca.reshape(flat, expr.size1(), expr.size2())


def planar2_structure(dyn: Any) -> Planar2Structure:
    """Prove ``H = A + B cos q2`` (module docstring); raise InputError when it does not hold."""
    if dyn.n != 2 or ca.depends_on(ca.vec(dyn.H_expr), dyn.q[0]):
        raise InputError(
            "the vertex certificate needs a planar two-link arm (H depending on q2 only)"
        )
    c = ca.SX.sym("c")
    replaced = _replace_cos(dyn.H_expr, dyn.q, 1, c)
    slope = ca.reshape(ca.jacobian(ca.vec(replaced), c), 2, 2)
    if ca.depends_on(ca.vec(replaced), dyn.q) or ca.depends_on(ca.vec(slope), c):
        raise InputError("H is not affine in cos q2 (structurally); no vertex certificate")
    offset = ca.substitute(replaced, c, ca.SX(0))
    from vimcert.bounds.sx.symmetric import SymStackEnclosure

    enc = SymStackEnclosure([offset, slope], dyn.q)
    lo, hi = enc.enclose_points(np.zeros((1, 2)))
    mid = 0.5 * (lo[0] + hi[0])  # (2, 2, 2): A, B
    rad = np.max(hi[0] - lo[0], axis=(-2, -1))  # the midpoint is within one width of each
    if not np.all(np.isfinite(mid)):
        raise InputError("H's constant parts are not finite; no vertex certificate")
    return Planar2Structure(mid[0], mid[1], float(rad[0]), float(rad[1]))


def cos_range(a: float, b: float) -> tuple[float, float]:
    """Exact range of ``cos`` over ``[a, b]`` (endpoints and interior multiples of pi)."""
    values = [math.cos(a), math.cos(b)]
    k = math.ceil(a / math.pi)
    while k * math.pi <= b:
        values.append(1.0 if k % 2 == 0 else -1.0)
        k += 1
    return min(values), max(values)


def cover_vertices(
    c_lo: float, c_hi: float, v2: float, slabs: int
) -> tuple[np.ndarray, np.ndarray]:
    """Corners of ``slabs`` rectangles covering ``S`` (module docstring), as ``(c, s)``."""
    edges = np.linspace(c_lo, c_hi, slabs + 1)
    cs, ss = [], []
    for lo, hi in itertools.pairwise(edges):
        height = 1.0 if lo <= 0.0 <= hi else math.sqrt(max(0.0, 1.0 - min(lo * lo, hi * hi)))
        for c in (lo, hi):
            for sign in (-1.0, 1.0):
                cs.append(c)
                ss.append(sign * v2 * height)
    return np.array(cs), np.array(ss)


def _max_abs_sin(a: float, b: float) -> float:
    c_lo, c_hi = cos_range(a, b)
    return 1.0 if c_lo <= 0.0 <= c_hi else math.sqrt(1.0 - min(c_lo**2, c_hi**2))


def _vertex_slack(st: Planar2Structure, gains: Gains, v2: float) -> float:
    """Weyl bound of the enclosure radii and the float rounding (module docstring)."""
    n, eps = gains.n, float(gains.eps or 0.0)
    w = 1.0 + eps
    r_entry = max(st.radius_A + st.radius_B, st.radius_B * v2)
    size = float(np.abs(st.A).max() + np.abs(st.B).max() * (1.0 + v2))
    consts = float(np.abs(gains.k_lo).max() + np.abs(gains.k_hi).max() + np.abs(gains.D).max()) * (
        1.0 + abs(gains.mu) + eps
    )
    terms = (consts + w * w * size) * w
    entry = w * r_entry + 16.0 * 2.0**-53 * terms
    # 2n max|E_ij| bounds the 2-norm of a 2n x 2n error; the factor absorbs this sum's rounding
    return 2.0 * n * entry * (1.0 + 1e-12)


def vertex_certify(
    condition: Any, gains: Gains, dyn: Any, ws: Any, *, slabs: int = 128
) -> Certificate:
    """Check a condition over the region at the vertices of the planar-2 ``(c, s)`` set.

    Parameters
    ----------
    condition
        A condition object (``paper-eq34`` or ``iss``): its numpy ``margin`` is evaluated
        through its matrices at the vertices.
    gains
        The gains.
    dyn, ws
        Dynamics and workspace of a planar two-link arm.
    slabs
        Number of rectangles covering ``S`` (only the ``iss`` Q matrix needs them).

    Returns
    -------
    Certificate
        ``method="vertex"``; ``certified`` when every vertex passes exactly.
    """
    st = planar2_structure(dyn)
    a, b = float(ws.q_min[1]), float(ws.q_max[1])
    v2 = float(ws.v_max[1])
    c_lo, c_hi = cos_range(a, b)
    if condition.name == "paper-eq34":
        s_top = v2 * _max_abs_sin(a, b)
        c, s = np.array([0.0, 0.0]), np.array([-s_top, s_top])
    else:
        c, s = cover_vertices(c_lo, c_hi, v2, slabs)
    batch = st.batch(c, s)
    required = gains.margin if condition.name == "iss" else 0.0
    slack = _vertex_slack(st, gains, v2)
    matrices = condition.matrices(batch, gains) if hasattr(condition, "matrices") else None
    if matrices is None:
        from vimcert.conditions.blocks import paper_eq34_matrix

        if gains.alpha is None:
            raise MissingValue("vertex_certify", "gains.alpha")
        stacks = [paper_eq34_matrix(gains.k_lo, gains.D, batch.Hdot, gains.alpha)]
    else:
        stacks = list(matrices)
    shift = math.nextafter(required + slack, math.inf)  # rounded up: never a looser test
    holds = all(exact_pd(m, shift) for stack in stacks for m in stack)
    values = np.min([np.atleast_1d(lambda_min(stack)) for stack in stacks], axis=0)
    i = int(np.argmin(values))
    return Certificate(
        condition=condition.name,
        holds=holds,
        certified=holds,
        margin_lower=float(values.min()) - slack,
        required=required,
        worst_state={"q": batch.q[i].tolist(), "qd": batch.qd[i].tolist()},
        worst_margin=float(values[i]),
        method="vertex",
        detail={
            "vertices": len(c),
            "slabs": slabs,
            "structure": "proven",
            "radius_A": st.radius_A,
            "radius_B": st.radius_B,
            "slack": slack,
        },
    )
