"""The interface every enclosure of a stack of symmetric matrices offers.

Implemented by :class:`~vimcert.bounds.sx.symmetric.SymStackEnclosure` (interval replay and
affine arithmetic on the SX graph), :class:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure`
(trigonometric polynomials) and
:class:`~vimcert.bounds.trig.enclosure.HybridStackEnclosure`; the quantities
(:mod:`vimcert.bounds.workspace.c_h_zeta`, :mod:`vimcert.bounds.lambda_min`) use only this.

Optional capabilities are class attributes read with a default, so an enclosure without
them (a wrapper such as :class:`~vimcert.bounds.congruence.bound.CongruenceEnclosure`) still
fits: ``quadratises`` (True: the class offers ``quadratise(lo, hi, expand_max)``, the
second-order models, :func:`vimcert.bounds.workspace.model_order.quadratises`), ``wide`` (its own
half-width for :func:`~vimcert.bounds.workspace.model_order.by_width`) and ``reduce_box``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.sx.symmetric import SymLinearisation

__all__ = ["StackEnclosure"]

Arr = NDArray[np.float64]


class StackEnclosure(Protocol):
    """Enclosures of symmetric ``k x k`` matrices ``A_1(q) .. A_m(q)`` over boxes of ``q``."""

    m: int
    k: int
    n: int
    relevant: NDArray[np.bool_]

    def points(self, x: Arr) -> Arr:
        """Float matrices ``(N, m, k, k)`` at the rows of ``x``."""
        ...

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
        """Interval matrices ``(N, m, k, k)`` over boxes and split scores ``(N, n)``."""
        ...

    def linearise(self, lo: Arr, hi: Arr) -> SymLinearisation:
        """First-order Taylor forms with rigorous remainders."""
        ...

    def enclose_points(self, x: Arr) -> tuple[Arr, Arr]:
        """Rigorous enclosures at points."""
        ...
