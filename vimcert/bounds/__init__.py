"""Certified workspace bounds: interval enclosures of CasADi SX, branch and bound, lambda_min.

Entry points, each imported from the module that defines it:
:func:`vimcert.bounds.workspace.driver.workspace_bounds` ->
:class:`~vimcert.bounds.workspace.result.WorkspaceBounds` (c_H, zeta and the extreme
eigenvalues of H over a joint box, each a :class:`~vimcert.bounds.workspace.sandwich.Sandwich`
of a sampled and a certified side), and :func:`vimcert.bounds.lambda_min.certified_lambda_min`
(the primitive design uses to certify LMIs over a box). The subpackages, by concept, from the
arithmetic up: :mod:`~vimcert.bounds.interval` (outward-rounded interval arithmetic and
rigorous float linear algebra), :mod:`~vimcert.bounds.sx` (enclosures of any SX expression by
instruction replay, affine arithmetic and centred forms), :mod:`~vimcert.bounds.taylor`
(second-order ``lambda_max`` bounds of Taylor models), :mod:`~vimcert.bounds.trig` (certified
trigonometric polynomials of H and their enclosures), :mod:`~vimcert.bounds.congruence`
(``lambda_min`` of graded matrices by congruence), :mod:`~vimcert.bounds.bnb` (branch and
bound and where its boxes run) and :mod:`~vimcert.bounds.workspace` (the four workspace
quantities and their shared budget); :mod:`~vimcert.bounds.lambda_min` and
:mod:`~vimcert.bounds.search` (sampled lower sides) are modules of their own.
"""

__all__ = [
    "bnb",
    "congruence",
    "interval",
    "lambda_min",
    "search",
    "sx",
    "taylor",
    "trig",
    "workspace",
]
