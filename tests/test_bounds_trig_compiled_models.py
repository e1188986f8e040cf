"""Compiled and NumPy Taylor models of the dH/dq stack (quadratise, linearise) against Pinocchio.

With gcc, :meth:`TrigStackEnclosure.quadratise` and :meth:`TrigStackEnclosure.linearise`
enclose the centre and the held ranges in the compiled kernel; without it, in NumPy. Both
must give models whose remainders contain Pinocchio's ``dH/dq_i`` (five-point differences
of RNEA columns, ``tests/random_trees.dH_pinocchio``, matrices the trig fit never saw) at
sampled points and corners of hypothesis-generated boxes on generated robots, and agree
with each other within their radii. A deliberately shrunken remainder of the compiled
model is caught by the same containment check.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.random_trees import dH_pinocchio, random_revolute_tree
from vimcert.bounds.trig.enclosure import TrigStackEnclosure
from vimcert.bounds.workspace import model_order
from vimcert.bounds.workspace.c_h_zeta import (
    c_h_bound,
    zeta_bound,
    zeta_bound_quadratic,
    zeta_point,
)
from vimcert.bounds.workspace.engines import dH_enclosure
from vimcert.dynamics import build_dynamics
from vimcert.robot import RobotModel

pytestmark = pytest.mark.gcc

Arr = np.ndarray


def _pair(robot: RobotModel) -> tuple[TrigStackEnclosure, TrigStackEnclosure]:
    """The NumPy and the compiled enclosure of the robot's dH/dq stack (one fit)."""
    dyn = build_dynamics(robot)
    poly = TrigStackEnclosure.fit_upper(dyn.H_expr, dyn.q)
    pair = [
        TrigStackEnclosure.of_derivatives(dyn.H_expr, dyn.q, poly=poly, compiled=c)
        for c in (False, True)
    ]
    assert pair[0] is not None and pair[1] is not None
    assert (pair[0].kernel, pair[1].kernel) == ("numpy", "c")
    return pair[0], pair[1]


def _points(rng: np.random.Generator, lo: Arr, hi: Arr, k: int) -> Arr:
    """Random points and random corners of the box (where remainders peak)."""
    inner = lo + (hi - lo) * rng.random((k, lo.size))
    corners = np.where(rng.random((k, lo.size)) < 0.5, lo, hi)
    return np.vstack([inner, corners])


def _quad_excess(
    enc: TrigStackEnclosure,
    lo: Arr,
    hi: Arr,
    hold: float,
    truth: list[tuple[Arr, Arr]],
    shrink: float = 1.0,
) -> float:
    """``max(|A(x) - T_2(x - c)| - rem)`` over the sampled ``(x, A(x))`` (<= 0 when valid).

    Variables the model holds (``half`` 0) enter only through the enclosed coefficients.
    """
    qm = enc.quadratise(lo[None], hi[None], hold)
    c = np.clip(lo + 0.5 * (hi - lo), lo, hi)
    vars_ = [int(j) for j in np.nonzero(enc.relevant)[0]]
    worst = -np.inf
    for x, full in truth:
        d = np.where(qm.half[0] > 0, (x - c)[vars_], 0.0)
        model = (
            qm.value[0]
            + np.einsum("j,mjab->mab", d, qm.jac[0])
            + 0.5 * np.einsum("j,l,mjlab->mab", d, d, qm.hess[0])
        )
        err = np.abs(full[enc.live] - model) - shrink * qm.rem[0]
        worst = max(worst, float(np.max(err, initial=-1.0)))  # no live matrix: none
    return worst


def _lin_excess(enc: TrigStackEnclosure, lo: Arr, hi: Arr, truth: list[tuple[Arr, Arr]]) -> float:
    """``max(|A(x) - value - sum_j d_j jac_j| - rem)`` over the samples (<= 0 when valid)."""
    lin = enc.linearise(lo[None], hi[None])
    c = np.clip(lo + 0.5 * (hi - lo), lo, hi)
    worst = -np.inf
    for x, full in truth:
        model = lin.value[0] + np.einsum("j,mjab->mab", x - c, lin.jac[0])
        worst = max(worst, float(np.max(np.abs(full - model) - lin.rem[0])))
    return worst


def _case(seed: int, n: int, half: float) -> tuple[RobotModel, Arr, Arr, list[tuple[Arr, Arr]]]:
    robot = random_revolute_tree(seed, n)
    rng = np.random.default_rng(seed)
    c = rng.uniform(-np.pi, np.pi, n)
    lo, hi = c - half * rng.uniform(0.3, 1.0, n), c + half * rng.uniform(0.3, 1.0, n)
    truth = [(x, dH_pinocchio(robot, x)) for x in _points(rng, lo, hi, 8)]
    return robot, lo, hi, truth


@settings(max_examples=6, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(2, 4),
    half=st.one_of(st.floats(0.01, 0.1), st.floats(0.1, 1.2)),
    hold=st.sampled_from([float("inf"), 0.4, 0.05]),
)
def test_compiled_and_numpy_models_contain_pinocchio_and_agree(
    seed: int, n: int, half: float, hold: float
) -> None:
    robot, lo, hi, truth = _case(seed, n, half)
    ref, comp = _pair(robot)
    tol = 1e-9 * (1.0 + max(float(np.max(np.abs(m))) for _, m in truth))  # the stencil's error
    for enc in (ref, comp):
        assert _quad_excess(enc, lo, hi, hold, truth) <= tol
        assert _lin_excess(enc, lo, hi, truth) <= tol
    # the two kernels enclose the same centre values: within the sum of their radii
    qa, qb = (e.quadratise(lo[None], hi[None], hold) for e in (ref, comp))
    assert np.all(np.abs(qa.value - qb.value) <= qa.rem + qb.rem + 1e-15)
    assert np.array_equal(qa.half, qb.half)
    # and neither is much looser: the third-order term they share dominates the radii
    assert np.all(qb.rem <= 1.01 * qa.rem + 1e-11)
    la, lb = (e.linearise(lo[None], hi[None]) for e in (ref, comp))
    assert np.all(np.abs(la.value - lb.value) <= la.rem + lb.rem + 1e-15)
    assert np.all(lb.rem <= 1.01 * la.rem + 1e-11)


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 4), half=st.floats(0.02, 1.0))
def test_compiled_c_h_and_zeta_bounds_above_pinocchio(seed: int, n: int, half: float) -> None:
    """The second-order c_H and zeta bounds of the compiled enclosure >= attained values."""
    robot, lo, hi, truth = _case(seed, n, half)
    _, comp = _pair(robot)
    mats = np.array([m for _, m in truth])
    tol = 1e-9 * (1.0 + float(np.max(np.abs(mats))))
    zeta = zeta_bound(comp, lo[None], hi[None], "second")[0][0]
    c_h = c_h_bound(comp, lo[None], hi[None], "second")[0][0]
    assert zeta >= float(np.max(zeta_point(mats)[0])) - tol
    sums = np.sum(np.max(np.abs(np.linalg.eigvalsh(mats)), axis=-1), axis=-1)
    assert c_h >= float(np.max(sums)) - n * tol


def test_shrunken_compiled_remainder_is_caught() -> None:
    """The false variant: the compiled model's remainder at a tenth fails the same check."""
    robot, lo, hi, truth = _case(11, 3, 0.6)
    _, comp = _pair(robot)
    tol = 1e-9 * (1.0 + max(float(np.max(np.abs(m))) for _, m in truth))
    assert _quad_excess(comp, lo, hi, float("inf"), truth) <= tol
    assert _quad_excess(comp, lo, hi, float("inf"), truth, shrink=0.1) > 1e-6


def test_second_order_bands_dispatch_by_width() -> None:
    """Above ``quad_first`` the second order is the first-order bound, below ``quad_only`` the model's."""
    robot = random_revolute_tree(5, 3)
    hybrid = dH_enclosure(build_dynamics(robot))
    c = np.array([[0.3, -0.7, 1.1]])
    for half, expect in (
        (2.5 * model_order.ORDER_TUNING.quad_first, "first"),
        (0.5 * model_order.ORDER_TUNING.quad_only, "model"),
    ):
        lo, hi = c - half, c + half
        got = zeta_bound(hybrid, lo, hi, "second")[0]
        ref = (
            zeta_bound(hybrid, lo, hi, "first")[0]
            if expect == "first"
            else zeta_bound_quadratic(hybrid, lo, hi)[0]
        )
        assert np.array_equal(got, ref), (half, expect)
