"""The congruence lambda_min primitive: soundness against Pinocchio, barely-PD and indefinite cases.

Oracles: Pinocchio's crba at points sampled in each box (random revolute trees, random
boxes), and closed-form eigenvalues of small matrix families. A family that is indefinite
somewhere in the box must never be certified positive semidefinite; a family that is
positive definite only barely (a near-singular 2x2, the coupling of a wrist rotor) must be
certified positive, which the interval-hull bounds cannot do.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.random_trees import crba, random_revolute_tree
from vimcert.bounds.congruence import vertices as congruence_vertices
from vimcert.bounds.congruence.bound import CongruenceBound
from vimcert.bounds.congruence.enclosure import CongruenceEnclosure
from vimcert.bounds.lambda_min import certified_lambda_min, stack_lambda_min_lower
from vimcert.bounds.trig.enclosure import TrigStackEnclosure
from vimcert.bounds.trig.poly import TrigPoly
from vimcert.bounds.workspace.engines import H_enclosure
from vimcert.dynamics import build_dynamics
from vimcert.errors import SolverError
from vimcert.robot import RobotModel, load_robot


def _crba_eigs(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    return np.linalg.eigvalsh(crba(robot, q))


def _crba_lmin(robot: RobotModel, q: np.ndarray) -> float:
    return float(_crba_eigs(robot, q)[0])


@settings(max_examples=10, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 4),
    width=st.floats(0.001, 1.5),
    order=st.sampled_from([1, 2, 3, 4]),
    mode=st.sampled_from(["eig", "chol"]),
    cross=st.booleans(),
)
def test_lower_bound_below_pinocchio_lambda_min(
    seed: int, n: int, width: float, order: int, mode: str, cross: bool
) -> None:
    robot = random_revolute_tree(seed, n)
    dyn = build_dynamics(robot)
    poly = TrigStackEnclosure.fit_upper(dyn.H_expr, dyn.q)
    assert poly is not None
    cb = CongruenceBound(poly, 1, n, order=order, mode=mode, cross=cross)
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-4, 4, (5, n))
    lo, hi = centre - width / 2, centre + width / 2
    lower, _ = cb.lambda_min_lower(lo, hi)
    upper, _ = cb.lambda_max_upper(lo, hi)
    proven = 0
    for b in range(lo.shape[0]):
        pts = np.vstack([lo[b] + (hi[b] - lo[b]) * rng.uniform(size=(30, n)), lo[b], hi[b]])
        eigs = np.array([_crba_eigs(robot, x) for x in pts])
        slack = 1e-11 * max(1.0, float(np.abs(eigs).max()))
        assert lower[b, 0] <= eigs[:, 0].min() + slack
        assert not upper[b, 0] < eigs[:, -1].max() - slack  # +inf (nothing proven) is sound
        proven += bool(np.isfinite(lower[b, 0]))
    # Narrow boxes of a positive definite H are always proven (the test can tell).
    if width < 0.01:
        assert proven == lo.shape[0]


def _family(eps: float) -> tuple[ca.SX, ca.SX]:
    """``[[1, cos q], [cos q, cos^2 q + eps]]``: ``lambda_min`` about ``eps / (1 + cos^2 q)``."""
    q = ca.SX.sym("q", 1)
    c = ca.cos(q[0])
    m = ca.vertcat(ca.horzcat(1.0, c), ca.horzcat(c, c * c + eps))
    return m, q


def _exact_lmin(eps: float, qs: np.ndarray) -> np.ndarray:
    c = np.cos(qs)
    tr, det = 1.0 + c * c + eps, eps
    return 0.5 * (tr - np.sqrt(tr * tr - 4.0 * det))


def test_barely_positive_family_is_certified_where_the_hull_fails() -> None:
    m, q = _family(1e-5)
    cb = CongruenceBound.of_matrices([m], q)
    base = TrigStackEnclosure.of_matrix(m, q)
    assert base is not None
    # Measured: the congruence bound is 0.61 of the true minimum, the hull's -5.0 of it.
    lo, hi = np.array([[0.4]]), np.array([[0.41]])
    true = float(np.min(_exact_lmin(1e-5, np.linspace(0.4, 0.41, 2001))))
    low, _ = cb.lambda_min_lower(lo, hi)
    hull, _ = stack_lambda_min_lower(base, lo, hi)
    assert 0.0 < low[0, 0] <= true and low[0, 0] > 0.5 * true
    assert hull[0, 0] < 0.0  # the interval hull of the box holds indefinite matrices
    # Over the whole period, through the branch and bound.
    enc = CongruenceEnclosure(base, cb)
    res = certified_lambda_min(None, [0.0], [1.0], enclosure=enc, tol=0.02, max_boxes=6000)
    assert 0.0 < res.lower <= float(np.min(_exact_lmin(1e-5, np.linspace(0.0, 1.0, 8001))))


def test_indefinite_family_is_never_certified_positive() -> None:
    m, q = _family(-1e-4)  # det = -1e-4 < 0 everywhere: lambda_min < 0 at every q
    cb = CongruenceBound.of_matrices([m], q)
    rng = np.random.default_rng(1)
    centre = rng.uniform(-4, 4, (64, 1))
    for width in (1e-6, 1e-3, 0.1, 1.0):
        low, _ = cb.lambda_min_lower(centre - width / 2, centre + width / 2)
        assert np.all(low[:, 0] < 0.0)
        exact = _exact_lmin(-1e-4, centre[:, 0])
        assert np.all(low[:, 0] <= exact)
    base = TrigStackEnclosure.of_matrix(m, q)
    assert base is not None
    res = certified_lambda_min(
        None, [-1.0], [1.0], enclosure=CongruenceEnclosure(base, cb), threshold=0.0, max_boxes=2000
    )
    assert res.holds is False and res.lower < 0.0


def test_stack_members_are_bounded_separately() -> None:
    q = ca.SX.sym("q", 2)
    a = ca.diag(ca.vertcat(2.0 + ca.cos(q[0]), 1.0 + 0.5 * ca.sin(q[1])))
    b = ca.vertcat(ca.horzcat(3.0, ca.cos(q[1])), ca.horzcat(ca.cos(q[1]), 1.5))
    cb = CongruenceBound.of_matrices([a, b], q)
    lo, hi = np.array([[0.0, 0.0]]), np.array([[0.5, 0.5]])
    low, _ = cb.lambda_min_lower(lo, hi)
    up, _ = cb.lambda_max_upper(lo, hi)
    grid = np.stack(np.meshgrid(np.linspace(0, 0.5, 41), np.linspace(0, 0.5, 41)), -1).reshape(
        -1, 2
    )
    mats = cb.points(grid)
    lam = np.linalg.eigvalsh(mats)
    assert np.all(low[0] <= lam[:, :, 0].min(axis=0)) and np.all(
        low[0] > 0.97 * lam[:, :, 0].min(axis=0)
    )
    assert np.all(up[0] >= lam[:, :, -1].max(axis=0)) and np.all(
        up[0] < 1.03 * lam[:, :, -1].max(axis=0)
    )


def test_bad_shapes_and_non_trig_members_are_refused() -> None:
    q = ca.SX.sym("q", 1)
    poly = TrigStackEnclosure.fit_upper(ca.diag(ca.vertcat(ca.cos(q), 2.0)), q)
    assert poly is not None
    with pytest.raises(SolverError, match="upper-triangle"):
        CongruenceBound(poly, 2, 2)
    with pytest.raises(SolverError, match="trigonometric"):
        CongruenceBound.of_matrices([ca.diag(ca.vertcat(q, 1.0))], q)


def test_workspace_min_eig_uses_congruence_and_stays_sound() -> None:
    robot = random_revolute_tree(7, 3)
    dyn = build_dynamics(robot)
    enc = H_enclosure(dyn)
    assert isinstance(enc, CongruenceEnclosure)
    res = certified_lambda_min(
        None, [-np.pi] * 3, [np.pi] * 3, enclosure=enc, tol=0.02, max_boxes=3000
    )
    rng = np.random.default_rng(0)
    lams = [_crba_lmin(robot, x) for x in rng.uniform(-np.pi, np.pi, (300, 3))]
    assert res.lower <= min(lams) and res.lower > 0.0


def test_residual_is_carried_through_the_transform() -> None:
    """A polynomial missing a term, with the term's size declared as residual, stays sound."""
    q = ca.SX.sym("q", 1)
    m = ca.vertcat(
        ca.horzcat(1.0 + 0.5 * ca.cos(q[0]), 0.1),
        ca.horzcat(0.1, 0.2 + 0.05 * (2 * ca.cos(q[0]) ** 2 - 1)),  # cos 2q
    )
    full = TrigStackEnclosure.fit_upper(m, q)
    assert full is not None
    # Drop cos(2q) (index 3) from every entry and declare its size as the residual.
    keep = full.index[:, 0] != 3
    eps = full.eps + np.abs(full.coef[~keep]).sum(axis=0) * (1.0 + 1e-9)
    cut = TrigPoly(full.n, full.dims, full.degree, full.index[keep], full.coef[keep], eps)
    cb = CongruenceBound(cut, 1, 2)
    grid = np.linspace(-np.pi, np.pi, 4001)
    mats = np.array([[[1 + 0.5 * np.cos(x), 0.1], [0.1, 0.2 + 0.05 * np.cos(2 * x)]] for x in grid])
    true = np.linalg.eigvalsh(mats)[:, 0]
    centre = np.linspace(-3.0, 3.0, 25)[:, None]
    for width in (1e-4, 0.05):
        low, _ = cb.lambda_min_lower(centre - width / 2, centre + width / 2)
        for b, c in enumerate(centre[:, 0]):
            near = np.abs(grid - c) <= width / 2 + 2e-3
            assert low[b, 0] <= true[near].min()


def test_ur5_min_eig_is_identical_serially_and_on_dask_processes() -> None:
    from vimcert.bounds.bnb.executor import DaskExecutor
    from vimcert.robot import Workspace

    robot = load_robot("ur5")
    dyn = build_dynamics(robot)
    ws = Workspace.from_robot(robot)
    enc = H_enclosure(dyn)
    assert isinstance(enc, CongruenceEnclosure)

    def run(executor: object = None) -> tuple[float, float, int]:
        r = certified_lambda_min(
            None, ws.q_min, ws.q_max, enclosure=enc, tol=0.02, max_boxes=1500, budget_s=1e6,
            executor=executor,  # type: ignore[arg-type]
        )  # fmt: skip
        return r.lower, r.sampled_min, r.boxes

    serial = run()
    with DaskExecutor(workers=2) as ex:
        assert run(ex) == serial


def _valley(q0: Any, q1: Any, lib: Any = np) -> Any:
    """``3 - cos q0 + 0.5 sin q1 + 0.05 sin q0 sin q1``: a valley along ``q0 = 0``."""
    return 3.0 - lib.cos(q0) + 0.5 * lib.sin(q1) + 0.05 * lib.sin(q0) * lib.sin(q1)


def test_cross_terms_at_corners_are_sound_and_a_wrong_square_is_caught(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    q = ca.SX.sym("q", 2)
    m = ca.diag(ca.vertcat(_valley(q[0], q[1], ca), 4.0))
    # Boxes centred on the valley's floor in q0, the minimum on their lower edge in q1.
    half = np.array([0.1, 0.2, 0.3, 0.4])
    lo = np.stack([-half, 0.3 - half], axis=1)
    hi = np.stack([half, 0.3 + half], axis=1)
    true = []
    for b in range(half.size):
        g0, g1 = np.meshgrid(
            np.linspace(lo[b, 0], hi[b, 0], 201), np.linspace(lo[b, 1], hi[b, 1], 201)
        )
        true.append(float(np.min(_valley(g0, g1))))
    good = CongruenceBound.of_matrices([m], q, cross=True)
    assert good._cross.size > 0  # d0 d1, d0^2, d0^2 d1, ... (order 2 and 3 at the centre)
    low, _ = good.lambda_min_lower(lo, hi)
    assert np.all(low[:, 0] <= np.array(true)) and np.all(low[:, 0] > 0.9 * np.array(true))
    # The false variant: the square s0 = d0^2 taken as max d0^2 at both ends (it is convex
    # and 0 at the valley's floor, inside the box). The same check must then fail, so it can.
    monkeypatch.setattr(
        congruence_vertices, "square_ends", lambda h: np.stack([h * h, h * h], axis=-1)
    )
    wrong, _ = CongruenceBound.of_matrices([m], q, cross=True).lambda_min_lower(lo, hi)
    assert np.any(wrong[:, 0] > np.array(true))


def test_cross_terms_tighten_the_ur5_bound_on_boxes() -> None:
    """Measured (built-in ur5, 48 boxes of half-width 0.2): within 2 % of the sampled minimum
    on 38 boxes without the cross terms at the corners, 42 with them."""
    robot = load_robot("ur5")
    dyn = build_dynamics(robot)
    poly = TrigStackEnclosure.fit_upper(dyn.H_expr, dyn.q)
    assert poly is not None
    rng = np.random.default_rng(3)
    centre = rng.uniform(-np.pi, np.pi, (48, dyn.n))
    lo, hi = centre - 0.2, centre + 0.2
    pts = lo[:, None] + (hi - lo)[:, None] * rng.uniform(size=(48, 40, dyn.n))
    lam = np.array([min(_crba_lmin(robot, x) for x in p) for p in pts])
    close = []
    for cross in (False, True):
        low = CongruenceBound(poly, 1, dyn.n, cross=cross).lambda_min_lower(lo, hi)[0][:, 0]
        assert np.all(low <= lam)
        close.append(int(np.sum(low >= 0.98 * lam)))
    assert close[1] > close[0]
