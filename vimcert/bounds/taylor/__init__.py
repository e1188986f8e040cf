"""Second-order upper bounds of ``lambda_max`` of symmetric matrices given as Taylor models.

Over a box ``|d_j| <= r_j`` a symmetric matrix is ``C + sum_j d_j G_j (+ sum d_j d_l W_jl) +
R(d)`` with a rigorous remainder bound; Weyl's bound is only first order in the box width.
Rotating into the eigenbasis of ``C`` and splitting off the top eigenvalue's row gives the
2 x 2 bound ``a + h(g, beta)`` that is second order near a non-degenerate maximum, with
rigorous ball products and Ostrowski's theorem for the non-orthogonal float eigenvectors:
:mod:`~vimcert.bounds.taylor.linear` for linear models, :mod:`~vimcert.bounds.taylor.quadratic`
for quadratic ones (both end in the same rigorous eigenvalue step).
"""

__all__ = ["linear", "quadratic"]
