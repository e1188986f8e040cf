"""The model order of the per-box bounds of c_H and zeta, and the choice of a bound by box width.

:func:`resolve_order` turns a requested order (:data:`ORDERS`) into the one used for a
quantity on an enclosure; :func:`by_width` applies the wide-box or the narrow-box bound of
:mod:`vimcert.bounds.workspace.c_h_zeta` to each box. The constants record what was measured when
each default was chosen.

Examples
--------
>>> resolve_order("auto", "zeta", object())
'first'
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.sx.stack import StackEnclosure
from vimcert.errors import WorkspaceError

__all__ = [
    "AUTO_ORDER",
    "ORDERS",
    "QUAD_BOTH",
    "QUAD_FIRST",
    "QUAD_HOLD",
    "QUAD_ONLY",
    "RESOLVED",
    "WIDE",
    "by_width",
    "quadratises",
    "resolve_order",
]

Arr = NDArray[np.float64]

#: Boxes with a half-width above this (in the joint unit, rad or m) get the first-order
#: centred bound, narrower ones the second-order one: on wide boxes the affine remainder
#: is the larger. Measured on the UR5: c_H to 1 % on a +-0.5 rad box takes 3.8 s with
#: 0.6, 13 s with 0.3 and 20 s with 0.15; on the +-pi box 0.15 to 1.0 end within 2 %.
WIDE = 0.6


#: Orders of the per-box models of c_H and zeta: ``"first"`` (centred interval forms on
#: wide boxes, first-order Taylor forms with second-order eigenvalue bounds on narrow ones),
#: ``"second"`` (the second-order trig models, :func:`zeta_bound_quadratic` and
#: :func:`c_h_bound_quadratic`, where the enclosure :func:`quadratises`; first otherwise).
#: Per box the second order is tighter (same box budgets: UR5 zeta 1 % in 27631 boxes
#: against 3.15 % after 60000; UR5 c_H 5.5 % against 10.5 % after 38335), but a box costs
#: more (2-7x in NumPy, 1.5-4x with the compiled kernel; see :data:`AUTO_ORDER`). ``"auto"`` is resolved per quantity
#: by :func:`resolve_order`.
ORDERS = ("first", "second", "auto")
#: What an order resolves to per quantity.
RESOLVED = ("first", "second")
#: What ``"auto"`` means per quantity: zeta takes the second order (at equal work it
#: reaches the UR5's target and is even on the URDF arms), c_H the first (its second-order
#: box costs about twice as much and is not enough tighter). The measurements behind this
#: choice, and the command that repeats them, are in ``docs/bounds-tuning.md``.
AUTO_ORDER = {"c_H": "first", "zeta": "second"}
#: With the second order: boxes with every relevant half-width below :data:`QUAD_ONLY`
#: get the quadratic bound alone; wider ones the smaller of it and the first-order
#: bound (:data:`QUAD_BOTH`), the model then holding variables wider than
#: :data:`QUAD_HOLD` as intervals. Measured with 30000 boxes on ur5_robot.urdf's full
#: box: upper 5.391 before (graph Taylor forms below 0.3), 5.849 with the model alone
#: below 0.8, 5.293 with (0.2, 0.8), 5.116 with (0.2, 0.4). On the built-in UR5 the
#: model alone below 0.8 reaches 1 % in 27631 boxes.
QUAD_ONLY = 0.2
QUAD_HOLD = 0.4
QUAD_BOTH = True
#: With the second order: boxes with a relevant half-width above this get the first-order
#: bound alone (the model would hold variables as intervals and cost a second bound).
#: Measured on zeta, 30 s each quantity alone (load 4-5): UR5 1.00 % with 0.4 and 0.8,
#: also with inf (25759 boxes); 2.83 % with 0.2; ur5_robot.urdf 13.76 % (0.4), 20.66 %
#: (0.8), 22.03 % (inf), 13.32 % (0.2); Kinova 13.36 % (0.4 and 0.2), 14.98 % (0.8),
#: 39.2 % (inf).
QUAD_FIRST = 0.4


def quadratises(enc: StackEnclosure) -> bool:
    """Whether ``enc`` offers second-order models (its class says so: ``quadratises = True``)."""
    return bool(getattr(enc, "quadratises", False))


def resolve_order(order: str, quantity: str, enc: StackEnclosure) -> str:
    """One of :data:`RESOLVED`: the model order ``order`` asks for on ``quantity``.

    The second-order models need an enclosure that :func:`quadratises`, else it is
    ``"first"``; ``"auto"`` is :data:`AUTO_ORDER` (quantities not listed: first order).
    """
    if order not in ORDERS:
        raise WorkspaceError(f"order must be one of {', '.join(ORDERS)}, not {order!r}")
    if order == "auto":
        order = AUTO_ORDER.get(quantity, "first")
    return order if order != "first" and quadratises(enc) else "first"


def by_width(
    lo: Arr,
    hi: Arr,
    wide: Callable[[Arr, Arr], tuple[Arr, Arr]],
    narrow: Callable[[Arr, Arr], tuple[Arr, Arr]],
    relevant: NDArray[np.bool_] | None = None,
    wide_half: float | None = None,
) -> tuple[Arr, Arr]:
    """Apply ``wide`` to boxes with a half-width above :data:`WIDE`, ``narrow`` to the rest.

    Both return ``(values, score)`` with a leading box axis; values may have more axes.
    Only the ``relevant`` variables (default: all) count for the width: one the
    expressions do not depend on is never split and must not keep a box "wide".
    ``wide_half`` overrides :data:`WIDE` (an enclosure may carry its own as ``wide``).
    """
    width = hi - lo if relevant is None else (hi - lo)[:, relevant]
    is_wide = (np.max(width, axis=1) if width.shape[1] else np.zeros(lo.shape[0])) > 2.0 * (
        WIDE if wide_half is None else wide_half
    )
    parts = [
        (mask, fn(lo[mask], hi[mask]))
        for mask, fn in ((is_wide, wide), (~is_wide, narrow))
        if np.any(mask)
    ]
    shape = parts[0][1][0].shape[1:]
    values = np.empty((lo.shape[0], *shape))
    score = np.empty(lo.shape)
    for mask, (v, sc) in parts:
        values[mask], score[mask] = v, sc
    return values, score
