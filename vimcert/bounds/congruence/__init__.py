"""Certified ``lambda_min`` of symmetric trigonometric-polynomial matrices by congruence.

A graded matrix such as a serial arm's ``H(q)`` loses its small eigenvalues in plain interval
bounds. Per box a float preconditioner ``X`` (:mod:`~vimcert.bounds.congruence.precondition`)
transforms ``M(q)`` into ``G = X M X^T``, enclosed by a Taylor form about the box centre
(:mod:`~vimcert.bounds.congruence.layout`, :mod:`~vimcert.bounds.congruence.blocks`) with
vertex sets of its multi-affine part (:mod:`~vimcert.bounds.congruence.vertices`); interval
Cholesky of ``G - t P`` (``P = X X^T``) then proves ``lambda_min(M) >= t`` for the largest
shift ``t`` it passes (:mod:`~vimcert.bounds.congruence.shift`), by Sylvester's law of
inertia. :mod:`~vimcert.bounds.congruence.bound` drives the steps and
:mod:`~vimcert.bounds.congruence.enclosure` offers the bound as a stack enclosure with an
interval fallback.
"""

__all__ = ["blocks", "bound", "enclosure", "layout", "precondition", "shift", "vertices"]
