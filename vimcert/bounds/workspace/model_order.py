"""The model order of the per-box bounds of c_H and zeta, and the choice of a bound by box width.

:func:`resolve_order` turns a requested order (:data:`ORDERS`) into the one used for a
quantity on an enclosure; :func:`by_width` applies the wide-box or the narrow-box bound of
:mod:`vimcert.bounds.workspace.c_h_zeta` to each box, at the widths of :data:`ORDER_TUNING`.

Examples
--------
>>> resolve_order("auto", "zeta", object())
'first'
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from vimcert.bounds.sx.stack import StackEnclosure
from vimcert.errors import WorkspaceError

__all__ = [
    "ORDERS",
    "ORDER_TUNING",
    "RESOLVED",
    "OrderTuning",
    "by_width",
    "quadratises",
    "resolve_order",
]

Arr = NDArray[np.float64]

#: Orders of the per-box models of c_H and zeta: ``"first"`` (centred interval forms on
#: wide boxes, first-order Taylor forms with second-order eigenvalue bounds on narrow ones),
#: ``"second"`` (the second-order trig models, where the enclosure :func:`quadratises`; first
#: otherwise) and ``"auto"`` (per quantity, :attr:`OrderTuning.auto_order`), resolved by
#: :func:`resolve_order`.
ORDERS = ("first", "second", "auto")
#: What an order resolves to per quantity.
RESOLVED = ("first", "second")


@dataclass(frozen=True)
class OrderTuning:
    """Where the per-box bounds of c_H and zeta change model, and what ``"auto"`` picks.

    Half-widths are in the joint unit (rad or m) and count only the variables an expression
    depends on. Each value was chosen by the certified gap that c_H and zeta reach at equal
    work on the built-in UR5, ``ur5_robot.urdf`` (``erd:ur5``) and the Kinova; the figures,
    and the commands that re-measure them (``vimcert bounds --robot ur5 --order first
    --budget 30 --json``, and ``--order second``), are in ``docs/bounds-tuning.md``. The
    choices change how tight a certified side is at a given budget, never whether it holds.

    Attributes
    ----------
    wide
        Boxes wider than this get the first-order centred bound, narrower ones the
        first-order Taylor form with the second-order eigenvalue bound (on wide boxes the
        Taylor form's remainder is the larger).
    auto_order
        The order ``"auto"`` means per quantity (quantities not listed: first).
    quad_only
        With the second order: boxes narrower than this get the quadratic model's bound
        alone.
    quad_hold
        With the second order, on boxes wider than :attr:`quad_only`: the model holds
        variables wider than this as intervals.
    quad_both
        With the second order, on boxes wider than :attr:`quad_only`: take the smaller of
        the model's and the first-order bound (False: the first-order bound alone).
    quad_first
        With the second order: boxes wider than this get the first-order bound alone (the
        model would hold nearly every variable as an interval and cost a second bound).
    """

    wide: float
    auto_order: Mapping[str, str]
    quad_only: float
    quad_hold: float
    quad_both: bool
    quad_first: float


#: The tuning in use (see :class:`OrderTuning` for what was measured).
ORDER_TUNING = OrderTuning(
    wide=0.6,
    auto_order=MappingProxyType({"c_H": "first", "zeta": "second"}),
    quad_only=0.2,
    quad_hold=0.4,
    quad_both=True,
    quad_first=0.4,
)


def quadratises(enc: StackEnclosure) -> bool:
    """Whether ``enc`` offers second-order models (its class says so: ``quadratises = True``)."""
    return bool(getattr(enc, "quadratises", False))


def resolve_order(order: str, quantity: str, enc: StackEnclosure) -> str:
    """One of :data:`RESOLVED`: the model order ``order`` asks for on ``quantity``.

    The second-order models need an enclosure that :func:`quadratises`, else it is
    ``"first"``; ``"auto"`` is :attr:`OrderTuning.auto_order` of :data:`ORDER_TUNING`.
    """
    if order not in ORDERS:
        raise WorkspaceError(f"order must be one of {', '.join(ORDERS)}, not {order!r}")
    if order == "auto":
        order = ORDER_TUNING.auto_order.get(quantity, "first")
    return order if order != "first" and quadratises(enc) else "first"


def by_width(
    lo: Arr,
    hi: Arr,
    wide: Callable[[Arr, Arr], tuple[Arr, Arr]],
    narrow: Callable[[Arr, Arr], tuple[Arr, Arr]],
    relevant: NDArray[np.bool_] | None = None,
    wide_half: float | None = None,
) -> tuple[Arr, Arr]:
    """Apply ``wide`` to boxes wider than :attr:`OrderTuning.wide`, ``narrow`` to the rest.

    Both return ``(values, score)`` with a leading box axis; values may have more axes.
    Only the ``relevant`` variables (default: all) count for the width: one the
    expressions do not depend on is never split and must not keep a box "wide".
    ``wide_half`` overrides it (an enclosure may carry its own as ``wide``).
    """
    width = hi - lo if relevant is None else (hi - lo)[:, relevant]
    is_wide = (np.max(width, axis=1) if width.shape[1] else np.zeros(lo.shape[0])) > 2.0 * (
        ORDER_TUNING.wide if wide_half is None else wide_half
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
