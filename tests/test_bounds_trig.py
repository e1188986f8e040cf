"""Trigonometric-polynomial enclosures of H and dH/dq: structure proof, soundness, periodicity.

Oracles: Pinocchio's crba (H at sampled points), the CasADi graph (dH/dq at sampled
points) and a 60-digit mpmath replay of the SX graph (H at a point, against the certified
residual). Random robots are revolute trees; a prismatic joint must make the trig engine
refuse (auto falls back to the graph).
"""

from __future__ import annotations

import casadi as ca
import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.random_trees import crba, random_revolute_tree
from vimcert.bounds.sx.program import SXProgram
from vimcert.bounds.trig.degree import trig_degrees
from vimcert.bounds.trig.enclosure import HybridStackEnclosure, TrigStackEnclosure
from vimcert.bounds.workspace.engines import H_enclosure, dH_enclosure
from vimcert.dynamics import build_dynamics
from vimcert.errors import WorkspaceError
from vimcert.robot import load_robot


def test_degrees_of_simple_graphs() -> None:
    q = ca.SX.sym("q", 3)

    def deg(e: ca.SX) -> list[list[int]] | None:
        d = trig_degrees(ca.Function("f", [q], [e]))
        return None if d is None else d.tolist()

    assert deg(ca.sin(q[0]) * ca.cos(q[0]) * ca.cos(q[2]) + 1.0) == [[2, 0, 1]]
    assert deg(ca.sin(q[1]) / 3.0 - ca.cos(q[2]) ** 2) == [[0, 1, 2]]
    assert deg(q[0] * ca.sin(q[1])) is None  # raw coordinate
    assert deg(ca.sqrt(2.0 + ca.cos(q[0]))) is None  # not a polynomial operation
    assert deg(1.0 / (2.0 + ca.cos(q[0]))) is None
    assert deg(ca.sin(2 * q[0])) is None  # sin of a non-input


def test_prismatic_joint_refuses_trig_and_auto_falls_back() -> None:
    robot = random_revolute_tree(3, 3, prismatic=True)
    dyn = build_dynamics(robot)
    assert TrigStackEnclosure.fit_upper(dyn.H_expr, dyn.q) is None
    assert not isinstance(dH_enclosure(dyn), HybridStackEnclosure)
    with pytest.raises(WorkspaceError, match="trigonometric"):
        dH_enclosure(dyn, engine="trig")


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 4), width=st.floats(0.01, 7.0))
def test_enclosures_contain_pinocchio_and_graph_values(seed: int, n: int, width: float) -> None:
    robot = random_revolute_tree(seed, n)
    dyn = build_dynamics(robot)
    h_enc = H_enclosure(dyn, congruence=False)
    d_enc = dH_enclosure(dyn)
    assert isinstance(h_enc, HybridStackEnclosure) and isinstance(d_enc, HybridStackEnclosure)
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-4, 4, (6, n))
    lo, hi = centre - width / 2, centre + width / 2
    hl, hh, _ = h_enc.enclose(lo, hi)
    dl, dh, _ = d_enc.enclose(lo, hi)
    lin = d_enc.trig.linearise(lo, hi)
    for b in range(lo.shape[0]):
        pts = lo[b] + (hi[b] - lo[b]) * rng.uniform(size=(40, n))
        pts = np.vstack([pts, lo[b], hi[b]])
        dref = dyn.dH_batch(pts)  # (P, n, n, n) indexed [p, i, :, :]
        for p, x in enumerate(pts):
            h = crba(robot, x)
            slack = 1e-10 * max(1.0, np.abs(h).max())
            assert np.all(hl[b, 0] <= h + slack) and np.all(h <= hh[b, 0] + slack)
            assert np.all(dl[b] <= dref[p] + slack) and np.all(dref[p] <= dh[b] + slack)
            d = x - (lo[b] + 0.5 * (hi[b] - lo[b]))
            approx = lin.value[b] + np.einsum("jmab,j->mab", lin.jac[b], d)
            assert np.all(np.abs(dref[p] - approx) <= lin.rem[b] + slack)


def _mp_replay(prog: SXProgram, x: np.ndarray) -> list[mpmath.mpf]:
    """The SX graph in 60-digit arithmetic (constants and inputs taken as exact)."""
    w: list[object] = [mpmath.mpf(0)] * max(prog.n_work, 1)
    out: list[mpmath.mpf] = [mpmath.mpf(0)] * prog.n_out
    unary = {
        ca.OP_NEG: lambda a: -a,
        ca.OP_SQ: lambda a: a * a,
        ca.OP_TWICE: lambda a: 2 * a,
        ca.OP_SIN: mpmath.sin,
        ca.OP_COS: mpmath.cos,
        ca.OP_ASSIGN: lambda a: a,
        ca.OP_INV: lambda a: 1 / a,
    }
    binary = {
        ca.OP_ADD: lambda a, b: a + b,
        ca.OP_SUB: lambda a, b: a - b,
        ca.OP_MUL: lambda a, b: a * b,
        ca.OP_DIV: lambda a, b: a / b,
    }
    with mpmath.workdps(60):
        for op, o, a, b, c in prog.code:
            if op == ca.OP_INPUT:
                w[o] = mpmath.mpf(float(x[b]))
            elif op == ca.OP_OUTPUT:
                out[o] = w[a]  # type: ignore[assignment]
            elif op == ca.OP_CONST:
                w[o] = mpmath.mpf(c)
            elif op in binary:
                w[o] = binary[op](w[a], w[b])
            else:
                w[o] = unary[op](w[a])
    return out


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 5))
def test_point_enclosure_contains_high_precision_value(seed: int, n: int) -> None:
    robot = random_revolute_tree(seed, n)
    dyn = build_dynamics(robot)
    iu = np.triu_indices(n)
    upper = ca.densify(
        ca.vertcat(
            *[0.5 * (dyn.H_expr[int(i), int(j)] + dyn.H_expr[int(j), int(i)]) for i, j in zip(*iu)]
        )
    )
    prog = SXProgram(ca.Function("h", [dyn.q], [upper]))
    enc = TrigStackEnclosure.of_matrix(dyn.H_expr, dyn.q)
    assert enc is not None
    x = np.random.default_rng(seed).uniform(-7, 7, (3, n))
    lo, hi = enc.poly.enclose(x, x)
    for p in range(3):
        exact = _mp_replay(prog, x[p])
        for e, v in enumerate(exact):
            assert mpmath.mpf(float(lo[p, e])) <= v <= mpmath.mpf(float(hi[p, e]))


def test_derivatives_match_graph_and_ur5_drops_first_joint() -> None:
    dyn = build_dynamics(load_robot("ur5"))
    enc = TrigStackEnclosure.of_derivatives(dyn.H_expr, dyn.q)
    assert enc is not None
    # H does not depend on q_1 (structure) nor on q_6 (the built-in wrist is a cylinder
    # about its axis: those coefficients vanish and the certified residual covers them).
    assert enc.relevant.tolist() == [False, True, True, True, True, False]
    x = np.random.default_rng(0).uniform(-3, 3, (20, 6))
    np.testing.assert_allclose(enc.points(x), dyn.dH_batch(x), atol=1e-12)
    assert float(np.max(enc.poly.eps)) < 1e-7


def test_reduce_box_keeps_one_full_period() -> None:
    dyn = build_dynamics(load_robot("ur5"))
    enc = TrigStackEnclosure.of_derivatives(dyn.H_expr, dyn.q)
    assert enc is not None
    lo, hi = enc.reduce_box(np.full(6, -2 * np.pi), np.full(6, 2 * np.pi))
    width = hi - lo
    assert width[0] == 4 * np.pi  # q_1 does not enter: left alone
    assert np.all((width[1:] >= 2 * np.pi) & (width[1:] < 2 * np.pi + 1e-9))
