"""Second-order Taylor models in the trig basis and the zeta bound built on them.

Oracle: Pinocchio. ``dH/dq_i`` by five-point differences of H from RNEA columns
(``tests/random_trees.crba``), so the models' remainders and the certified zeta are checked
against matrices the trig fit never saw. The pieces (the quadratic supremum over a box, the
``lambda_max`` bound of a quadratic matrix model) are checked against dense sampling and
the box corners, each next to a false variant that the same check must reject.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.random_trees import dH_pinocchio, random_revolute_tree
from vimcert.bounds.taylor.quadratic import box_quadratic_sup, lmax_upper_quadratic
from vimcert.bounds.trig.enclosure import TrigStackEnclosure
from vimcert.bounds.workspace.c_h_zeta import (
    c_h_bound,
    c_h_bound_quadratic,
    zeta_bound,
    zeta_bound_quadratic,
    zeta_point,
)
from vimcert.bounds.workspace.engines import dH_enclosure
from vimcert.bounds.workspace.model_order import quadratises
from vimcert.dynamics import build_dynamics
from vimcert.robot import RobotModel


def _trig(robot: RobotModel) -> TrigStackEnclosure:
    dyn = build_dynamics(robot)
    enc = TrigStackEnclosure.of_derivatives(dyn.H_expr, dyn.q)
    assert enc is not None
    return enc


def _box_points(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """Random points and random corners of the box (where remainders peak)."""
    inner = lo + (hi - lo) * rng.random((k, lo.size))
    corners = np.where(rng.random((k, lo.size)) < 0.5, lo, hi)
    return np.vstack([inner, corners])


def _model_error(
    enc: TrigStackEnclosure,
    lo: np.ndarray,
    hi: np.ndarray,
    robot: RobotModel,
    rng: np.random.Generator,
    drop_remainder: bool = False,
) -> float:
    """``max (|A(x) - T_2(x - c)| - rem)`` over sampled ``x`` (must be <= 0)."""
    qm = enc.quadratise(lo[None], hi[None])
    # the false variant: the model taken as exact (no remainder at all)
    qm_rem = np.zeros_like(qm.rem) + 1e-13 if drop_remainder else qm.rem
    c = lo + 0.5 * (hi - lo)
    vars_ = [int(j) for j in np.nonzero(enc.relevant)[0]]
    worst = -np.inf
    for x in _box_points(rng, lo, hi, 12):
        d = (x - c)[vars_]
        model = (
            qm.value[0]
            + np.einsum("j,mjab->mab", d, qm.jac[0])
            + 0.5 * np.einsum("j,l,mjlab->mab", d, d, qm.hess[0])
        )
        full = dH_pinocchio(robot, x)
        dead = np.delete(full, enc.live, axis=0)  # the matrices left out must vanish
        assert np.all(np.abs(dead) <= 1e-9 * (1.0 + np.max(np.abs(full))))
        true = full[enc.live]
        worst = max(worst, float(np.max(np.abs(true - model) - qm_rem[0], initial=-1.0)))
    return worst


@settings(max_examples=8, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(2, 4),
    half=st.floats(0.02, 0.6),
)
def test_quadratic_model_remainder_contains_pinocchio(seed: int, n: int, half: float) -> None:
    robot = random_revolute_tree(seed, n)
    enc = _trig(robot)
    rng = np.random.default_rng(seed)
    c = rng.uniform(-np.pi, np.pi, n)
    lo, hi = c - half * rng.uniform(0.3, 1.0, n), c + half * rng.uniform(0.3, 1.0, n)
    assert _model_error(enc, lo, hi, robot, rng) <= 1e-9


def test_dropping_the_remainder_is_caught() -> None:
    """The false variant (the second-order model taken as exact) fails the same check."""
    robot = random_revolute_tree(11, 3)
    enc = _trig(robot)
    rng = np.random.default_rng(0)
    lo, hi = np.full(3, 0.2), np.full(3, 0.9)
    assert _model_error(enc, lo, hi, robot, rng) <= 1e-9
    assert _model_error(enc, lo, hi, robot, rng, drop_remainder=True) > 1e-6


@settings(max_examples=8, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(2, 4),
    half=st.one_of(st.floats(0.005, 0.05), st.floats(0.05, 1.5)),
    hold=st.sampled_from([float("inf"), 0.4, 0.05]),
)
def test_zeta_and_c_H_bounds_above_pinocchio(seed: int, n: int, half: float, hold: float) -> None:
    """The quadratic zeta and c_H bounds (any variables held) and the dispatching
    zeta_bound / c_h_bound >= values attained with Pinocchio's matrices."""
    robot = random_revolute_tree(seed, n)
    enc = _trig(robot)
    rng = np.random.default_rng(seed + 1)
    c = rng.uniform(-np.pi, np.pi, n)
    lo, hi = (
        (c - half * rng.uniform(0.2, 1.0, n))[None],
        (c + half * rng.uniform(0.2, 1.0, n))[None],
    )
    quad = zeta_bound_quadratic(enc, lo, hi, hold)[0][0]
    hybrid = dH_enclosure(build_dynamics(robot))
    # the dispatch with the models asked for (band of both bounds, held variables)
    assert quadratises(hybrid)
    # the dispatch with the models asked for (band of both bounds, held variables)
    full = zeta_bound(hybrid, lo, hi, "second")[0][0]
    c_full = c_h_bound(hybrid, lo, hi, "second")[0][0]
    c_quad = c_h_bound_quadratic(enc, lo, hi, hold)[0][0]
    pts = _box_points(rng, lo[0], hi[0], 10)
    mats = np.array([dH_pinocchio(robot, x) for x in pts])
    attained = float(np.max(zeta_point(mats)[0]))
    # a random unit qdot as well (no ascent): ||Hdot|| / ||qdot||
    u = rng.normal(size=n)
    u /= np.linalg.norm(u)
    single = max(
        float(np.max(np.abs(np.linalg.eigvalsh(np.einsum("i,iab->ab", u, m))))) for m in mats
    )
    tol = 1e-10 * (1.0 + float(np.max(np.abs(mats))))  # the oracle's difference stencil
    assert quad >= attained - tol and quad >= single - tol
    assert full >= attained - tol
    c_h = float(np.max(np.sum(np.max(np.abs(np.linalg.eigvalsh(mats)), axis=-1), axis=-1)))
    assert c_quad >= c_h - n * tol and c_full >= c_h - n * tol
    if half <= 0.05 and hold == float("inf"):  # and not vacuous: narrow boxes are tight
        # zeta's bound is the block row's norm, up to sqrt(n) above sup_u on a point (seed
        # 21781, n = 4, half-widths <= 0.03: 1.2155 times the sup attained at 1000 points)
        assert quad <= attained * 1.5 + 1e-6
        assert c_quad <= c_h * 1.2 + 1e-6


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), p=st.integers(1, 5), scale=st.floats(0.01, 3.0))
def test_box_quadratic_sup_above_samples_and_corners(seed: int, p: int, scale: float) -> None:
    rng = np.random.default_rng(seed)
    lin = rng.normal(size=(1, p)) * rng.choice([0.0, 1.0, 10.0])
    w = rng.normal(size=(p, p))
    w = 0.5 * (w + w.T) - rng.choice([0.0, 2.0 * p]) * np.eye(p)  # often concave
    r = rng.uniform(0.0, scale, size=(1, p))
    sup = box_quadratic_sup(lin, np.zeros_like(lin), w[None], np.zeros((1, p, p)), r)[0]
    d = np.vstack(
        [
            r * (2 * rng.random((4000, p)) - 1),
            r * np.where(rng.random((256, p)) < 0.5, -1.0, 1.0),
            np.clip(np.linalg.lstsq(-2 * w, lin[0], rcond=None)[0], -r[0], r[0])[None],
        ]
    )
    vals = d @ lin[0] + np.einsum("nj,jl,nl->n", d, w, d)
    assert sup >= np.max(vals) - 1e-12 * (1 + abs(np.max(vals)))


def test_quadratic_terms_are_needed() -> None:
    """False variants: without the quadratic terms both bounds are beaten by a sample."""
    r = np.array([[1.0]])
    zero = np.zeros((1, 1))
    w = np.ones((1, 1, 1))  # f(d) = d^2, max 1 at the corners
    assert box_quadratic_sup(zero, zero, w, 0 * w, r)[0] >= 1.0
    assert box_quadratic_sup(zero, zero, 0 * w, 0 * w, r)[0] < 1.0  # the false variant
    c = np.diag([0.0, 1.0])[None]
    g = np.zeros((1, 1, 2, 2))
    wm = np.array([[[[[0.0, 0.0], [0.0, 2.0]]]]])  # top entry 1 + 2 d^2: 3 at d = 1
    assert lmax_upper_quadratic(c, g, wm, r, np.zeros(1))[0] >= 3.0
    assert lmax_upper_quadratic(c, g, 0 * wm, r, np.zeros(1))[0] < 3.0


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    k=st.integers(1, 5),
    p=st.integers(1, 3),
    scale=st.floats(0.001, 0.5),
)
def test_lmax_upper_quadratic_above_sampled_eigenvalues(
    seed: int, k: int, p: int, scale: float
) -> None:
    rng = np.random.default_rng(seed)

    def sym(*shape: int) -> np.ndarray:
        a = rng.normal(size=(*shape, k, k))
        return 0.5 * (a + np.swapaxes(a, -1, -2))

    c = sym(1) * 3.0
    g = sym(1, p)
    w = sym(1, p, p)
    w = 0.5 * (w + np.swapaxes(w, 1, 2))  # symmetric in (j, l)
    r = rng.uniform(0.0, scale, size=(1, p))
    up = lmax_upper_quadratic(c, g, w, r, np.zeros(1))[0]
    ds = np.vstack(
        [r * (2 * rng.random((500, p)) - 1), r * np.where(rng.random((64, p)) < 0.5, -1, 1)]
    )
    mats = c[0] + np.einsum("nj,jab->nab", ds, g[0]) + np.einsum("nj,nl,jlab->nab", ds, ds, w[0])
    top = float(np.max(np.linalg.eigvalsh(mats)[:, -1]))
    assert up >= top - 1e-12 * (1 + abs(top))
