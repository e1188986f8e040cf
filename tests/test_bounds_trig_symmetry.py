"""Exact symmetries of H's trig polynomial and the box folds they prove, against oracles.

Oracles: the polynomial's own float values at random points (planted symmetries, found by
the parity check; a single coefficient off the symmetry must make it disappear), Pinocchio's
RNEA mass matrix on the UR5 (``H(g q) = S H(q) S`` at random configurations; a sign of
``S`` flipped must be caught), and a point map that walks the recorded folds (every point
of the box lands in the folded box with the same ``H`` up to ``S``; a folded interval
shrunk by 1 % must lose points). End to end, the folded bounds still contain Pinocchio's
values sampled over the whole, unfolded box.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.random_trees import crba, dH_pinocchio
from vimcert.bounds.trig import symmetry as trig_symmetry
from vimcert.bounds.trig.poly import TrigPoly
from vimcert.bounds.trig.symmetry import (
    Fold,
    FoldStep,
    Symmetry,
    find_symmetries,
    fold_box,
    fold_slack,
)
from vimcert.bounds.workspace.engines import H_enclosure, dH_enclosure, folded_box, trig_fit
from vimcert.bounds.workspace.quantity import bound_c_H, bound_H_eig
from vimcert.dynamics import build_dynamics
from vimcert.errors import VimcertError
from vimcert.robot import Workspace, load_robot

TWO_PI = 2.0 * np.pi


def _random_poly(seed: int, d: int, k: int, deg: int = 2) -> TrigPoly:
    """A dense random trig polynomial in ``d`` variables, upper triangle of ``k x k``."""
    rng = np.random.default_rng(seed)
    grids = np.meshgrid(*[np.arange(2 * deg + 1)] * d, indexing="ij")
    index = np.stack([g.ravel() for g in grids], axis=1).astype(np.int64)
    n_out = k * (k + 1) // 2
    coef = rng.normal(size=(index.shape[0], n_out))
    return TrigPoly(
        d,
        np.arange(d, dtype=np.int64),
        np.full(d, deg, dtype=np.int64),
        index,
        coef,
        np.zeros(n_out),
    )


def _monomial_sign(poly: TrigPoly, reflect: np.ndarray, shift: np.ndarray) -> np.ndarray:
    b = poly.index
    sin = (b > 0) & (b % 2 == 0)
    odd = ((b + 1) // 2) % 2 == 1
    par = (sin & reflect[None, :]).sum(axis=1) + (odd & shift[None, :]).sum(axis=1)
    return np.where(par % 2 == 0, 1.0, -1.0)


def _plant(poly: TrigPoly, reflect: np.ndarray, shift: np.ndarray, s: np.ndarray) -> TrigPoly:
    """``poly`` with every monomial that breaks ``P(g q) = S P(q) S`` set to zero."""
    k = s.size
    iu = np.triu_indices(k)
    want = (s[iu[0]] * s[iu[1]]).astype(float)
    sign = _monomial_sign(poly, reflect, shift)
    coef = np.where(sign[:, None] == want[None, :], poly.coef, 0.0)
    return TrigPoly(poly.n, poly.dims, poly.degree, poly.index, coef, poly.eps)


def _full(flat: np.ndarray, k: int) -> np.ndarray:
    iu = np.triu_indices(k)
    out = np.zeros((*flat.shape[:-1], k, k))
    out[..., iu[0], iu[1]] = flat
    out[..., iu[1], iu[0]] = flat
    return out


def _holds(poly: TrigPoly, sym: Symmetry, k: int, seed: int) -> bool:
    """``P(g q) = S P(q) S`` at random points, by the polynomial's float values."""
    x = np.random.default_rng(seed).uniform(-4.0, 4.0, (64, poly.n))
    a = _full(poly.values(x), k)
    b = _full(poly.values(np.array([sym.apply(p) for p in x])), k)
    s = sym.signs.astype(float)
    scale = 1e-9 * max(1.0, float(np.max(np.abs(a))))
    return bool(np.max(np.abs(b - s[:, None] * a * s[None, :])) <= scale)


def _same_map(sym: Symmetry, reflect: np.ndarray, shift: np.ndarray) -> bool:
    return bool(np.array_equal(sym.reflect, reflect) and np.array_equal(sym.shift, shift))


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    d=st.integers(1, 4),
    k=st.integers(2, 3),
    bits=st.integers(1, 63),
    signs=st.integers(0, 7),
)
def test_planted_symmetry_is_found_and_one_coefficient_off_it_is_rejected(
    seed: int, d: int, k: int, bits: int, signs: int
) -> None:
    reflect = np.array([(bits >> j) & 1 for j in range(d)], dtype=bool)
    shift = np.array([(bits >> (d + j)) & 1 for j in range(d)], dtype=bool)
    if not (reflect.any() or shift.any()):
        shift[0] = True
    s = np.array([1 - 2 * ((signs >> a) & 1) for a in range(k)], dtype=np.int64)
    base = _random_poly(seed, d, k)
    poly = _plant(base, reflect, shift, s)
    found = find_symmetries(poly, k)
    match = [f for f in found if _same_map(f, reflect, shift)]
    assert len(match) == 1
    iu = np.triu_indices(k)
    prod = s[iu[0]] * s[iu[1]]
    assert np.array_equal(match[0].signs[iu[0]] * match[0].signs[iu[1]], prod)
    for f in found:  # every symmetry found holds at random points
        assert _holds(poly, f, k, seed)
    # false variant: one monomial of the wrong sign put back breaks exactly this map
    broken = (poly.coef == 0.0) & (base.coef != 0.0)
    rows, cols = np.nonzero(broken)
    assert rows.size > 0
    coef = poly.coef.copy()
    coef[rows[0], cols[0]] = 1e-6
    off = TrigPoly(poly.n, poly.dims, poly.degree, poly.index, coef, poly.eps)
    assert not any(_same_map(f, reflect, shift) for f in find_symmetries(off, k))
    assert not _holds(off, match[0], k, seed)


def _walk(
    q: np.ndarray, lo0: np.ndarray, hi0: np.ndarray, fold: Fold
) -> tuple[np.ndarray, np.ndarray | None]:
    """Map ``q`` through the recorded folds: its image in the folded box and the signs ``S``."""
    lo, hi = lo0.copy(), hi0.copy()
    s = None
    q = q.copy()
    tol = 1e-9
    for step in fold.steps:
        if not step.lo - tol <= q[step.k] <= step.hi + tol:
            q = step.symmetry.apply(q)
            sg = step.symmetry.signs
            s = sg if s is None else s * sg
        lo[step.k], hi[step.k] = step.lo, step.hi
        for j in range(q.size):  # back into the current box by whole periods
            m = np.ceil((lo[j] - tol - q[j]) / TWO_PI)
            q[j] += m * TWO_PI
    return q, s


def _inside(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    return bool(np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9))


def _arm(name: str) -> tuple[object, object, TrigPoly, list[Symmetry]]:
    try:
        robot = load_robot(name)
    except VimcertError as exc:
        pytest.skip(f"{name} not loadable ({exc})")
    dyn = build_dynamics(robot)
    poly = trig_fit(dyn, "auto")
    assert poly is not None
    return robot, dyn, poly, find_symmetries(poly, dyn.n)


@pytest.fixture(scope="module")
def ur5() -> tuple[object, object, TrigPoly, list[Symmetry]]:
    return _arm("ur5")


@pytest.fixture(scope="module", params=["ur5", "erd:ur5"])
def arm(request: pytest.FixtureRequest) -> tuple[object, object, TrigPoly, list[Symmetry]]:
    """The built-in UR5 and ur5_robot.urdf (joint boxes of +-2 pi, three folds)."""
    return _arm(str(request.param))


def test_ur5_symmetries_hold_on_pinocchio_and_a_flipped_sign_is_caught(arm: tuple) -> None:
    robot, dyn, _, syms = arm
    assert syms  # the UR5 has them: q1 + pi and -q5 among others
    rng = np.random.default_rng(1)
    x = rng.uniform(-np.pi, np.pi, (20, dyn.n))
    for sym in syms:
        s = sym.signs.astype(float)
        for q in x:
            a, b = crba(robot, q), crba(robot, sym.apply(q))
            assert np.max(np.abs(b - s[:, None] * a * s[None, :])) <= 1e-9
    # false variant: flip the sign of a joint that S moves against another (an
    # off-diagonal entry changes sign) and Pinocchio disagrees
    sym = next(f for f in syms if np.any(f.signs < 0))
    bad = sym.signs.astype(float).copy()
    bad[int(np.argmin(bad))] = 1.0
    errs = [
        np.max(np.abs(crba(robot, sym.apply(q)) - bad[:, None] * crba(robot, q) * bad[None, :]))
        for q in x
    ]
    assert max(errs) > 1e-3


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), wide=st.booleans())
def test_fold_walk_lands_in_the_folded_box_with_the_same_H(
    arm: tuple, seed: int, wide: bool
) -> None:
    robot, dyn, poly, syms = arm
    rng = np.random.default_rng(seed)
    if wide:  # a full period (and more) on every joint, as ur5_robot.urdf has
        lo0 = -rng.uniform(np.pi, 2 * np.pi, dyn.n)
        hi0 = lo0 + TWO_PI
    else:  # symmetric boxes, as the built-in UR5 has, of random half-widths
        hi0 = rng.uniform(0.5, np.pi, dyn.n)
        lo0 = -hi0
    fold = fold_box(lo0, hi0, syms, fold_slack(poly, 1, dyn.n))
    assert np.all(fold.lo >= lo0) and np.all(fold.hi <= hi0)
    x = rng.uniform(lo0, hi0, (300, dyn.n))
    for q in x[:40]:
        q2, s = _walk(q, lo0, hi0, fold)
        assert _inside(q2, fold.lo, fold.hi)
        if s is not None:
            sf = s.astype(float)
            a, b = crba(robot, q), crba(robot, q2)
            assert np.max(np.abs(b - sf[:, None] * a * sf[None, :])) <= 1e-9
    for q in x[40:]:
        assert _inside(_walk(q, lo0, hi0, fold)[0], fold.lo, fold.hi)
    # false variant: the last fold's interval shrunk by 1 % loses points
    if fold.steps:
        last = fold.steps[-1]
        cut = 0.01 * (last.hi - last.lo)
        short = FoldStep(last.symmetry, last.k, last.lo, last.hi - cut)
        shrunk = Fold(fold.lo, fold.hi, (*fold.steps[:-1], short), fold.slack)
        hi_s = fold.hi.copy()
        hi_s[last.k] -= cut
        probe = np.vstack([x, rng.uniform(lo0, hi0, (3000, dyn.n))])
        assert not all(_inside(_walk(q, lo0, hi0, shrunk)[0], fold.lo, hi_s) for q in probe)


def test_fold_about_half_pi_centres_covers_the_circle() -> None:
    p = TrigPoly(
        1,
        np.array([0]),
        np.array([1]),
        np.array([[0], [2]]),
        np.array([[1.0], [1.0]]),
        np.array([0.0]),
    )
    syms = find_symmetries(p, 1)  # 1 + sin q: q -> pi - q only
    assert [s.describe() for s in syms] == ["-q0+pi"]
    # folded about pi/2 and -pi/2 (outward-rounded centres): every point keeps an image
    fold = fold_box(np.array([-np.pi]), np.array([np.pi]), syms)
    for q in np.linspace(-np.pi, np.pi, 2001):
        img = q if fold.lo[0] <= q <= fold.hi[0] else np.pi - q
        img = img - TWO_PI * np.floor((img + np.pi) / TWO_PI) if img > np.pi else img
        assert fold.lo[0] - 1e-12 <= img <= fold.hi[0] + 1e-12
    # a box narrower than half a period is left alone
    fold = fold_box(np.array([0.1]), np.array([1.0]), syms)
    assert not fold.steps


def test_folded_bounds_contain_pinocchio_over_the_whole_box(ur5: tuple) -> None:
    robot, dyn, _, _ = ur5
    ws = Workspace.from_robot(robot)
    enc: Any = H_enclosure(dyn, 1.0)
    fold = folded_box(enc, *enc.reduce_box(np.asarray(ws.q_min), np.asarray(ws.q_max)))
    assert fold.steps and 0.0 < fold.slack < 1e-6
    lmin = bound_H_eig(dyn, ws, which="min", max_boxes=500, budget_s=600)
    lmax = bound_H_eig(dyn, ws, which="max", max_boxes=500, budget_s=600)
    ch = bound_c_H(dyn, ws, max_boxes=500, budget_s=600)
    assert ch.detail["folds"] and lmin.detail["folds"] == lmax.detail["folds"] != []
    rng = np.random.default_rng(3)
    x = rng.uniform(ws.q_min, ws.q_max, (150, dyn.n))
    outside = [q for q in x if not _inside(q, fold.lo, fold.hi)]
    assert len(outside) > 100  # most samples lie outside the folded box
    eig = np.array([np.linalg.eigvalsh(crba(robot, q)) for q in x])
    assert lmin.lower <= eig[:, 0].min() and lmax.upper >= eig[:, -1].max()
    c_h = [sum(np.linalg.norm(d, 2) for d in dH_pinocchio(robot, q)) for q in x[:30]]
    assert ch.upper >= max(c_h) - 1e-9


def test_folds_switch_off() -> None:
    dyn = build_dynamics(load_robot("ur5"))
    enc = dH_enclosure(dyn)
    lo, hi = -np.pi * np.ones(dyn.n), np.pi * np.ones(dyn.n)
    assert folded_box(enc, lo, hi).steps
    old = trig_symmetry.FOLD_SYMMETRIES
    trig_symmetry.FOLD_SYMMETRIES = False
    try:
        fold = folded_box(enc, lo, hi)
    finally:
        trig_symmetry.FOLD_SYMMETRIES = old
    assert not fold.steps and fold.slack == 0.0
