"""Certified inertia bounds for the per-joint speed bounds (:func:`.kinetic_speed.kinetic_speed_gains`).

The speed bound of joint ``i`` goes through the kinetic energy: ``2T = e'^T H(q) e'`` is
bounded over the set where ``Tdot >= 0`` is possible, then ``|e'_i|^2 <= 2T (H(q)^-1)_ii``.
The region's own bounds (``lambda_max H <= h_max``, effective inertias at 0.8 of their sampled
minimum) are what the operating region needs; two sharper ones serve the speeds:

* a matrix upper bound ``H(q) <= H_up`` over the joint box (Loewner order): with damping
  ``D`` the kinetic energy on the set is then measured by ``D^-1/2 H_up D^-1/2`` instead of
  ``h_max / lambda_min(D)`` (a heavy first link and a light second one: the energy the heavy
  link carries is no longer charged to the light one's damping);
* ``(H(q)^-1)_ii <= hinv_i`` with ``1 / hinv_i`` at :data:`T_FRACTION` of the sampled
  effective inertia (``H >= t_i e_i e_i^T``), instead of 0.8 of it.

``H_up`` is the Gershgorin bound of the sampled entry ranges: with ``H_c`` their midpoints
and ``R`` their radii, ``H - H_c <= diag(sum_j R_ij)`` whenever every entry is within its
range; the ranges are widened by :data:`WIDEN` of their width (samples miss the extremes)
and the bound is then proved over the box like the region's (``lambda_min(S (H_up - H) S)
>= 0``, the branch and bound of :func:`vimcert.conditions.enclosure.certify_family`). A
bound not proved within its box cap is None, and the speed bound falls back to the region's.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from vimcert.conditions.affine_family import affine_form
from vimcert.conditions.enclosure import FamilyMember, member_function
from vimcert.conditions.rounding import exact

__all__ = [
    "T_FRACTION",
    "WIDEN",
    "SpeedInertia",
    "certify_speed_inertia",
    "matrix_member",
    "upper_candidate",
]

#: Fraction of the sampled effective inertia ``1 / max (H^-1)_ii`` that is proved.
T_FRACTION = 0.97
#: Widening of the sampled entry ranges of ``H`` (fraction of each range's width), plus
#: the same fraction of the largest diagonal entry on the diagonal.
WIDEN = 0.03


@dataclass(frozen=True)
class SpeedInertia:
    """The certified bounds (None where not proved).

    Attributes
    ----------
    h_upper
        ``H(q) <= h_upper`` over the joint box [kg m^2].
    hinv
        ``(H(q)^-1)_ii <= hinv_i`` over the joint box [1/(kg m^2)].
    """

    h_upper: np.ndarray | None
    hinv: np.ndarray | None


def upper_candidate(samples: np.ndarray) -> np.ndarray:
    """A matrix above every sampled ``H`` (and, widened, above their neighbours).

    Examples
    --------
    >>> hs = np.array([[[1.0, 0.5], [0.5, 0.25]], [[0.5, 0.0], [0.0, 0.25]]])
    >>> up = upper_candidate(hs)
    >>> bool(all(np.linalg.eigvalsh(up - h)[0] > 0 for h in hs))
    True
    """
    hs = 0.5 * (samples + np.swapaxes(samples, 1, 2))
    lo, hi = hs.min(axis=0), hs.max(axis=0)
    pad = WIDEN * (hi - lo)
    lo, hi = lo - pad, hi + pad
    centre, radius = 0.5 * (lo + hi), 0.5 * (hi - lo)
    top = float(np.max(np.diag(hi)))
    return np.asarray(centre + np.diag(radius.sum(axis=1) + WIDEN * top), dtype=float)


def matrix_member(
    dyn: Any, scale: np.ndarray, m: np.ndarray, sign: float, label: str
) -> FamilyMember:
    """``sign (H - M)`` congruent by ``S``: ``lambda_min >= 0`` proves ``H >= M`` (``sign = 1``)
    or ``H <= M`` (``sign = -1``) over the box, with its exact affine form."""
    n = dyn.n
    ss = np.outer(scale, scale)
    ss_x, m_x = exact(ss), exact(m)

    def build(H: Any, _Hdot: Any) -> Any:
        return ss_x * (H - m_x) if sign > 0 else ss_x * (m_x - H)

    diff = dyn.H_expr - ca.DM(m) if sign > 0 else ca.DM(m) - dyn.H_expr
    expr = ca.times(diff, ca.DM(ss))
    return FamilyMember(
        member_function("inertia", dyn.q, expr), np.zeros(n), label, affine=affine_form(build, n)
    )


def certify_speed_inertia(
    dyn: Any,
    samples: np.ndarray,
    scale: np.ndarray,
    check: Callable[[list[FamilyMember]], bool],
) -> SpeedInertia:
    """Prove :func:`upper_candidate` of ``samples`` and ``hinv`` at :data:`T_FRACTION`.

    Parameters
    ----------
    dyn
        The robot's dynamics (``H_expr``, ``q``, ``n``).
    samples
        ``H`` at sampled configurations of the box, ``(m, n, n)``.
    scale
        The congruence ``S`` (powers of two, :func:`.weighted_region.dyadic_scale`).
    check
        Proves that every member's ``lambda_min >= 0`` over the box (within its box cap).
    """
    n = dyn.n
    hs = 0.5 * (samples + np.swapaxes(samples, 1, 2))
    up = upper_candidate(hs)
    h_upper = up if check([matrix_member(dyn, scale, up, -1.0, "S (H_up - H) S")]) else None
    t_min = np.min(1.0 / np.einsum("mii->mi", np.linalg.inv(hs)), axis=0)
    hinv: np.ndarray | None = None
    if np.all(t_min > 0):
        t = T_FRACTION * t_min
        members = [
            matrix_member(
                dyn, scale, t[i] * np.diag(np.eye(n)[i]), 1.0, f"S (H - t e_{i + 1} e_{i + 1}^T) S"
            )
            for i in range(n)
        ]
        if check(members):
            hinv = np.nextafter(1.0 / t, np.inf)  # (H^-1)_ii <= 1/t exactly; round up
    return SpeedInertia(h_upper=h_upper, hinv=hinv)
