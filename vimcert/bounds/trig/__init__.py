"""Enclosures of H(q) and its derivatives through certified trigonometric polynomials.

A walk over an SX graph proves that an output is a trigonometric polynomial of bounded degree
in the joint angles (:mod:`~vimcert.bounds.trig.degree`); the polynomial is interpolated on a
tensor grid and its sup-norm residual certified (:mod:`~vimcert.bounds.trig.grid`,
:mod:`~vimcert.bounds.trig.poly`). Over boxes the polynomial is then enclosed by mean-value
and Taylor forms about the box centre (:mod:`~vimcert.bounds.trig.taylor`), second-order
models with third-order remainders (:mod:`~vimcert.bounds.trig.quadratise`,
:mod:`~vimcert.bounds.trig.third`), products shared in a prefix trie
(:mod:`~vimcert.bounds.trig.trie`) and, where gcc is available, a compiled interval kernel
(:mod:`~vimcert.bounds.trig.kernel`, C source in :mod:`~vimcert.bounds.trig.kernel_src`).
:mod:`~vimcert.bounds.trig.enclosure` offers the result as a stack enclosure of ``H`` and
``dH/dq_i``, on wide boxes intersected with the nested (Horner) form of
:mod:`~vimcert.bounds.trig.nested`; :mod:`~vimcert.bounds.trig.stacking` joins several polynomials into one.
:mod:`~vimcert.bounds.trig.symmetry` decides on the polynomial's monomials which joint
reflections and half-period shifts map H to S H S, and folds the search box by them.
"""

__all__ = [
    "degree",
    "enclosure",
    "grid",
    "kernel",
    "kernel_src",
    "nested",
    "poly",
    "quadratise",
    "stacking",
    "symmetry",
    "taylor",
    "third",
    "trie",
]
