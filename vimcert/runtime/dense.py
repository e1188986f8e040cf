"""Dense linear algebra of the run-time filter on flat row-major lists of floats.

Cholesky, products, the congruence ``Q^T A Q``, Gram-Schmidt and the cyclic Jacobi
eigen-solver, each with loop counts fixed by ``n`` (and :data:`SWEEPS` for Jacobi), in the
operation order the C filter (:mod:`vimcert.runtime.csource`) repeats bit for bit. The
filter's steps (:mod:`vimcert.runtime.kernel`) are built on them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = [
    "NEGLIGIBLE",
    "SWEEPS",
    "Mat",
    "cholesky",
    "congruence",
    "jacobi",
    "matmul",
    "matmul_bt",
    "off_row_sum",
    "orthonormalise",
    "symmetrise",
]

#: Jacobi sweeps (fixed: bounded time; quadratic convergence makes 10 ample for n <= 12).
SWEEPS = 10
#: An off-diagonal entry at most this times the two diagonal entries' sizes is set to 0 (its
#: effect on the eigenvalues is of the order of their rounding).
NEGLIGIBLE = 1e-14

Mat = list[float]


def cholesky(A: Sequence[float], n: int) -> Mat | None:
    """Lower Cholesky factor of a symmetric matrix, or None unless every pivot is > 0."""
    L = [0.0] * (n * n)
    for j in range(n):
        s = A[j * n + j]
        for k in range(j):
            s = s - L[j * n + k] * L[j * n + k]
        if not s > 0.0:
            return None
        d = math.sqrt(s)
        L[j * n + j] = d
        for i in range(j + 1, n):
            t = A[i * n + j]
            for k in range(j):
                t = t - L[i * n + k] * L[j * n + k]
            L[i * n + j] = t / d
    return L


def matmul(A: Sequence[float], B: Sequence[float], n: int) -> Mat:
    C = [0.0] * (n * n)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s = s + A[i * n + k] * B[k * n + j]
            C[i * n + j] = s
    return C


def matmul_bt(A: Sequence[float], B: Sequence[float], n: int) -> Mat:
    """``A B^T``."""
    C = [0.0] * (n * n)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s = s + A[i * n + k] * B[j * n + k]
            C[i * n + j] = s
    return C


def symmetrise(A: Mat, n: int) -> None:
    for i in range(n):
        for j in range(i + 1, n):
            v = 0.5 * (A[i * n + j] + A[j * n + i])
            A[i * n + j] = v
            A[j * n + i] = v


def orthonormalise(Q: Sequence[float], n: int) -> Mat:
    """Modified Gram-Schmidt on the columns of Q (the identity if they are degenerate).

    A warm-start basis carried over many steps drifts from orthogonality by rounding; this
    resets it every step, so the congruence below is a similarity to rounding.
    """
    out = [0.0] * (n * n)
    for j in range(n):
        v = [Q[i * n + j] for i in range(n)]
        for k in range(j):
            r = 0.0
            for i in range(n):
                r = r + out[i * n + k] * v[i]
            for i in range(n):
                v[i] = v[i] - r * out[i * n + k]
        sq = 0.0
        for i in range(n):
            sq = sq + v[i] * v[i]
        if not sq > 1e-16:
            return [1.0 if i % (n + 1) == 0 else 0.0 for i in range(n * n)]
        d = math.sqrt(sq)
        for i in range(n):
            out[i * n + j] = v[i] / d
    return out


def congruence(A: Sequence[float], Q: Sequence[float], n: int) -> Mat:
    """``Q^T A Q``, symmetrised."""
    T = matmul(A, Q, n)
    C = [0.0] * (n * n)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s = s + Q[k * n + i] * T[k * n + j]
            C[i * n + j] = s
    symmetrise(C, n)
    return C


def jacobi(
    A: Sequence[float],
    n: int,
    vectors: bool,
    start: Sequence[float] | None = None,
    tol: float = 0.0,
) -> tuple[Mat, Mat | None]:
    """Jacobi on a symmetric matrix, at most :data:`SWEEPS` sweeps in round-robin order.

    Long on purpose: it is the C filter's Jacobi (runtime/filter_template.c) line by line;
    one Python function per C function keeps the two comparable operation by operation.

    Returns the rotated matrix (eigenvalues on its diagonal, a small residual off it) and,
    when asked, the accumulated rotations V (``A ~ V diag V^T``). With ``start`` (an
    orthonormal Q, for a warm start), ``A`` is taken to be ``Q^T A0 Q`` already and the
    rotations accumulate onto Q, so ``A0 ~ V diag V^T`` again.

    The sweeps stop early after a sweep that rotated nothing (every off-diagonal entry was
    negligible and is now 0, so further sweeps would change nothing: the result is the same
    as with all :data:`SWEEPS`) or, with ``tol > 0``, after a sweep that leaves every
    off-diagonal row sum ``sum_{j != i} |M_ij|`` at most ``tol``. The bound on the work is
    still :data:`SWEEPS` sweeps; the early exit makes a converged or warm-started problem cheap.

    Examples
    --------
    >>> D, V = jacobi([2.0, 1.0, 1.0, 2.0], 2, True)
    >>> sorted(round(D[i * 3], 12) for i in range(2))
    [1.0, 3.0]
    """
    M = list(A)
    V: Mat | None = None
    if start is not None:
        V = list(start)
    elif vectors:
        V = [0.0] * (n * n)
        for i in range(n):
            V[i * n + i] = 1.0
    m = n + n % 2  # round-robin over an even number of slots (slot n is idle when n is odd)
    pairs = m // 2
    for _ in range(SWEEPS):
        rotated = False
        for r in range(m - 1):
            # one round: disjoint pairs, so each angle reads only its own 2 x 2 block, which
            # the round's other rotations leave alone; the angles are computed first (in C
            # their divisions and square roots then overlap), then applied in pair order
            rot: list[tuple[int, int, float, float, float]] = []
            for i in range(pairs):
                a = 0 if i == 0 else 1 + (i - 1 + r) % (m - 1)
                j = m - 1 - i
                b = 1 + (j - 1 + r) % (m - 1)
                if a >= n or b >= n:
                    continue
                p, q = (a, b) if a < b else (b, a)
                apq = M[p * n + q]
                if abs(apq) <= NEGLIGIBLE * (abs(M[p * n + p]) + abs(M[q * n + q])):
                    M[p * n + q] = 0.0  # below the rounding of the diagonal: converged
                    M[q * n + p] = 0.0
                    continue
                theta = (M[q * n + q] - M[p * n + p]) / (2.0 * apq)
                at = abs(theta)
                t = 0.5 / at if at > 1e150 else 1.0 / (at + math.sqrt(at * at + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                rot.append((p, q, c, t * c, t))
                rotated = True
            for p, q, c, s, t in rot:
                # J^T M J on the symmetric M: the 2 x 2 block in closed form (t = tan of the
                # angle), rows and columns p, q together
                apq = M[p * n + q]
                M[p * n + p] = M[p * n + p] - t * apq
                M[q * n + q] = M[q * n + q] + t * apq
                M[p * n + q] = 0.0
                M[q * n + p] = 0.0
                for k in range(n):
                    if k in (p, q):
                        continue
                    mkp, mkq = M[k * n + p], M[k * n + q]
                    u = c * mkp - s * mkq
                    w = s * mkp + c * mkq
                    M[k * n + p] = u
                    M[p * n + k] = u
                    M[k * n + q] = w
                    M[q * n + k] = w
                if V is not None:
                    for k in range(n):
                        vkp, vkq = V[k * n + p], V[k * n + q]
                        V[k * n + p] = c * vkp - s * vkq
                        V[k * n + q] = s * vkp + c * vkq
        if not rotated or (tol > 0.0 and off_row_sum(M, n) <= tol):
            break
    return M, V


def off_row_sum(M: Sequence[float], n: int) -> float:
    """``max_i sum_{j != i} |M_ij|`` (Gershgorin's radius)."""
    top = 0.0
    for i in range(n):
        r = 0.0
        for j in range(n):
            if j != i:
                r = r + abs(M[i * n + j])
        top = r if r > top else top
    return top
