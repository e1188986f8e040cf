"""Certified workspace bounds: interval enclosures of CasADi SX, branch and bound, lambda_min.

Public API:

- :func:`workspace_bounds` -> :class:`WorkspaceBounds`: c_H, zeta and the extreme
  eigenvalues of H over a joint box, each a :class:`Sandwich` of a sampled and a
  certified side;
- :func:`certified_lambda_min` -> :class:`LambdaMinResult`: the primitive design uses to
  certify LMIs over a box (optionally deciding ``lambda_min >= threshold``).

Modules, one concept each: :mod:`~vimcert.bounds.interval.arith` (outward-rounded interval
arithmetic), :mod:`~vimcert.bounds.sx.program` (SX instruction replay),
:mod:`~vimcert.bounds.sx.affine` (affine arithmetic), :mod:`~vimcert.bounds.sx.centred`
(mean-value and Taylor forms), :mod:`~vimcert.bounds.interval.linalg` (rigorous float linear
algebra), :mod:`~vimcert.bounds.taylor.linear` (second-order eigenvalue bounds),
:mod:`~vimcert.bounds.bnb.maximise` (branch and bound), :mod:`~vimcert.bounds.search` (sampling),
:mod:`~vimcert.bounds.workspace.c_h_zeta` (per-box bounds of c_H and zeta),
:mod:`~vimcert.bounds.lambda_min`, :mod:`~vimcert.bounds.workspace.engines` (which enclosure),
:mod:`~vimcert.bounds.workspace.quantity` (each quantity as a resumable search),
:mod:`~vimcert.bounds.workspace.schedule` (rounds of boxes across them),
:mod:`~vimcert.bounds.workspace.result` and :mod:`~vimcert.bounds.workspace.driver` (the driver).
"""

from __future__ import annotations

from vimcert.bounds.lambda_min import LambdaMinResult, certified_lambda_min
from vimcert.bounds.workspace.driver import (
    WorkspaceBounds,
    bound_c_H,
    bound_H_eigs,
    bound_zeta,
    workspace_bounds,
)
from vimcert.bounds.workspace.sandwich import Sandwich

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
