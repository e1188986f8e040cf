"""The filter's arithmetic on plain floats, operation for operation what the C filter does.

Matrices are flat row-major lists of ``n * n`` floats (their algebra: :mod:`.dense`). Every
loop has a count fixed by ``n`` (Cholesky, triangular solves, products), by
:data:`.dense.SWEEPS` (Jacobi, round-robin order, with an early exit on convergence), by :data:`RATE_BISECTIONS` (the rate step's Cholesky tests)
or by :data:`STURM_STEPS`, so a step's work is bounded by ``n`` alone. The one
eigen-decomposition (the envelope's) starts from the previous step's eigenvectors
(re-orthonormalised) when Y moved little (:data:`WARM_CHANGE`), so a slowly varying request
costs a few rotations.
The C source (:mod:`vimcert.runtime.csource`) performs the same IEEE-754 double operations in
the same order (compiled without contraction into fused multiply-adds), so the two agree to
the last bit; ``tests/test_runtime_c.py`` holds them to 1e-12. NumPy's ``eigh`` is the
independent oracle of :func:`jacobi` (the tests), not a part of the filter.

A step (:func:`filter_step`) is

1. the request, symmetrised: ``S = (R + R^T) / 2`` (the Frobenius projection onto the
   symmetric matrices);
2. the envelope: with ``K_hi - K_lo = L L^T`` (``L = U sqrt(Lambda)`` from the constant
   envelope, computed once) and ``L^+`` its pseudo-inverse, ``Y = L^+ (S - K_lo) L^+T``;
   when ``0 < Y < I`` (two Cholesky tests) the request is inside and ``E = S``; otherwise
   ``Y = V diag(y) V^T`` (Jacobi), ``E = K_lo + L V diag(clip(y, 0, 1)) V^T L^T``. Any
   ``0 <= Z <= I`` gives ``K_lo <= K_lo + L Z L^T <= K_hi``, so E is in the envelope
   whatever the Jacobi residual; E is the exact projection of S onto the envelope in the
   norm ``||L^+ (.) L^+T||_F`` (for ``K_hi - K_lo = s I``, the Frobenius norm over ``s``);
3. the rate: ``Delta = E - K_prev`` and ``K = K_prev + s Delta`` with ``s in [0, 1]`` such
   that ``s Delta <= a K_prev``, ``a = 2 mu dt``. Every candidate s is decided by one
   Cholesky test of ``a K_prev - s Delta - m I``, ``m = RATE_SAFETY (a ||K_prev||_inf +
   s ||Delta||_inf)`` (:func:`_rate_admits`): ``m`` is far above the rounding of forming the
   matrix plus Cholesky's backward error, so a success proves ``s Delta <= a K_prev``
   exactly for the doubles at hand. ``s = 1`` when that test passes; otherwise the first
   candidate is just below ``a / ritz`` (``ritz`` the top Ritz value of n Lanczos steps on
   ``M = L_p^-1 Delta L_p^-T``, ``L_p`` the Cholesky factor of ``K_prev``; at most
   ``lambda_max(M)``, so ``a / ritz`` bounds the admissible s above), and if it fails a
   geometric bisection inside the bracket (Gershgorin and Rayleigh bounds of
   ``lambda_max(M)``) keeps the largest s that passed (0 if none: always admissible), at
   most :data:`RATE_BISECTIONS` tests, stopping when the bracket is within :data:`RATE_REL`.
   So s is within ``RATE_REL`` (relative) of the largest step the margin allows (given a
   Ritz value that does not exceed ``lambda_max``, as in exact arithmetic), and with ``mu = 0`` a
   decrease that leaves some direction unchanged is held (conservatively). K is a convex
   combination of ``K_prev`` and E, both in the (convex) envelope, so it is too.

Step 3 limits the step along the segment towards E; it is not the projection onto the
intersection of the envelope and the rate set (that is a semidefinite program, not a closed
form), so under an active rate limit K is admissible and on the way to E, not the closest
admissible matrix.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from vimcert.runtime.dense import (
    Mat,
    cholesky,
    congruence,
    jacobi,
    matmul,
    matmul_bt,
    orthonormalise,
    symmetrise,
)

__all__ = [
    "ENVELOPE_ACTIVE",
    "ENVELOPE_TOL",
    "HELD_DT",
    "HELD_REQUEST",
    "RATE_ACTIVE",
    "RATE_BISECTIONS",
    "RATE_REL",
    "RATE_SAFETY",
    "STURM_STEPS",
    "WARM_CHANGE",
    "filter_step",
    "initial_state",
]

#: The rate test's margin, relative to ``a ||K||_inf + s ||Delta||_inf``: more than 5e4 times
#: the rounding of forming ``a K - s Delta`` and of its Cholesky factorisation for n <= 12
#: (``(n + 1) n`` units of 1.1e-16), so a passed test is a proof, not an estimate.
RATE_SAFETY = 1e-9
#: The rate step's bisection: at most this many Cholesky tests after the bracket's two.
RATE_BISECTIONS = 40
#: Sturm bisections for the largest eigenvalue of the Lanczos tridiagonal matrix.
STURM_STEPS = 60
#: The bisection stops once its bracket is this tight (relative): s is then within this
#: fraction of the largest admissible step.
RATE_REL = 1e-7
#: The envelope's Jacobi starts from the last eigenvectors when Y moved by at most this
#: fraction of its infinity norm since the last step, else from the identity.
WARM_CHANGE = 0.25
#: The envelope's Jacobi stops once every off-diagonal row sum is at most this times
#: ``max(1, ||Y||_inf)`` (``Y`` in the envelope's own units, where the envelope is
#: ``0 <= Y <= I``): the projection onto ``[0, I]`` is non-expansive in the Frobenius norm,
#: so the projection of the rotated diagonal is that close to the exact one.
ENVELOPE_TOL = 1e-12
#: Status bits of a step.
HELD_REQUEST = 1  # a non-finite or out-of-range request: the previous K is held
HELD_DT = 2  # dt not finite or not > 0: the previous K is held
ENVELOPE_ACTIVE = 4  # the request was outside the envelope and was projected
RATE_ACTIVE = 8  # the rate bound limited the step (s < 1)


def _project_envelope(
    S: Mat, K_lo: Sequence[float], Ls: Sequence[float], Lp: Sequence[float], n: int, W: Mat
) -> tuple[Mat, bool]:
    """Step 2 of the module docstring: E and whether the envelope was active.

    ``W[: n * n]`` holds the eigenvectors of the last projection (the warm start) and
    ``W[n * n :]`` the last Y; both are updated. The warm start is used only when Y moved by
    at most :data:`WARM_CHANGE` of its size since the last step (otherwise the old basis
    only costs a congruence and Jacobi starts from the identity).
    """
    T = [S[i] - K_lo[i] for i in range(n * n)]
    Y = matmul_bt(matmul(Lp, T, n), Lp, n)
    symmetrise(Y, n)
    scale = 0.0  # the infinity norm of Y, for the exit test's tolerance
    change = 0.0  # the infinity norm of Y minus the last Y, for the warm-start decision
    for i in range(n):
        r = 0.0
        c = 0.0
        for j in range(n):
            r = r + abs(Y[i * n + j])
            c = c + abs(Y[i * n + j] - W[n * n + i * n + j])
        scale = r if r > scale else scale
        change = c if c > change else change
    W[n * n :] = Y
    I_minus = [(1.0 if i % (n + 1) == 0 else 0.0) - Y[i] for i in range(n * n)]
    if cholesky(Y, n) is not None and cholesky(I_minus, n) is not None:
        return list(S), False
    tol = ENVELOPE_TOL * (scale if scale > 1.0 else 1.0)
    if change <= WARM_CHANGE * scale:
        Q = orthonormalise(W[: n * n], n)
        D, V = jacobi(congruence(Y, Q, n), n, True, Q, tol)
    else:
        D, V = jacobi(Y, n, True, None, tol)
    assert V is not None
    W[: n * n] = V
    G = matmul(Ls, V, n)  # E = K_lo + (Ls V) diag(clip(y)) (Ls V)^T
    GD = [0.0] * (n * n)
    for k in range(n):
        y = D[k * n + k]
        y = 0.0 if not y > 0.0 else (1.0 if y > 1.0 else y)
        for i in range(n):
            GD[i * n + k] = G[i * n + k] * y
    E = matmul_bt(GD, G, n)
    for i in range(n * n):
        E[i] = K_lo[i] + E[i]
    symmetrise(E, n)
    return E, True


def _inf_norm(A: Sequence[float], n: int) -> float:
    """``max_i sum_j |A_ij|`` (bounds the spectral radius of a symmetric A)."""
    top = 0.0
    for i in range(n):
        r = 0.0
        for j in range(n):
            r = r + abs(A[i * n + j])
        top = r if r > top else top
    return top


def _rate_admits(
    K: Sequence[float], Delta: Sequence[float], a: float, s: float, kn: float, dn: float, n: int
) -> bool:
    """Whether ``a K - s Delta - m I`` is positive definite by Cholesky, ``m`` the margin
    ``RATE_SAFETY (a ||K||_inf + s ||Delta||_inf)`` (``kn``, ``dn`` the two norms).

    The margin exceeds the rounding of forming the matrix and Cholesky's backward error
    (about ``(n + 1) n`` units of 1.1e-16 times the same norms for ``n <= 12``), so a success
    proves ``s Delta <= a K`` in exact arithmetic on the given doubles.
    """
    m = RATE_SAFETY * (a * kn + s * dn)
    A = [a * K[i] - s * Delta[i] for i in range(n * n)]
    for i in range(n):
        A[i * n + i] = A[i * n + i] - m
    return cholesky(A, n) is not None


def _ritz_top(M: Sequence[float], n: int) -> float:
    """The largest Ritz value of M from n Lanczos steps (full re-orthogonalisation; a
    breakdown stops early): in exact arithmetic at most ``lambda_max(M)``, and equal to it
    unless the start vector misses its eigenvector. Only steers the rate search.

    Long on purpose: it is the C filter's Lanczos and Sturm bisection
    (runtime/filter_template.c) line by line; one Python function per C function keeps the
    two comparable operation by operation.

    The largest eigenvalue of the tridiagonal matrix is found by at most :data:`STURM_STEPS`
    Sturm bisections inside its Gershgorin interval, stopping at a relative width of 1e-10.
    """
    Q = [0.0] * (n * n)  # the Lanczos vectors, as rows
    alpha = [0.0] * n
    beta = [0.0] * n
    norm = _inf_norm(M, n)
    q = [1.0 + i / n for i in range(n)]  # a fixed start with no symmetry
    sq = 0.0
    for i in range(n):
        sq = sq + q[i] * q[i]
    d = math.sqrt(sq)
    for i in range(n):
        Q[i] = q[i] / d
    k = n
    for j in range(n):
        w = [0.0] * n
        for i in range(n):
            t = 0.0
            for c in range(n):
                t = t + M[i * n + c] * Q[j * n + c]
            w[i] = t
        t = 0.0
        for i in range(n):
            t = t + w[i] * Q[j * n + i]
        alpha[j] = t
        for r in range(j + 1):  # full re-orthogonalisation (includes the alpha and beta terms)
            t = 0.0
            for i in range(n):
                t = t + w[i] * Q[r * n + i]
            for i in range(n):
                w[i] = w[i] - t * Q[r * n + i]
        if j == n - 1:
            break
        sq = 0.0
        for i in range(n):
            sq = sq + w[i] * w[i]
        b = math.sqrt(sq)
        if not b > 1e-12 * norm:
            k = j + 1
            break
        beta[j] = b
        for i in range(n):
            Q[(j + 1) * n + i] = w[i] / b
    lo = math.inf
    hi = -math.inf
    for j in range(k):
        rad = (beta[j - 1] if j > 0 else 0.0) + (beta[j] if j < k - 1 else 0.0)
        lo = alpha[j] - rad if alpha[j] - rad < lo else lo
        hi = alpha[j] + rad if alpha[j] + rad > hi else hi
    scale = hi if hi > -lo else -lo  # T / scale has entries <= 1: the recurrence cannot overflow
    if not scale > 0.0:
        return 0.0
    for j in range(k):
        alpha[j] = alpha[j] / scale
        beta[j] = beta[j] / scale
    lo = lo / scale
    hi = hi / scale
    for _ in range(STURM_STEPS):
        if hi - lo <= 1e-10 * (hi if hi > -lo else -lo):
            break
        x = 0.5 * (lo + hi)
        # Sturm: the eigenvalues of T below x are the sign changes of p_j = det(T_j - x I)
        # (a zero takes the sign opposite to its predecessor's); no division
        below = 0
        p0 = 1.0
        p1 = alpha[0] - x
        sign = 1.0
        for j in range(k):
            if j > 0:
                p0, p1 = p1, (alpha[j] - x) * p1 - beta[j - 1] * beta[j - 1] * p0
            new = (1.0 if p1 > 0.0 else -1.0) if p1 != 0.0 else -sign
            if new != sign:
                below = below + 1
            sign = new
        if below == k:
            hi = x
        else:
            lo = x
    return lo * scale


def _rate_scale(
    K: Sequence[float], Delta: Sequence[float], a: float, n: int, W: Mat
) -> float | None:
    """Step 3: the largest admissible s in [0, 1]; None when K_prev is not positive definite.

    ``s = 1`` when :func:`_rate_admits` accepts it. Otherwise ``s*``, the largest s with
    ``s Delta <= a K``, is ``a / lambda_max(M)``, ``M = L^-1 Delta L^-T`` (``K = L L^T``);
    Gershgorin bounds ``lambda_max(M)`` above and the Rayleigh quotients of the unit vectors
    and of ``(e_i +- e_j) / sqrt 2`` bound it below, which brackets ``s*`` within
    ``[lo, hi]``; a geometric bisection (at most :data:`RATE_BISECTIONS` midpoints, until
    ``hi <= lo (1 + RATE_REL)``) keeps as ``lo`` only values :func:`_rate_admits` accepted
    (or 0, which is always admissible). The returned s is therefore proved admissible by a
    Cholesky test, never by the eigenvalue bracket, which only steers the search. ``W`` is
    not used (the rate step keeps no warm start).
    """
    kn = _inf_norm(K, n)
    dn = _inf_norm(Delta, n)
    if _rate_admits(K, Delta, a, 1.0, kn, dn, n):
        return 1.0
    L = cholesky(K, n)
    if L is None:
        return None
    # M = L^-1 Delta L^-T: forward substitution on the columns, then on the rows
    X = [0.0] * (n * n)
    for j in range(n):
        for i in range(n):
            t = Delta[i * n + j]
            for k in range(i):
                t = t - L[i * n + k] * X[k * n + j]
            X[i * n + j] = t / L[i * n + i]
    M = [0.0] * (n * n)
    for i in range(n):
        for j in range(n):
            t = X[i * n + j]
            for k in range(j):
                t = t - L[j * n + k] * M[i * n + k]
            M[i * n + j] = t / L[j * n + j]
    symmetrise(M, n)
    upper = -math.inf  # Gershgorin: lambda_max(M) <= upper
    lower = -math.inf  # Rayleigh quotients: lambda_max(M) >= lower
    for i in range(n):
        d = M[i * n + i]
        r = d
        for j in range(n):
            if j != i:
                r = r + abs(M[i * n + j])
        upper = r if r > upper else upper
        lower = d if d > lower else lower
        for j in range(i + 1, n):
            q = 0.5 * (d + M[j * n + j]) + abs(M[i * n + j])
            lower = q if q > lower else lower
    upper = upper * (1.0 + RATE_SAFETY)
    hi = a / lower if lower > a else 1.0
    ritz = _ritz_top(M, n)
    if ritz > a and a / ritz < hi:
        hi = a / ritz  # an upper bound on s* (a Ritz value is at most lambda_max)
    floor = a / upper if upper > a else 1.0  # s* >= floor (Gershgorin), to rounding
    lo = 0.0  # always admissible
    # first tries: just below the Ritz bound (usually the answer), then the Gershgorin floor
    for guess in (hi / (1.0 + 0.5 * RATE_REL), hi / (1.0 + 1e-5), floor):
        if guess < hi:
            if _rate_admits(K, Delta, a, guess, kn, dn, n):
                lo = guess
                break
            hi = guess
    for _ in range(RATE_BISECTIONS):
        if hi <= lo * (1.0 + RATE_REL):
            break
        mid = math.sqrt(lo * hi) if lo > 0.0 else 0.5 * hi
        if _rate_admits(K, Delta, a, mid, kn, dn, n):
            lo = mid
        else:
            hi = mid
    return lo


def initial_state(n: int) -> Mat:
    """The warm-start state of a new filter: two identity bases."""
    eye = [1.0 if i % (n + 1) == 0 else 0.0 for i in range(n * n)]
    return eye + eye


def filter_step(
    K: Sequence[float],
    R: Sequence[float],
    dt: float,
    K_lo: Sequence[float],
    Ls: Sequence[float],
    Lp: Sequence[float],
    mu: float,
    bound: float,
    n: int,
    W: Mat,
) -> tuple[Mat, int]:
    """One filter step (module docstring): the applied K and the status bits.

    Parameters
    ----------
    K
        The previous applied stiffness (admissible).
    R
        The requested stiffness.
    dt
        The control period [s].
    K_lo, Ls, Lp
        The envelope's lower end, ``L`` with ``K_hi - K_lo = L L^T`` and its pseudo-inverse.
    mu
        The rate bound [1/s].
    bound
        Requests with an entry above this in absolute value are held (as non-finite ones).
    n
        Joints.
    W
        The filter's warm-start state, ``2 n^2`` floats (start with :func:`initial_state`),
        updated in place: the envelope's last eigenvectors, then the last Y (the rate step
        keeps no state).
    """
    if not (math.isfinite(dt) and dt > 0.0):
        return list(K), HELD_DT
    for v in R:
        if not (math.isfinite(v) and abs(v) <= bound):
            return list(K), HELD_REQUEST
    S = [0.0] * (n * n)
    for i in range(n):
        for j in range(n):
            S[i * n + j] = 0.5 * (R[i * n + j] + R[j * n + i])
    E, clipped = _project_envelope(S, K_lo, Ls, Lp, n, W)
    status = ENVELOPE_ACTIVE if clipped else 0
    Delta = [E[i] - K[i] for i in range(n * n)]
    s = _rate_scale(K, Delta, 2.0 * mu * dt, n, W)
    if s is None:
        return list(K), status | HELD_REQUEST
    if s < 1.0:
        status |= RATE_ACTIVE
    out = [K[i] + s * Delta[i] for i in range(n * n)]
    symmetrise(out, n)
    return out, status
