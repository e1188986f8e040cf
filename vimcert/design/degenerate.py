"""Degenerate certificates: stability proved, but a decay too slow to be a useful guarantee.

A certificate whose certified decay rate is below :data:`DECAY_FLOOR` proves that the error
converges, with a time constant longer than any task lasts (the ``iss`` design with
``eps = 1e-4`` 1/s proves a 2.7 h time constant). Such a design is still stated, with its
numbers, but flagged ``degenerate`` beside ``certified`` in the table, the JSON and the
gains file, so it is never read as a controller that settles. The floor is a time constant
of 10 s: slower than the seconds-long transients of the paper's tasks by an order of
magnitude, so a design above it certifies a convergence an experiment can see.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["DECAY_FLOOR", "degenerate_reason"]

#: Smallest certified decay rate [1/s] a design is sold with: a 10 s time constant.
DECAY_FLOOR = 0.1


def degenerate_reason(decay_rate: float | None, eps: float | None = None) -> dict[str, Any] | None:
    """Why a certified decay rate is degenerate, or None when it is at least the floor.

    Examples
    --------
    >>> degenerate_reason(0.2) is None
    True
    >>> degenerate_reason(1e-4)["time_constant_s"]
    10000.0
    """
    if decay_rate is None or not math.isfinite(decay_rate):
        return None
    if decay_rate >= DECAY_FLOOR:
        return None
    tau = math.inf if decay_rate <= 0 else 1.0 / decay_rate
    text = (
        f"certified decay rate {decay_rate:.3g} 1/s (time constant {tau:.3g} s) is below the "
        f"floor {DECAY_FLOOR:g} 1/s (time constant {1 / DECAY_FLOOR:g} s): stability is "
        "proved, a useful convergence is not"
    )
    if eps is not None and eps < DECAY_FLOOR:
        text += f"; eps = {eps:.3g} 1/s"
    return {
        "decay_rate": decay_rate,
        "floor": DECAY_FLOOR,
        "time_constant_s": tau,
        "reason": text,
        "units": {"decay_rate": "1/s", "floor": "1/s", "time_constant_s": "s"},
    }
