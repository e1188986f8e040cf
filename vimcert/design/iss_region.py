"""The region, gain and decay rate the plain ``iss`` certificate guarantees, with units.

``design`` states them with a certified ``iss`` design and ``verify`` restates them from the
gains it reads, through this one function on the same work (each of its two certified
bounds, ``lambda_max H`` over the joint box and ``lambda_min P``, bounds at most ``boxes``
boxes), so both print the same numbers. The formulas are :func:`vimcert.conditions.iss_gain`'s
(docs/certificate.md): ``p1 <= lambda_min P`` (at least the certified margin c),
``p2 >= lambda_max P``, the error ball of radius R about ``q_d`` inside the joint box and
the speed box.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vimcert.conditions import Gains, IssGain, iss_gain, region_radius
from vimcert.conditions.enclosure import BoxCounter, box_allowance, certify_family
from vimcert.design.context import Context, H_eig_max
from vimcert.io import to_jsonable

__all__ = ["ISS_UNITS", "iss_region", "iss_region_dict"]

#: Units of :class:`vimcert.conditions.IssGain`'s numbers (prismatic joints: m for rad).
ISS_UNITS = {
    "gamma": "(rad, rad/s) per N m",
    "p1": "mixed (N m/rad, kg m^2)",
    "p2": "mixed (N m/rad, kg m^2)",
    "decay_rate": "1/s",
    "radius": "rad, rad/s",
    "d_max": "N m",
    "x0_max": "rad, rad/s",
    "q_d": "rad",
}


def iss_region(
    condition: Any,
    gains: Gains,
    ctx: Context,
    *,
    tol: float,
    boxes: int,
    budget_s: float,
    charge: BoxCounter | None = None,
    q_d: Any = None,
) -> tuple[IssGain, list[str]]:
    """The ISS gain and region of certified ``iss`` gains, and notes on what is not rigorous.

    Parameters
    ----------
    condition
        The prepared ``iss`` condition.
    gains
        Gains whose certificate holds (``eps`` and the margin ``c`` set).
    ctx
        Robot, dynamics and workspace.
    tol, boxes, budget_s
        Enclosure tolerance, the work of each of the two bounds [boxes] and the clock guard.
    charge
        A budget the boxes are charged to as well (a design's), or None.
    q_d
        The set point (default the box centre).

    Examples
    --------
    >>> from vimcert.design.check import prepared_condition
    >>> from vimcert.design.context import load_context
    >>> ctx = load_context("planar2")
    >>> cond = prepared_condition("iss", ctx, tol=1e-3, budget_s=10.0)
    >>> g = Gains(K0=np.diag([180.0, 120.0]), D=np.diag([2.0, 1.0]), eps=0.002, margin=0.01)
    >>> gain, notes = iss_region(cond, g, ctx, tol=1e-3, boxes=2000, budget_s=10.0)
    >>> gain.p1 >= 0.01 and gain.d_max > 0 and notes == []
    True
    """
    notes: list[str] = []
    with box_allowance(BoxCounter(boxes, parent=charge)):
        h_max, h_cert = H_eig_max(ctx, tol=tol, budget_s=budget_s)
    p2 = condition.p_upper(gains, h_max)
    # P >= c I is certified; a tighter certified lambda_min(P) only improves the gain
    p_member = condition.members(gains, ctx.dyn, ctx.ws)[:1]
    with box_allowance(BoxCounter(boxes, parent=charge)):
        p1_res = certify_family(
            p_member, ctx.ws.q_min, ctx.ws.q_max, None, tol=tol, budget_s=budget_s
        )
    p1 = max(gains.margin, p1_res.lower) if p1_res.certified else gains.margin
    centre = 0.5 * (ctx.ws.q_min + ctx.ws.q_max)
    q_d = centre if q_d is None else np.asarray(q_d, dtype=float)
    radius = region_radius(ctx.ws.q_min, ctx.ws.q_max, ctx.ws.v_max, q_d)
    if not h_cert:
        notes.append("lambda_max(H) bound not certified: the ISS gain is not rigorous")
    return iss_gain(p1, p2, gains.margin, float(gains.eps or 0.0), radius, q_d), notes


def iss_region_dict(gain: IssGain) -> dict[str, Any]:
    """The JSON form: the numbers, the per-joint gains and their ``units``.

    The plain certificate bounds the Euclidean ``|x|`` only, so each joint's position and
    speed are bounded by the same ``gamma`` (``|x_i| <= |x|``): rigorous, not tightened.
    """
    n = len(gain.q_d)
    joints = {"gamma_position": [gain.gamma] * n, "gamma_speed": [gain.gamma] * n}
    units = {
        **ISS_UNITS,
        "gamma_position": "rad per N m (per joint)",
        "gamma_speed": "rad/s per N m (per joint)",
    }
    return to_jsonable({**gain.to_dict(), **joints, "units": units})
