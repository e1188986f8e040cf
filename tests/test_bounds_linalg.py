"""Rigorous float linear algebra: checked against exact rationals and arb balls (python-flint)."""

from __future__ import annotations

import itertools
from fractions import Fraction

import flint
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.bounds.interval.linalg import (
    float_sym_eig_bounds,
    interval_sym_eig_enclosure,
    matmul_ball,
    nonneg_spectral_radius_upper,
)
from vimcert.bounds.taylor.linear import lmax_parts, lmax_upper


def _arb_eigs(a: np.ndarray) -> list[flint.arb]:
    """Eigenvalues of a float symmetric matrix as arb balls, sorted.

    arb's numerical isolation (200 bits) first; where it cannot isolate (an exactly
    repeated eigenvalue, e.g. a diagonal matrix), the roots of the exact rational
    characteristic polynomial, with their multiplicities.
    """
    old = flint.ctx.prec
    flint.ctx.prec = 200
    try:
        m = flint.acb_mat([[flint.acb(float(x)) for x in row] for row in a])
        try:
            eigs = [e.real for e in m.eig(multiple=True)]
        except ValueError:
            exact = flint.fmpq_mat(
                [[flint.fmpq(*float(x).as_integer_ratio()) for x in row] for row in a]
            )
            eigs = [r.real for r, mult in exact.charpoly().complex_roots() for _ in range(mult)]
    finally:
        flint.ctx.prec = old
    return sorted(eigs, key=lambda e: float(e.mid()))


def _clustered(seed: int, k: int) -> np.ndarray:
    """Q D Q^T with a repeated eigenvalue, Q rational orthogonal (Cayley), rounded to floats."""
    rng = np.random.default_rng(seed)
    s = [[Fraction(0)] * k for _ in range(k)]
    for i, j in itertools.combinations(range(k), 2):
        v = Fraction(int(rng.integers(-5, 6)), 7)
        s[i][j], s[j][i] = v, -v
    # Q = (I - S)(I + S)^-1 is orthogonal for skew S; use sympy-free Gauss-Jordan on Fractions.
    eye = [[Fraction(int(i == j)) for j in range(k)] for i in range(k)]
    plus = [[eye[i][j] + s[i][j] for j in range(k)] for i in range(k)]
    minus = [[eye[i][j] - s[i][j] for j in range(k)] for i in range(k)]
    aug = [plus[i] + eye[i] for i in range(k)]
    for col in range(k):
        piv = next(r for r in range(col, k) if aug[r][col] != 0)
        aug[col], aug[piv] = aug[piv], aug[col]
        p = aug[col][col]
        aug[col] = [x / p for x in aug[col]]
        for r in range(k):
            if r != col and aug[r][col] != 0:
                f = aug[r][col]
                aug[r] = [x - f * y for x, y in zip(aug[r], aug[col], strict=True)]
    inv = [row[k:] for row in aug]
    q = [[sum(minus[i][t] * inv[t][j] for t in range(k)) for j in range(k)] for i in range(k)]
    d = [Fraction(1)] * (k - 1) + [Fraction(3)]
    a = [[sum(q[i][t] * d[t] * q[j][t] for t in range(k)) for j in range(k)] for i in range(k)]
    out = np.array([[float(x) for x in row] for row in a])
    return np.triu(out) + np.triu(out, 1).T


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 6), st.booleans())
def test_eigenvalue_bounds_enclose_arb_eigenvalues(seed, k, clustered):
    if clustered and k >= 2:
        a = _clustered(seed, k)
    else:
        g = np.random.default_rng(seed).normal(size=(k, k)) * 10.0 ** float(seed % 7 - 3)
        a = g + g.T
    (lo_min, hi_min), (lo_max, hi_max) = float_sym_eig_bounds(a[None])
    eigs = _arb_eigs(a)
    assert flint.arb(float(lo_min[0])) <= eigs[0] <= flint.arb(float(hi_min[0]))
    assert flint.arb(float(lo_max[0])) <= eigs[-1] <= flint.arb(float(hi_max[0]))
    scale = max(float(np.max(np.abs(a))), 1e-300)
    assert hi_max[0] - lo_max[0] < 1e-11 * scale * k


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 5))
def test_ball_product_encloses_the_exact_rational_product(seed, k):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(k, k)) * 1e3
    b = rng.normal(size=(k, k)) * 1e-3
    br = np.abs(rng.normal(size=(k, k))) * 1e-6
    cm, cr = matmul_ball(a, None, b, br)
    pick = rng.uniform(-1, 1, size=(k, k))  # a member of the ball <b, br>
    for i, j in itertools.product(range(k), range(k)):
        exact = sum(
            Fraction(a[i, t]) * (Fraction(b[t, j]) + Fraction(pick[t, j]) * Fraction(br[t, j]))
            for t in range(k)
        )
        assert abs(exact - Fraction(cm[i, j])) <= Fraction(cr[i, j])


def test_spectral_radius_bound_is_above_and_tight():
    rng = np.random.default_rng(3)
    r = np.abs(rng.normal(size=(200, 5, 5)))
    r = r + np.swapaxes(r, 1, 2)
    true = np.max(np.abs(np.linalg.eigvalsh(r)), axis=1)
    bound = nonneg_spectral_radius_upper(r)
    assert np.all(bound >= true)
    assert np.max((bound - true) / true) < 0.05


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.floats(1e-4, 0.5))
def test_interval_matrix_enclosure_holds_for_members(seed, width):
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(4, 4))
    c = c + c.T
    rad = np.abs(rng.normal(size=(4, 4))) * width
    rad = rad + rad.T
    (lmin_lo, lmin_hi), (lmax_lo, lmax_hi) = interval_sym_eig_enclosure(
        (c - rad)[None], (c + rad)[None]
    )
    for _ in range(50):
        e = rng.uniform(-1, 1, size=(4, 4)) * rad
        m = c + np.triu(e) + np.triu(e, 1).T
        lam = np.linalg.eigvalsh(m)
        assert lmin_lo[0] <= lam[0] <= lmin_hi[0] and lmax_lo[0] <= lam[-1] <= lmax_hi[0]


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 3), st.integers(1, 4), st.floats(1e-3, 0.5))
def test_second_order_lambda_max_bound_is_above_the_vertex_maximum(seed, n, k, r):
    # lambda_max of an affine matrix family is convex, so its maximum over a box is at a
    # vertex: the exact supremum is the vertex maximum.
    rng = np.random.default_rng(seed)
    c = rng.normal(size=(1, k, k))
    c = c + np.swapaxes(c, 1, 2)
    g = rng.normal(size=(1, n, k, k))
    g = g + np.swapaxes(g, 2, 3)
    half = np.full((1, n), r)
    upper = lmax_upper(lmax_parts(c, g, half, np.zeros(1)), half)[0]
    verts = np.array(list(itertools.product([-r, r], repeat=n)))
    fam = c[0] + np.einsum("vj,jab->vab", verts, g[0])
    exact = float(np.max(np.linalg.eigvalsh(fam)[:, -1]))
    assert upper >= exact


def test_second_order_lambda_max_bound_converges_quadratically():
    rng = np.random.default_rng(7)
    c = np.diag([0.0, 1.0, 3.0])[None]  # a clear gap below the top eigenvalue
    g = rng.normal(size=(1, 2, 3, 3))
    g = g + np.swapaxes(g, 2, 3)
    excess = []
    for r in (1e-2, 1e-3):
        half = np.full((1, 2), r)
        upper = lmax_upper(lmax_parts(c, g, half, np.zeros(1)), half)[0]
        verts = np.array(list(itertools.product([-r, r], repeat=2)))
        fam = c[0] + np.einsum("vj,jab->vab", verts, g[0])
        excess.append(upper - float(np.max(np.linalg.eigvalsh(fam)[:, -1])))
    assert excess[0] >= 0 and excess[1] >= 0
    assert excess[1] < excess[0] / 30  # a tenth of the width: about a hundredth of the excess
