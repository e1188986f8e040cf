"""Outward-rounded interval arithmetic and rigorous float linear algebra, batched over boxes.

An interval array is a pair ``(lo, hi)`` of float64 arrays; every operation rounds its
endpoints outwards (:mod:`~vimcert.bounds.interval.arith`), so each result holds the exact
real values of every point of the boxes. On top of that, :mod:`~vimcert.bounds.interval.linalg`
bounds eigenvalues and spectral norms of stacks of small symmetric (interval) matrices by
ball products, Gershgorin, Weyl and Ostrowski, :mod:`~vimcert.bounds.interval.cholesky` proves
``lambda_min >= t`` by interval Cholesky and bisection, and :mod:`~vimcert.bounds.interval.gram`
bounds ``sup_u ||sum_i u_i A_i||_2 / ||u||`` by a Frobenius-Gram matrix. The one assumption
beyond IEEE 754 round-to-nearest is that libm's sin/cos/exp are accurate to 16 ulp.
"""

__all__ = ["arith", "cholesky", "gram", "linalg"]
