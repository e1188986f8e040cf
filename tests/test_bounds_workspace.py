"""Workspace bounds: planar2 closed forms, random planar chains, shrinking boxes, dH/dq1 = 0."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.bounds.sx.symmetric import SymStackEnclosure
from vimcert.bounds.workspace.c_h_zeta import (
    c_h_bound_first,
    c_h_bound_second,
    c_h_value,
    zeta_bound_first,
    zeta_bound_second,
)
from vimcert.bounds.workspace.driver import workspace_bounds
from vimcert.bounds.workspace.quantity import bound_c_H, bound_zeta
from vimcert.dynamics import build_dynamics
from vimcert.robot import Workspace, load_robot

TIPS = 0.25 * (1 + np.sqrt(2))


def _planar_chain(masses: list[float], lengths: list[float], rods: bool = False) -> SimpleNamespace:
    """H(q) of a planar chain from its link-tip (or rod) kinematics, written independently.

    ``H = sum_k m_k J_k^T J_k`` for point masses (rods: the centre of mass at mid-length
    plus the rod's own inertia m l^2 / 12 about it).
    """
    n = len(masses)
    q = ca.SX.sym("q", n)
    h = ca.SX.zeros(n, n)
    angle = ca.SX(0)
    base = [ca.SX(0), ca.SX(0)]
    for k in range(n):
        angle = angle + q[k]
        frac = 0.5 if rods else 1.0
        point = [
            base[0] + frac * lengths[k] * ca.cos(angle),
            base[1] + frac * lengths[k] * ca.sin(angle),
        ]
        jac = ca.jacobian(ca.vertcat(*point), q)
        h = h + masses[k] * (jac.T @ jac)
        if rods:
            rot = ca.horzcat(*[ca.SX(1.0 if j <= k else 0.0) for j in range(n)])
            h = h + masses[k] * lengths[k] ** 2 / 12.0 * (rot.T @ rot)
        base = [base[0] + lengths[k] * ca.cos(angle), base[1] + lengths[k] * ca.sin(angle)]
    d_h = [ca.jacobian(ca.vec(h), q[i]).reshape((n, n)) for i in range(n)]
    robot = SimpleNamespace(name="chain")
    return SimpleNamespace(q=q, H_expr=h, dH_expr=d_h, n=n, robot=robot)


def _planar2_closed_form(rods: bool) -> SimpleNamespace:
    """The textbook two-link H(q2) for 1 kg, 0.5 m links (tip masses or uniform rods)."""
    m, length = 1.0, 0.5
    lc, inertia = (length / 2, m * length**2 / 12) if rods else (length, 0.0)
    q = ca.SX.sym("q", 2)
    c2 = ca.cos(q[1])
    h11 = 2 * inertia + m * lc**2 + m * (length**2 + lc**2 + 2 * length * lc * c2)
    h12 = inertia + m * (lc**2 + length * lc * c2)
    h22 = inertia + m * lc**2
    h = ca.vertcat(ca.horzcat(h11, h12), ca.horzcat(h12, h22))
    d_h = [ca.jacobian(ca.vec(h), q[i]).reshape((2, 2)) for i in range(2)]
    return SimpleNamespace(q=q, H_expr=h, dH_expr=d_h, n=2, robot=SimpleNamespace(name="p2"))


def _box(n: int, lo: float, hi: float) -> SimpleNamespace:
    return SimpleNamespace(q_min=np.full(n, lo), q_max=np.full(n, hi))


@pytest.mark.parametrize("rods, expected", [(False, TIPS), (True, TIPS / 2)])
def test_planar2_closed_forms_sandwiched(rods, expected):
    dyn = _planar2_closed_form(rods)
    ws = _box(2, -np.pi, np.pi)
    for fn in (bound_c_H, bound_zeta):
        s = fn(dyn, ws, tol=0.01, budget_s=20)
        assert s.certified and s.converged
        assert s.lower <= expected + 1e-12 <= s.upper + 2e-12
        assert (s.upper - s.lower) / s.upper <= 0.01
        assert abs(s.lower - expected) / expected <= 0.01


def test_planar2_with_the_robot_models():
    for name, expected in (("planar2-tips", TIPS), ("planar2-rods", TIPS / 2)):
        robot = load_robot(name)
        wb = workspace_bounds(build_dynamics(robot), Workspace.from_robot(robot), budget_s=30)
        assert wb.all_certified
        for s in (wb.c_H, wb.zeta):
            assert s.lower <= expected + 1e-12 <= s.upper + 2e-12
        h = build_dynamics(robot).H_batch(np.array([[0.0, 0.0]]))[0]
        lam = np.linalg.eigvalsh(h)
        # lambda_min is smallest at the stretched-out pose q2 = 0, lambda_max largest there.
        assert wb.H_eig_min.lower <= lam[0] <= wb.H_eig_min.upper + 1e-12
        assert wb.H_eig_max.lower - 1e-12 <= lam[1] <= wb.H_eig_max.upper


def test_dh_dq1_is_certified_identically_zero_and_dh_dq2_is_not():
    dyn = build_dynamics(load_robot("planar2"))
    lo, hi = np.array([[-np.pi, -np.pi]]), np.array([[np.pi, np.pi]])
    for i, zero in ((0, True), (1, False)):
        enc = SymStackEnclosure([dyn.dH_expr[i]], dyn.q)
        mlo, mhi, _ = enc.enclose(lo, hi)
        if zero:
            assert np.all(mlo == 0.0) and np.all(mhi == 0.0)
        else:
            assert np.max(np.maximum(-mlo, mhi)) > 0.1


@st.composite
def _chains(draw):
    n = draw(st.integers(2, 3))
    masses = draw(st.lists(st.floats(0.1, 3.0), min_size=n, max_size=n))
    lengths = draw(st.lists(st.floats(0.1, 1.0), min_size=n, max_size=n))
    rods = draw(st.booleans())
    centre = draw(st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n))
    half = draw(st.lists(st.floats(0.01, 1.5), min_size=n, max_size=n))
    return masses, lengths, rods, np.array(centre), np.array(half)


@settings(max_examples=3, deadline=None)
@given(_chains(), st.integers(0, 2**31 - 1))
def test_certified_upper_bounds_every_sampled_value(chain, seed):
    _check_upper_bounds_every_sampled_value(chain, seed)


@pytest.mark.slow  # the volume: ten times the default suite's chains
@settings(max_examples=30, deadline=None)
@given(_chains(), st.integers(0, 2**31 - 1))
def test_certified_upper_bounds_every_sampled_value_many_chains(chain, seed):
    _check_upper_bounds_every_sampled_value(chain, seed)


def _check_upper_bounds_every_sampled_value(chain, seed):
    """The certified c_H and zeta of a random planar chain bound 400 sampled values."""
    masses, lengths, rods, centre, half = chain
    dyn = _planar_chain(masses, lengths, rods)
    ws = SimpleNamespace(q_min=centre - half, q_max=centre + half)
    enc = SymStackEnclosure(dyn.dH_expr, dyn.q)
    rng = np.random.default_rng(seed)
    pts = ws.q_min + (ws.q_max - ws.q_min) * rng.uniform(size=(400, dyn.n))
    mats = enc.points(pts)
    c_h = np.sum(np.max(np.abs(np.linalg.eigvalsh(mats)), axis=-1), axis=-1)
    u = rng.normal(size=(400, dyn.n))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    hdot = np.einsum("pi,pijk->pjk", u, mats)
    zeta = np.max(np.abs(np.linalg.eigvalsh(hdot)), axis=-1)
    s_c = bound_c_H(dyn, ws, tol=0.05, budget_s=1, enclosure=enc)
    s_z = bound_zeta(dyn, ws, tol=0.05, budget_s=1, enclosure=enc)
    assert s_c.certified and s_z.certified
    assert s_c.upper >= np.max(c_h) and s_c.upper >= s_c.lower
    assert s_z.upper >= np.max(zeta) and s_z.upper >= s_z.lower


def _assert_shrinking_boxes_converge(bound, enc, x, point):
    """On boxes shrinking onto ``x`` the bound stays above ``point`` and falls to it."""
    excess = []
    for h in (0.1, 0.01, 0.001, 0.0001):
        ub, _ = bound(enc, (x - h)[None], (x + h)[None])
        assert ub[0] >= point
        excess.append(ub[0] - point)
    assert excess[-1] < 1e-3 * point
    assert all(b < a for a, b in itertools.pairwise(excess))


@pytest.mark.parametrize("bound", [c_h_bound_first, c_h_bound_second])
def test_enclosure_of_a_shrinking_box_converges_to_the_point_value(bound):
    dyn = _planar_chain([1.0, 0.7, 0.4], [0.5, 0.4, 0.3])
    enc = SymStackEnclosure(dyn.dH_expr, dyn.q)
    x = np.array([0.3, -1.1, 0.8])
    point = float(c_h_value(enc, x[None])[0])
    _assert_shrinking_boxes_converge(bound, enc, x, point)


def test_second_order_bound_is_second_order():
    dyn = _planar_chain([1.0, 0.7, 0.4], [0.5, 0.4, 0.3])
    enc = SymStackEnclosure(dyn.dH_expr, dyn.q)
    x = np.array([0.3, -1.1, 0.8])
    # A stationary point is where first-order bounds are loosest: find one by ascent.
    from vimcert.bounds.search import local_ascent

    best = local_ascent(lambda z: c_h_value(enc, z), x, x - 1, x + 1, max_iter=200)
    point = best.value
    e1 = c_h_bound_second(enc, (best.x - 0.01)[None], (best.x + 0.01)[None])[0][0] - point
    e2 = c_h_bound_second(enc, (best.x - 0.001)[None], (best.x + 0.001)[None])[0][0] - point
    f2 = c_h_bound_first(enc, (best.x - 0.001)[None], (best.x + 0.001)[None])[0][0] - point
    assert e2 < e1 / 30  # quadratic: a tenth of the width gives about a hundredth
    assert e2 < f2


def test_small_ur5_box_is_sandwiched():
    robot = load_robot("ur5")
    dyn = build_dynamics(robot)
    x = np.array([0.0, -0.6, -0.2, -2.1, 0.8, 1.6])
    ws = Workspace.from_robot(robot, q_min=list(x - 0.05), q_max=list(x + 0.05), vmax=1.0)
    s = bound_c_H(dyn, ws, tol=0.01, budget_s=10)
    rng = np.random.default_rng(0)
    pts = ws.q_min + (ws.q_max - ws.q_min) * rng.uniform(size=(200, 6))
    vals = np.sum(np.linalg.norm(dyn.dH_batch(pts), ord=2, axis=(-2, -1)), axis=-1)
    assert s.certified and s.upper >= np.max(vals) and s.lower <= s.upper
    assert s.converged


@pytest.mark.parametrize("bound", [zeta_bound_first, zeta_bound_second])
def test_zeta_enclosure_of_a_shrinking_box_converges(bound):
    dyn = _planar_chain([1.0, 0.7, 0.4], [0.5, 0.4, 0.3])
    enc = SymStackEnclosure(dyn.dH_expr, dyn.q)
    x = np.array([0.3, -1.1, 0.8])
    mats = enc.points(x[None])[0]
    point = float(np.linalg.norm(np.concatenate(list(mats), axis=1), 2))  # ||[A_1 A_2 A_3]||
    _assert_shrinking_boxes_converge(bound, enc, x, point)
