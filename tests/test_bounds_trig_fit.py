"""The grouped trigonometric fit of H and its certified residual, against Pinocchio.

Oracles: Pinocchio's RNEA (H at sampled points; ``tests.random_trees.crba`` on revolute
trees, ``tests.random_urdf.mass_matrix_and_derivatives`` with analytic dH/dq on URDF
trees), a dense fit on the union grid of all variables (the coefficients), the full SX
program (the output slices, bit for bit) and 60-digit mpmath (the nodal values). The fits
drop coefficients up to a large fraction of the largest, so the residual is real and the
false variant (the residual of the fit that dropped nothing) is beaten by the samples.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import mpmath
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tests.random_trees import crba, dH_pinocchio, random_revolute_tree
from tests.random_urdf import mass_matrix_and_derivatives, random_urdf
from vimcert.bounds.congruence.enclosure import CongruenceEnclosure
from vimcert.bounds.interval import arith as iv
from vimcert.bounds.sx.program import SXProgram
from vimcert.bounds.trig import kernel as trig_kernel
from vimcert.bounds.trig.degree import trig_degrees
from vimcert.bounds.trig.enclosure import HybridStackEnclosure
from vimcert.bounds.trig.grid import (
    OutputSlice,
    grid_nodes,
    grid_points,
    nodal_error,
    nodal_values,
    tensor_coefficients,
)
from vimcert.bounds.trig.poly import TrigPoly, _float_error, fit_trig_poly
from vimcert.bounds.trig.stacking import stack_polys
from vimcert.bounds.trig.trie import Trie
from vimcert.bounds.workspace.engines import AUTO_ENGINE, H_enclosure, dH_enclosure
from vimcert.dynamics import build_dynamics
from vimcert.errors import InputError, VimcertError
from vimcert.robot import JointSelection, RobotModel, load_robot, load_urdf
from vimcert.robot.erd import erd_urdf

#: A drop threshold that leaves a real residual (coefficients under 2 % of the largest).
COARSE = 0.02


def _upper_fn(dyn: object) -> ca.Function:
    H, q = dyn.H_expr, dyn.q  # type: ignore[attr-defined]
    k = int(H.size1())
    iu = np.triu_indices(k)
    entries = [0.5 * (H[int(i), int(j)] + H[int(j), int(i)]) for i, j in zip(*iu)]
    return ca.Function("h", [q], [ca.densify(ca.vertcat(*entries))])


def _with_eps(poly: TrigPoly, eps: np.ndarray) -> TrigPoly:
    return TrigPoly(poly.n, poly.dims, poly.degree, poly.index, poly.coef, eps)


def _excess(poly: TrigPoly, ref: np.ndarray, x: np.ndarray) -> float:
    """Largest ``|ref - P| - (eps + float error + noise)`` over the points (<= 0: contained)."""
    noise = 1e-11 * max(1.0, float(np.max(np.abs(ref))))
    slack = poly.eps + _float_error(poly) + noise
    return float(np.max(np.abs(ref - poly.values(x)) - slack[None, :]))


def _check_fit(fn: ca.Function, ref_at: object, n: int, seed: int, deriv: object = None) -> None:
    """True: the coarse fit's residual covers Pinocchio; false: the full fit's does not."""
    coarse = fit_trig_poly(fn, drop=COARSE)
    full = fit_trig_poly(fn)
    assert coarse is not None and full is not None
    dropped = float(np.max(np.abs(full.coef))) * COARSE
    rng = np.random.default_rng(seed)
    x = rng.uniform(-np.pi, np.pi, (300, n))
    iu = np.triu_indices(n)
    ref = np.array([ref_at(p)[iu] for p in x])  # type: ignore[operator]
    assert _excess(coarse, ref, x) <= 0.0
    assert _excess(full, ref, x) <= 0.0
    # false variant: the dropped coefficients' error with the residual of the full fit
    if float(np.max(coarse.eps)) > 1e3 * float(np.max(full.eps)) + dropped * 1e-3:
        assert _excess(_with_eps(coarse, full.eps), ref, x) > 0.0
    if deriv is None:
        return
    dref = np.array([deriv(p) for p in x])  # type: ignore[operator]  # (P, n, n, n)
    for k in range(n):
        d_coarse, d_full = coarse.derivative(k), full.derivative(k)
        refk = dref[:, k][:, iu[0], iu[1]]
        assert _excess(d_coarse, refk, x) <= 0.0
        if float(np.max(d_coarse.eps)) > 1e3 * float(np.max(d_full.eps)):
            assert _excess(_with_eps(d_coarse, d_full.eps), refk, x) > 0.0 or np.all(
                d_coarse.coef == d_full.coef
            )


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 6))
def test_fit_of_revolute_trees_covers_pinocchio(seed: int, n: int) -> None:
    robot = random_revolute_tree(seed, n)
    fn = _upper_fn(build_dynamics(robot))
    _check_fit(
        fn,
        lambda p: crba(robot, p),
        n,
        seed,
        deriv=(lambda p: dH_pinocchio(robot, p)) if n <= 4 else None,
    )


def _urdf_robot(tmp: Path, seed: int, n: int) -> tuple[RobotModel, pin.Model] | None:
    gen = random_urdf(seed, n, kinds=("revolute", "continuous"))
    path = tmp / f"r{seed}_{n}.urdf"
    path.write_text(gen.text)
    try:
        robot = load_urdf(path)
    except InputError:
        return None  # refused as non-physical: nothing to fit
    return robot, pin.buildModelFromXML(gen.text)


@settings(
    max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 5))
def test_fit_of_urdf_trees_and_its_derivatives_cover_pinocchio(
    tmp_path: Path, seed: int, n: int
) -> None:
    got = _urdf_robot(tmp_path, seed, n)
    assume(got is not None)
    assert got is not None
    robot, model = got
    names = robot.joint_names

    def both(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return mass_matrix_and_derivatives(model, names, p)

    _check_fit(
        _upper_fn(build_dynamics(robot)),
        lambda p: both(p)[0],
        robot.n,
        seed,
        deriv=lambda p: both(p)[1],
    )


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 6))
def test_grouped_coefficients_equal_the_union_grid_fit(seed: int, n: int) -> None:
    fn = _upper_fn(build_dynamics(random_revolute_tree(seed, n)))
    poly = fit_trig_poly(fn)
    assert poly is not None
    prog = SXProgram(fn)
    deg = trig_degrees(prog)
    assert deg is not None
    top = deg.max(axis=0)
    dims = np.nonzero(top > 0)[0]
    assert poly.dims.tolist() == dims.tolist() and poly.degree.tolist() == top[dims].tolist()
    dense = tensor_coefficients(prog.floats(grid_points(n, dims, top[dims])), top[dims])
    flat = np.ravel_multi_index(tuple(poly.index.T), tuple(2 * top[dims] + 1)) if dims.size else 0
    ref = np.zeros_like(dense)
    ref[flat] = poly.coef
    scale = float(np.max(np.abs(dense)))
    np.testing.assert_allclose(ref, dense, rtol=0, atol=1e-12 * scale)
    # stored exactly where they are: no monomial without a nonzero, zeros are exact zeros
    assert np.all(np.any(poly.coef != 0.0, axis=1)) or poly.size == 1
    assert poly.nnz < poly.coef.size or poly.coef.size <= 2


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 5), data=st.data())
def test_output_slice_replays_bit_for_bit(seed: int, n: int, data: st.DataObject) -> None:
    prog = SXProgram(_upper_fn(build_dynamics(random_revolute_tree(seed, n))))
    outputs = np.array(
        sorted(data.draw(st.sets(st.integers(0, prog.n_out - 1), min_size=1))), dtype=np.int64
    )
    sub = OutputSlice(prog, outputs)
    assert len(sub.code) < len(prog.code) or outputs.size == prog.n_out
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-3, 3, (5, n))
    hi = lo + rng.uniform(0, 1, (5, n))
    full_lo, full_hi = prog.interval(lo, hi)
    sub_lo, sub_hi = sub.interval(lo, hi)
    assert np.array_equal(sub_lo, full_lo[:, outputs]) and np.array_equal(
        sub_hi, full_hi[:, outputs]
    )
    assert np.array_equal(sub.floats(lo), prog.floats(lo)[:, outputs])


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    degree=st.lists(st.integers(0, 2), min_size=1, max_size=3),
)
def test_nodal_values_within_their_error_bound_of_the_exact_ones(
    seed: int, degree: list[int]
) -> None:
    rng = np.random.default_rng(seed)
    total = int(np.prod([2 * m + 1 for m in degree]))
    coef = rng.normal(size=(total, 2)) * np.exp(rng.uniform(-5, 5, (total, 1)))
    got = nodal_values(coef, degree)
    bound = nodal_error(coef, degree)
    shape = [2 * m + 1 for m in degree]
    with mpmath.workdps(40):
        for p, node in enumerate(np.ndindex(*shape)):
            # the exact node 2 pi j / (2 m + 1) and the exact basis there
            vals = []
            for axis, m in enumerate(degree):
                t = 2 * mpmath.pi * node[axis] / (2 * m + 1)
                basis = [mpmath.mpf(1)]
                for j in range(1, m + 1):
                    basis += [mpmath.cos(j * t), mpmath.sin(j * t)]
                vals.append(basis)
            for e in range(2):
                exact = mpmath.mpf(0)
                for s, alpha in enumerate(np.ndindex(*shape)):
                    term = mpmath.mpf(float(coef[s, e]))
                    for axis, b in enumerate(alpha):
                        term *= vals[axis][b]
                    exact += term
                assert abs(mpmath.mpf(float(got[p, e])) - exact) <= mpmath.mpf(float(bound[e]))
    assert np.allclose(grid_nodes(degree[0]), 2 * np.pi * np.arange(shape[0]) / shape[0])


def test_seven_dof_chain_fits_on_small_grids() -> None:
    robot = random_revolute_tree(7, 7)
    fn = _upper_fn(build_dynamics(robot))
    deg = trig_degrees(fn)
    assert deg is not None
    poly = fit_trig_poly(fn, max_monomials=200_000)
    assert poly is not None
    x = np.random.default_rng(1).uniform(-3, 3, (50, 7))
    iu = np.triu_indices(7)
    ref = np.array([crba(robot, p)[iu] for p in x])
    assert _excess(poly, ref, x) <= 0.0
    assert fit_trig_poly(fn, max_monomials=10) is None


@pytest.mark.parametrize("drop", [0.0, 1e-14, 0.5])
def test_residual_is_finite_and_covers_dropping(drop: float) -> None:
    q = ca.SX.sym("q", 2)
    f = ca.Function("f", [q], [ca.vertcat(2 + 0.01 * ca.cos(q[0]), ca.sin(q[1]) ** 2)])
    poly = fit_trig_poly(f, drop=drop)
    assert poly is not None and np.all(np.isfinite(poly.eps))
    x = np.random.default_rng(0).uniform(-4, 4, (200, 2))
    ref = np.stack([2 + 0.01 * np.cos(x[:, 0]), np.sin(x[:, 1]) ** 2], axis=1)
    assert _excess(poly, ref, x) <= 0.0
    if drop == 0.5:  # 0.01 cos q_0 and the 1/2 of sin^2 dropped: the residual holds them
        assert poly.eps[0] >= 0.01 and _excess(_with_eps(poly, 0 * poly.eps), ref, x) > 0.0


def _loop_monomials(
    poly: TrigPoly, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The monomial ranges axis by axis, every monomial on its own (no shared products)."""
    blo, bhi = poly._basis(lo, hi)
    mlo = np.ones((lo.shape[0], poly.size))
    mhi = np.ones((lo.shape[0], poly.size))
    for axis in range(poly.dims.size):
        col = poly.index[:, axis]
        if np.any(col):
            mlo, mhi = iv.mul(mlo, mhi, blo[axis][:, col], bhi[axis][:, col])
    return mlo, mhi


def _loop_values(poly: TrigPoly, x: np.ndarray) -> np.ndarray:
    mono = np.ones((x.shape[0], poly.size))
    for axis, k in enumerate(poly.dims):
        col = poly.index[:, axis]
        if np.any(col):
            cols = [np.ones(x.shape[0])]
            for j in range(1, int(poly.degree[axis]) + 1):
                cols += [np.cos(j * x[:, k]), np.sin(j * x[:, k])]
            mono = mono * np.stack(cols, axis=1)[:, col]
    return mono


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 6), width=st.floats(0.0, 7.0))
def test_shared_products_are_the_bits_of_the_axis_loop(seed: int, n: int, width: float) -> None:
    poly = fit_trig_poly(_upper_fn(build_dynamics(random_revolute_tree(seed, n))))
    assert poly is not None
    stack = stack_polys([poly] + [poly.derivative(k) for k in range(n)])
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-4, 4, (7, n))
    hi = lo + width
    for p in (poly, stack):
        ref, got = _loop_monomials(p, lo, hi), p.monomials(lo, hi)
        assert np.array_equal(ref[0], got[0]) and np.array_equal(ref[1], got[1])
        if trig_kernel.available():
            c = trig_kernel.kernel_for(p).monomials(lo, hi)
            assert np.array_equal(ref[0], c[0]) and np.array_equal(ref[1], c[1])
        mono = _loop_values(p, lo)
        assert np.allclose(
            p.values(lo), mono @ p.coef, rtol=0, atol=1e-13 * max(1.0, float(np.abs(p.coef).sum()))
        )
    assert stack.trie.n_nodes <= stack.size * max(stack.dims.size, 1)
    # the false variant: a trie that gives one monomial another one's product is caught
    t = poly.trie
    distinct = np.unique(t.mono_node)
    if distinct.size > 1 and width > 0.0:
        wrong = t.mono_node.copy()
        wrong[t.mono_node == distinct[0]] = distinct[1]
        broken = TrigPoly(poly.n, poly.dims, poly.degree, poly.index, poly.coef, poly.eps)
        object.__setattr__(broken, "_trie", Trie(t.parent, t.axis, t.basis, wrong, t.levels))
        ref, bad = _loop_monomials(poly, lo, hi), broken.monomials(lo, hi)
        assert not (np.array_equal(ref[0], bad[0]) and np.array_equal(ref[1], bad[1]))


def test_auto_engine_gives_seven_dof_arms_the_trig_polynomial() -> None:
    try:
        erd_urdf("panda")
    except VimcertError as exc:  # pragma: no cover - depends on the environment
        pytest.skip(f"example-robot-data not installed ({exc})")
    fingers = ("panda_finger_joint1=0", "panda_finger_joint2=0")
    dyn = build_dynamics(load_robot("erd:panda", select=JointSelection.parse(fingers, None)))
    d_enc, h_enc = dH_enclosure(dyn), H_enclosure(dyn, 1.0)
    assert isinstance(d_enc, HybridStackEnclosure) and d_enc.trig.cost <= AUTO_ENGINE.trig_cost
    # 2295 monomials: min eig H without the congruence bound (measured: see enclosures.py)
    assert isinstance(h_enc, HybridStackEnclosure)
    assert isinstance(H_enclosure(build_dynamics(load_robot("ur5")), 1.0), CongruenceEnclosure)
