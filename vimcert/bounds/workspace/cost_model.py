"""A static cost per box of each workspace quantity: counted operations, never a clock.

The workspace scheduler (:mod:`vimcert.bounds.workspace.schedule`) shares its budget in proportion
to each quantity's gap over its tolerance *per unit of work*, so a quantity whose boxes
are expensive (min eig H's congruence bound costs 15-25 times what max eig H's interval
bound does on the 6-DoF arms) does not take the time of the cheap ones. The work of a box
is estimated from the structure of the enclosure only (monomials, coefficients,
derivative blocks, graph instructions), so the shares, and with them every number, are
the same on every machine.

:func:`enclosure_ops` counts the operations of one box's enclosure (the enclosure's own
count where it has one: :attr:`TrigStackEnclosure.cost
<vimcert.bounds.trig.enclosure.TrigStackEnclosure.cost>`; for the congruence bound the
Taylor coefficients of ``X H X^T``: derivative blocks times monomials times entries).
:func:`quantity_cost` turns that count into reference microseconds per box by a fixed
part (the per-box linear algebra and bookkeeping of that kind of bound) and a part per
operation, constants of :data:`KINDS` fitted once to measured CPU times per box; only
their ratios between the quantities of one robot matter.

Examples
--------
>>> from vimcert.bounds.workspace.engines import H_enclosure, dH_enclosure
>>> from vimcert.dynamics import build_dynamics
>>> from vimcert.robot import load_robot
>>> dyn = build_dynamics(load_robot("ur5"))
>>> round(quantity_cost("H_eig_min", H_enclosure(dyn, 1.0)) / quantity_cost("H_eig_max", H_enclosure(dyn, -1.0)))
15
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["KINDS", "enclosure_ops", "quantity_cost"]

#: ``kind -> (fixed, per operation)`` in reference microseconds per box, fitted to the CPU
#: time per box of each kind of bound on the built-in UR5, erd:ur5 and erd:kinova (compiled
#: kernel). The fixed part is there because every bound has a per-box cost of its own
#: (eigenvalues of the centre, the ladder of interval Choleskys) that does not grow with the
#: polynomial. The figures, and the command that re-measures them, are in
#: ``docs/bounds-tuning.md``.
KINDS: dict[str, tuple[float, float]] = {
    "interval": (48.0, 1e-3),
    "first": (62.0, 1.5e-3),
    "second": (135.0, 1e-3),
    "congruence": (680.0, 7e-4),
}


def _graph_ops(enc: Any) -> float:
    """Interval replay of a CasADi graph: its instructions, for the value and the Jacobian."""
    centred = getattr(enc, "_enc", None)
    fn = getattr(centred, "_fn", None)
    n_instr = float(fn.n_instructions()) if fn is not None else 1.0
    return n_instr * (1.0 + float(getattr(enc, "n", 1)))


def _congruence_ops(bound: Any) -> float:
    """The congruence bound of one box: the Taylor coefficients of ``X H X^T`` (derivative
    blocks times monomials times upper-triangle entries)."""
    nv = int(sum(bool(r) for r in bound.relevant))
    blocks = math.comb(nv + int(bound.order), int(bound.order))
    t = bound.k * (bound.k + 1) // 2
    return float(blocks) * float(bound.poly.size) * float(t)


def enclosure_ops(enc: Any) -> float:
    """Counted operations of one box's enclosure (value, Jacobian and models).

    Parameters
    ----------
    enc
        A stack enclosure of :mod:`vimcert.bounds.workspace.engines`: trig, hybrid (its trig part
        bounds the wide boxes, where the work is), congruence or graph.

    Returns
    -------
    float
        A positive operation count.
    """
    bound = getattr(enc, "bound", None)
    if bound is not None and hasattr(bound, "poly"):  # CongruenceEnclosure
        return _congruence_ops(bound)
    trig = getattr(enc, "trig", None)
    if trig is not None:  # HybridStackEnclosure
        return enclosure_ops(trig)
    cost = getattr(enc, "cost", None)
    if isinstance(cost, int | float):
        return max(float(cost), 1.0)
    return max(_graph_ops(enc), 1.0)


def quantity_cost(name: str, enc: Any, order: str = "first") -> float:
    """Reference microseconds per box of the quantity ``name`` bounded with ``enc``.

    Parameters
    ----------
    name
        ``"c_H"``, ``"zeta"``, ``"H_eig_min"`` or ``"H_eig_max"``.
    enc
        Its enclosure.
    order
        ``"first"`` or ``"second"``: the model order of c_H and zeta.

    Returns
    -------
    float
        ``fixed + per_op * enclosure_ops(enc)`` with the constants of :data:`KINDS`.
    """
    if name in ("c_H", "zeta"):
        kind = "second" if order == "second" else "first"
    else:
        kind = "congruence" if hasattr(getattr(enc, "bound", None), "poly") else "interval"
    fixed, per_op = KINDS[kind]
    return fixed + per_op * enclosure_ops(enc)
