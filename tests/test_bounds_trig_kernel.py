"""The compiled interval kernel (vimcert/bounds/trig/kernel.py) against oracles and NumPy.

Oracles: Pinocchio (H by RNEA columns, tests/random_trees.py) and the CasADi graph of
dH/dq at points sampled in each box. The kernel must contain them, agree with the NumPy
path bit for bit where the operations are the same (monomial ranges, interval cos/sin),
and be looser than it by at most the documented rounding of the sums
(:data:`vimcert.bounds.trig.kernel.ORDER_SLACK`). A deliberately shrunken enclosure is
caught by the same containment check; without a compiler the NumPy path is used.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tests.random_trees import crba, random_revolute_tree
from vimcert.bounds.congruence.bound import CongruenceBound
from vimcert.bounds.interval import arith as iv
from vimcert.bounds.interval.cholesky import interval_cholesky_ok
from vimcert.bounds.trig import kernel as trig_kernel
from vimcert.bounds.trig.enclosure import TrigStackEnclosure
from vimcert.bounds.trig.taylor import dot_axis1
from vimcert.bounds.workspace.engines import H_enclosure, dH_enclosure
from vimcert.bounds.workspace.quantity import bound_c_H
from vimcert.dynamics import build_dynamics
from vimcert.robot import Workspace, load_robot

pytestmark = pytest.mark.gcc

Arr = np.ndarray


def _boxes(seed: int, n: int, width: float, count: int = 5) -> tuple[Arr, Arr]:
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-4, 4, (count, n))
    return centre - width / 2, centre + width / 2


def _samples(lo: Arr, hi: Arr, seed: int, count: int = 30) -> Arr:
    """Points of each box ``(N, P, n)``: random ones and the two extreme corners."""
    rng = np.random.default_rng(seed)
    pts = lo[:, None] + (hi - lo)[:, None] * rng.uniform(size=(lo.shape[0], count, lo.shape[1]))
    return np.concatenate([pts, lo[:, None], hi[:, None]], axis=1)


def _outside(lo: Arr, hi: Arr, values: Arr) -> int:
    """How many sampled values ``(N, P, ...)`` fall outside their box's ``[lo, hi]`` ``(N, ...)``.

    The slack covers the oracle's own float error (it is a float evaluation).
    """
    slack = 1e-10 * np.maximum(1.0, np.abs(values).max())
    low = values < lo[:, None] - slack
    high = values > hi[:, None] + slack
    return int(np.count_nonzero(low | high))


def _pair(dyn: object, which: str) -> tuple[TrigStackEnclosure, TrigStackEnclosure]:
    """The NumPy and the compiled enclosure of H (``"H"``) or of the dH/dq stack."""
    poly = TrigStackEnclosure.fit_upper(dyn.H_expr, dyn.q)  # type: ignore[attr-defined]
    build = TrigStackEnclosure.of_matrix if which == "H" else TrigStackEnclosure.of_derivatives
    pair = tuple(build(dyn.H_expr, dyn.q, poly=poly, compiled=c) for c in (False, True))  # type: ignore[attr-defined]
    assert pair[0] is not None and pair[1] is not None
    assert (pair[0].kernel, pair[1].kernel) == ("numpy", "c")
    return pair  # type: ignore[return-value]


def _oracle(robot: Any, dyn: Any, pts: Arr, which: str) -> Arr:
    """Pinocchio's H ``(N, P, 1, k, k)`` or the graph's dH/dq ``(N, P, n, k, k)`` at points."""
    flat = pts.reshape(-1, pts.shape[-1])
    vals = np.stack([crba(robot, x) for x in flat])[:, None] if which == "H" else dyn.dH_batch(flat)
    return vals.reshape(*pts.shape[:2], *vals.shape[1:])


def _no_looser(
    enc: TrigStackEnclosure, c: tuple[Arr, Arr], ref: tuple[Arr, Arr], lo: Arr, hi: Arr
) -> None:
    """The compiled enclosure lies within :func:`trig_kernel.order_slack` of NumPy's."""
    tol = enc._shape(trig_kernel.order_slack(enc._all, enc._e, enc._vars, lo, hi))
    assert np.all(c[0] >= ref[0] - tol) and np.all(c[1] <= ref[1] + tol)


@settings(max_examples=10, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 4),
    width=st.floats(0.01, 7.0),
    which=st.sampled_from(["H", "dH"]),
)
def test_compiled_enclosure_contains_oracle_and_is_not_looser(
    seed: int, n: int, width: float, which: str
) -> None:
    robot = random_revolute_tree(seed, n)
    dyn = build_dynamics(robot)
    numpy_enc, c_enc = _pair(dyn, which)
    lo, hi = _boxes(seed, n, width)
    cl, ch, c_score = c_enc.enclose(lo, hi)
    nl, nh, n_score = numpy_enc.enclose(lo, hi)
    values = _oracle(robot, dyn, _samples(lo, hi, seed), which)
    assert _outside(cl, ch, values) == 0
    _no_looser(c_enc, (cl, ch), (nl, nh), lo, hi)
    assert np.allclose(c_score, n_score, rtol=1e-12, atol=0.0)
    # Points: the same certified residual, enclosures of the values at the sampled points.
    pts = _samples(lo, hi, seed + 1, 4)
    pl, ph = c_enc.enclose_points(pts.reshape(-1, n))
    point_values = _oracle(robot, dyn, pts, which).reshape(-1, *values.shape[2:])
    assert _outside(pl, ph, point_values[:, None]) == 0


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 4), width=st.floats(0.05, 7.0))
def test_shrunken_enclosure_is_caught(seed: int, n: int, width: float) -> None:
    # The false variant: the compiled enclosure shrunk to a tenth of its width about its
    # midpoint misses sampled values wherever they spread over more than that.
    robot = random_revolute_tree(seed, n)
    dyn = build_dynamics(robot)
    _, c_enc = _pair(dyn, "H")
    lo, hi = _boxes(seed, n, width)
    cl, ch, _ = c_enc.enclose(lo, hi)
    values = _oracle(robot, dyn, _samples(lo, hi, seed), "H")
    spread = (values.max(axis=1) - values.min(axis=1)) / np.maximum(ch - cl, 1e-300)
    assume(float(spread.max()) > 0.2)
    mid, rad = cl + 0.5 * (ch - cl), 0.05 * (ch - cl)
    assert _outside(cl, ch, values) == 0
    assert _outside(mid - rad, mid + rad, values) > 0


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 4), width=st.floats(0.0, 7.0))
def test_monomial_ranges_are_numpy_bits(seed: int, n: int, width: float) -> None:
    dyn = build_dynamics(random_revolute_tree(seed, n))
    numpy_enc, _ = _pair(dyn, "dH")
    poly = numpy_enc._all
    lo, hi = _boxes(seed, n, width, 16)
    ref = poly.monomials(lo, hi)
    got = trig_kernel.kernel_for(poly).monomials(lo, hi)
    assert np.array_equal(ref[0], got[0]) and np.array_equal(ref[1], got[1])


@settings(max_examples=200, deadline=None)
@given(
    a=st.floats(-1e7, 1e7, allow_nan=False),
    w=st.one_of(st.just(0.0), st.floats(0.0, 10.0)),
    which=st.sampled_from(["cos", "sin"]),
)
def test_interval_trig_is_numpy_bits(a: float, w: float, which: str) -> None:
    lo, hi = np.array([a]), np.array([a + w])
    ref = (iv.cos if which == "cos" else iv.sin)(lo, hi)
    got = trig_kernel.trig(lo, hi, which)
    assert np.array_equal(ref[0], got[0]) and np.array_equal(ref[1], got[1])


def test_ur5_congruence_contains_pinocchio_and_c_h_agrees() -> None:
    robot = load_robot("ur5")
    dyn = build_dynamics(robot)
    poly = TrigStackEnclosure.fit_upper(dyn.H_expr, dyn.q)
    assert poly is not None
    lo, hi = _boxes(0, dyn.n, 0.3, 8)
    bounds = [CongruenceBound(poly, 1, dyn.n, compiled=c) for c in (False, True)]
    tr = [b.enclose_transformed(lo, hi) for b in bounds]
    for name in ("g_lo", "g_hi", "v_lo", "v_hi", "p_lo", "p_hi"):
        ref, got = getattr(tr[0], name), getattr(tr[1], name)
        # only the order of the sums over monomials differs (measured: 3e-15)
        assert np.all(np.abs(got - ref) <= 2.0**-40 * (1.0 + np.abs(ref).max())), name
    low = bounds[1].lambda_min_lower(lo, hi)[0][:, 0]
    eig = [np.linalg.eigvalsh(np.stack([crba(robot, x) for x in p]))[:, 0].min()
           for p in _samples(lo, hi, 0, 20)]  # fmt: skip
    assert np.all(low <= np.array(eig))
    ws = Workspace.from_robot(robot)
    runs = []
    for compiled in (False, True):
        enc = dH_enclosure(dyn)
        enc.trig.compiled = compiled  # type: ignore[attr-defined]
        runs.append(bound_c_H(dyn, ws, max_boxes=200, budget_s=1e6, enclosure=enc))
    assert [r.detail["kernel"] for r in runs] == ["numpy", "c"]
    assert runs[1].upper <= runs[0].upper * (1 + 1e-12)
    assert abs(runs[1].upper - runs[0].upper) <= 1e-12 * runs[0].upper


def test_without_a_compiler_the_numpy_path_is_used(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", "/nonexistent")
    assert trig_kernel.library() is None and not trig_kernel.available()
    assert trig_kernel.kernel_name() == "numpy"
    dyn = build_dynamics(load_robot("planar2"))
    enc = H_enclosure(dyn, 1.0)
    assert enc.kernel == "numpy"  # type: ignore[attr-defined]
    lo, hi = np.array([[0.0, 0.0]]), np.array([[0.5, 1.0]])
    hl, hh, _ = enc.enclose(lo, hi)
    assert np.all(hl <= hh)
    with pytest.raises(Exception, match="compiler"):
        trig_kernel.kernel_for(enc.bound.poly)  # type: ignore[attr-defined]


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    k=st.integers(1, 7),
    shift=st.floats(-0.5, 1.5),
    log_rad=st.floats(-12.0, 0.0),
)
def test_cholesky_decisions_are_numpy_decisions(
    seed: int, k: int, shift: float, log_rad: float
) -> None:
    # Matrices near the edge of positive definiteness (shifted by a share of their smallest
    # eigenvalue, radii over twelve decades), so that both answers occur.
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(64, k, k))
    m = a @ np.swapaxes(a, 1, 2)
    m = m - (shift * np.linalg.eigvalsh(m)[:, 0])[:, None, None] * np.eye(k)
    r = np.abs(rng.normal(size=(64, k, k))) * 10.0**log_rad
    r = r + np.swapaxes(r, 1, 2)
    ref = interval_cholesky_ok(m - r, m + r, compiled=False)
    assert np.array_equal(interval_cholesky_ok(m - r, m + r, compiled=True), ref)
    # and the oracle: a passing interval matrix has only positive definite members
    for b in np.nonzero(ref)[0][:4]:
        member = m[b] + r[b] * rng.uniform(-1, 1, (k, k))
        assert np.linalg.eigvalsh(0.5 * (member + member.T))[0] > 0.0


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), terms=st.integers(0, 9), scale=st.floats(-30.0, 30.0))
def test_interval_dot_contains_sampled_sums_and_matches_numpy(
    seed: int, terms: int, scale: float
) -> None:
    # Oracle: sums of products of members, in exact rationals; the NumPy path beside it.
    from fractions import Fraction

    rng = np.random.default_rng(seed)
    mid = rng.normal(size=(6, terms, 3)) * 2.0**scale
    rad = np.abs(rng.normal(size=(6, terms, 3))) * 2.0**scale * rng.uniform(0, 1)
    qm, qr = rng.normal(size=(6, terms)), np.abs(rng.normal(size=(6, terms))) * 0.1
    a, q = (mid - rad, mid + rad), (qm - qr, qm + qr)
    got = dot_axis1(a, q, compiled=True)
    ref = dot_axis1(a, q, compiled=False)
    qmax = float(np.max(np.abs(qm) + qr, initial=0.0))
    gap = 2.0**-40 * (np.sum(np.abs(mid) + rad, axis=1) * qmax + 1e-300)
    assert np.all(np.abs(got[0] - ref[0]) <= gap) and np.all(np.abs(got[1] - ref[1]) <= gap)
    for _ in range(3):
        x = mid + rad * rng.uniform(-1, 1, mid.shape)
        y = qm + qr * rng.uniform(-1, 1, qm.shape)
        for n in range(6):
            for f in range(3):
                exact = sum(
                    Fraction(float(x[n, b, f])) * Fraction(float(y[n, b])) for b in range(terms)
                )
                assert Fraction(float(got[0][n, f])) <= exact <= Fraction(float(got[1][n, f]))
