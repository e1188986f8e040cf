"""Certified workspace bounds: interval enclosures of CasADi SX, branch and bound, lambda_min.

Public API:

- :func:`workspace_bounds` -> :class:`WorkspaceBounds`: c_H, zeta and the extreme
  eigenvalues of H over a joint box, each a :class:`Sandwich` of a sampled and a
  certified side;
- :func:`certified_lambda_min` -> :class:`LambdaMinResult`: the primitive design uses to
  certify LMIs over a box (optionally deciding ``lambda_min >= threshold``).

Modules, one concept each: :mod:`~vimcert.bounds.interval` (outward-rounded interval
arithmetic), :mod:`~vimcert.bounds.sx_program` (SX instruction replay),
:mod:`~vimcert.bounds.affine` (affine arithmetic), :mod:`~vimcert.bounds.centred`
(mean-value and Taylor forms), :mod:`~vimcert.bounds.linalg` (rigorous float linear
algebra), :mod:`~vimcert.bounds.taylor` (second-order eigenvalue bounds),
:mod:`~vimcert.bounds.bnb` (branch and bound), :mod:`~vimcert.bounds.search` (sampling),
:mod:`~vimcert.bounds.quantities` (per-box bounds of c_H and zeta),
:mod:`~vimcert.bounds.lambda_min`, :mod:`~vimcert.bounds.enclosures` (which enclosure),
:mod:`~vimcert.bounds.quantity` (each quantity as a resumable search),
:mod:`~vimcert.bounds.schedule` (rounds of boxes across them),
:mod:`~vimcert.bounds.workspace_result` and :mod:`~vimcert.bounds.workspace` (the driver).
"""

from __future__ import annotations

from vimcert.bounds.lambda_min import LambdaMinResult, certified_lambda_min
from vimcert.bounds.sandwich import Sandwich
from vimcert.bounds.workspace import (
    WorkspaceBounds,
    bound_c_H,
    bound_H_eigs,
    bound_zeta,
    workspace_bounds,
)

__all__ = [
    "LambdaMinResult",
    "Sandwich",
    "WorkspaceBounds",
    "bound_H_eigs",
    "bound_c_H",
    "bound_zeta",
    "certified_lambda_min",
    "workspace_bounds",
]
