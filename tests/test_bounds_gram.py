"""The Frobenius-Gram zeta bound and the interval Cholesky lambda_min bound, against sampling."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.bounds.interval.cholesky import cholesky_lmin_lower
from vimcert.bounds.interval.gram import gram_norm_upper
from vimcert.bounds.interval.linalg import interval_sym_eig_bounds


def _sym(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    a = rng.normal(size=shape)
    return 0.5 * (a + np.swapaxes(a, -1, -2))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), m=st.integers(1, 5), k=st.integers(1, 5))
def test_gram_bound_is_above_every_member(seed: int, m: int, k: int) -> None:
    rng = np.random.default_rng(seed)
    c = _sym(rng, (1, m, k, k))
    r = np.abs(_sym(rng, (1, m, k, k))) * rng.uniform(0, 0.3)
    bound = gram_norm_upper(c - r, c + r)[0]
    for _ in range(40):
        a = c[0] + r[0] * rng.uniform(-1, 1, size=(m, k, k))
        a = 0.5 * (a + np.swapaxes(a, -1, -2))  # still inside: the box is symmetric
        u = rng.normal(size=m)
        u /= np.linalg.norm(u)
        value = np.max(np.abs(np.linalg.eigvalsh(np.einsum("i,iab->ab", u, a))))
        assert value <= bound * (1 + 1e-12)
    # the true variant: a point stack, where the bound is the Frobenius one and is attained
    # when a single matrix is rank one
    v = rng.normal(size=k)
    one = np.zeros((1, 1, k, k))
    one[0, 0] = np.outer(v, v)
    assert abs(gram_norm_upper(one, one)[0] - v @ v) <= 1e-9 * (v @ v)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), k=st.integers(1, 6), scale=st.floats(1e-4, 1.0))
def test_cholesky_bound_is_below_every_member_and_above_weyl(
    seed: int, k: int, scale: float
) -> None:
    rng = np.random.default_rng(seed)
    b = rng.normal(size=(k, k))
    grade = np.diag(np.logspace(0, -4, k))  # graded like an arm's H
    c = grade @ (b @ b.T + k * np.eye(k)) @ grade
    r = np.abs(_sym(rng, (k, k))) * scale * np.outer(np.diag(grade), np.diag(grade))
    lo, hi = (c - r)[None], (c + r)[None]
    weyl, _ = interval_sym_eig_bounds(lo, hi)
    top = np.linalg.eigvalsh(c)[None, 0]
    bound = cholesky_lmin_lower(lo, hi, weyl, top)[0]
    assert bound >= weyl[0]
    for _ in range(60):
        a = c + r * rng.uniform(-1, 1, size=(k, k))
        a = np.triu(a) + np.triu(a, 1).T
        assert np.linalg.eigvalsh(a)[0] >= bound - 1e-15 * np.abs(c).max()
