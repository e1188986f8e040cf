"""The congruence bound's split score: which coordinate a failing box is split along.

The score never changes what a bound says about its box, only where the branch and bound
splits; the tests check its form (the first-order width contribution on narrow boxes, the
higher-order factor on wide ones) and that a min eig H search driven by it stays below
Pinocchio's ``lambda_min`` at sampled points, on random revolute trees.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.random_trees import crba, random_revolute_tree
from vimcert.bounds.congruence.bound import split_score
from vimcert.bounds.congruence.enclosure import CongruenceEnclosure
from vimcert.bounds.lambda_min import certified_lambda_min
from vimcert.bounds.workspace.engines import H_enclosure
from vimcert.bounds.workspace.quantity import bound_H_eig
from vimcert.dynamics import build_dynamics
from vimcert.errors import InputError
from vimcert.robot import Workspace, load_robot


def test_narrow_boxes_keep_the_first_order_score() -> None:
    jac = np.array([[3.0, 0.5, 2.0]])
    width = np.full((1, 3), 1e-6)
    score = split_score(jac, width, np.array([2.0, 2.0, 1.0]), 4)
    np.testing.assert_allclose(score, jac * width, rtol=1e-5)


def test_a_full_period_outranks_a_stronger_narrow_coordinate() -> None:
    # first order alone prefers coordinate 0 (8 x 0.4 = 3.2 against 0.5 x 2 pi = 3.14);
    # with the factor the full period of the degree-2 coordinate wins
    jac = np.array([[8.0, 0.5]])
    width = np.array([[0.4, 2 * np.pi]])
    first = jac * width
    assert first[0, 0] > first[0, 1]
    score = split_score(jac, width, np.array([2.0, 2.0]), 4)
    assert score[0, 1] > score[0, 0]
    # the factor is sum_{j < K} (m w)^j / (j + 1)!: order 1 is the first-order score
    np.testing.assert_allclose(split_score(jac, width, np.array([2.0, 2.0]), 1), first)
    x = 2.0 * 2 * np.pi
    factor = 1 + x / 2 + x**2 / 6 + x**3 / 24
    np.testing.assert_allclose(score[0, 1], first[0, 1] * factor, rtol=1e-12)


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 3))
def test_min_eig_search_stays_below_pinocchio(seed: int, n: int) -> None:
    robot = random_revolute_tree(seed, n)
    enc = H_enclosure(build_dynamics(robot))
    assert isinstance(enc, CongruenceEnclosure)
    res = certified_lambda_min(
        None, [-np.pi] * n, [np.pi] * n, enclosure=enc, tol=0.02, max_boxes=600
    )
    rng = np.random.default_rng(seed)
    pts = np.vstack([rng.uniform(-np.pi, np.pi, (200, n)), res.argmin[None, :]])
    lam = min(float(np.linalg.eigvalsh(crba(robot, x))[0]) for x in pts)
    assert res.lower <= lam
    # the false variant, a bound raised by 5 % of the minimum, is caught where it converged
    if res.converged and lam > 0.0:
        assert res.lower + 0.05 * lam > lam


@pytest.mark.slow
def test_erd_ur5_min_eig_is_certified_positive_at_60000_boxes() -> None:
    """The example-robot-data UR5 over its full URDF box: min eig H alone, 60000 boxes."""
    try:
        robot = load_robot("erd:ur5")
    except InputError:
        pytest.skip("example-robot-data is not installed")
    dyn = build_dynamics(robot)
    ws = Workspace.from_robot(robot)
    s = bound_H_eig(dyn, ws, which="min", tol=0.02, budget_s=3600.0, max_boxes=60000)
    lo, hi = np.asarray(ws.q_min), np.asarray(ws.q_max)
    rng = np.random.default_rng(0)
    pts = np.vstack([lo + (hi - lo) * rng.uniform(size=(2000, dyn.n)), s.argmax[None, :]])
    lam = min(float(np.linalg.eigvalsh(crba(robot, x))[0]) for x in pts)
    assert 0.0 < s.lower <= lam
    assert s.lower >= 0.95 * lam  # within 5 % of Pinocchio's smallest sampled value
