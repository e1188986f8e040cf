"""A stack enclosure whose ``lambda_min`` bound is the congruence one, with a fallback.

:class:`CongruenceEnclosure` pairs an interval enclosure of a stack of matrices with the
:class:`~vimcert.bounds.congruence.bound.CongruenceBound` of the same matrices, so that the
branch and bound of :mod:`vimcert.bounds.lambda_min` uses the congruence bound where it
proves something and the interval bound elsewhere.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.trig.symmetry import no_fold
from vimcert.errors import SolverError

if TYPE_CHECKING:
    from vimcert.bounds.congruence.bound import CongruenceBound

__all__ = ["CongruenceEnclosure"]

Arr = NDArray[np.float64]


class CongruenceEnclosure:
    """A stack enclosure whose ``lambda_min`` bound is the congruence one, with a fallback.

    It offers every method of :class:`~vimcert.bounds.sx.stack.StackEnclosure` by delegating
    to ``base`` (so :mod:`vimcert.bounds.lambda_min` and the branch and bound use it
    unchanged), plus :meth:`lambda_min_lower`, which
    :func:`~vimcert.bounds.lambda_min.stack_lambda_min_lower` prefers: the congruence
    bound, and where that proves nothing (boxes too wide) the ``base`` enclosure's
    interval bound, so every box keeps a finite bound.

    Parameters
    ----------
    base
        An enclosure of the same matrices (e.g.
        :class:`~vimcert.bounds.trig.enclosure.TrigStackEnclosure`).
    bound
        The congruence bound of the same matrices.
    """

    def __init__(self, base: Any, bound: CongruenceBound) -> None:
        if (base.m, base.k, base.n) != (bound.m, bound.k, bound.n):
            raise SolverError("vimcert", "the enclosure and the bound differ in shape", "")
        self.base, self.bound = base, bound
        self.m, self.k, self.n = base.m, base.k, base.n
        self.relevant = base.relevant | bound.relevant
        self.wide = getattr(base, "wide", None)

    @property
    def kernel(self) -> str:
        """What computes the box enclosures: ``"c"`` when base and bound are compiled."""
        kernels = {getattr(self.base, "kernel", "numpy"), self.bound.kernel}
        return kernels.pop() if len(kernels) == 1 else "mixed"

    def reduce_box(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr]:
        """The base enclosure's periodic reduction (identity when it has none)."""
        reduce = getattr(self.base, "reduce_box", None)
        return reduce(lo, hi) if reduce is not None else (lo, hi)

    def fold_box(self, lo: Arr, hi: Arr) -> Any:
        """The base enclosure's symmetry fold (the identity fold when it has none)."""
        fold = getattr(self.base, "fold_box", None)
        return fold(lo, hi) if fold is not None else no_fold(lo, hi)

    def points(self, x: Arr) -> Arr:
        """Float matrices at points."""
        return np.asarray(self.base.points(x))

    def enclose_points(self, x: Arr) -> tuple[Arr, Arr]:
        """Rigorous point enclosures."""
        out: tuple[Arr, Arr] = self.base.enclose_points(x)
        return out

    def enclose(self, lo: Arr, hi: Arr) -> tuple[Arr, Arr, Arr]:
        """Interval matrices over boxes (the base enclosure's)."""
        out: tuple[Arr, Arr, Arr] = self.base.enclose(lo, hi)
        return out

    def linearise(self, lo: Arr, hi: Arr) -> Any:
        """Taylor forms (the base enclosure's)."""
        return self.base.linearise(lo, hi)

    def lambda_min_lower(
        self, lo: Arr, hi: Arr, fallback: Callable[[Arr, Arr], tuple[Arr, Arr]]
    ) -> tuple[Arr, Arr]:
        """Congruence bounds ``(N, m)``, ``fallback(lo, hi)`` on the boxes it leaves at -inf."""
        lower, score = self.bound.lambda_min_lower(lo, hi)
        miss = np.any(~np.isfinite(lower), axis=1)
        if np.any(miss):
            f_low, _ = fallback(lo[miss], hi[miss])  # the congruence scores are kept
            lower[miss] = np.maximum(lower[miss], f_low)
        return lower, score
