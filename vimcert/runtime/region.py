"""The ``iss-weighted`` certificate's region, evaluated at a measured state.

The weighted certificate (:mod:`vimcert.conditions.iss_weighted`, steps 3-4) proves that the
sublevel set ``{V <= rho}`` of its Lyapunov function lies in the operating region and is
invariant while ``|d| < d_max``, with

* ``V(x) = 1/2 x^T P x``, ``x = (e, e') = (q - q_d, qdot)``,
  ``P = [[K + eps D, eps H(q)], [eps H(q), H(q)]]`` (for each q an ellipsoid in x);
* ``rho = c_P r_W^2 / 2``, ``c_P`` = :data:`vimcert.conditions.weighted_region.C_P` and
  ``r_W^2`` the squared energy radius the design recorded in the gains file's ``region``
  block (``r_w2`` [J], with its set point ``q_d``).

P grows with K (``P(K) - P(K') = diag(K - K', 0)``), so ``V(K) <= V(K_hi)`` for every
admissible K: without the applied stiffness the check uses ``K_hi`` and a state it calls
inside is inside whatever K the filter applies; with it (``K=``) the check is exact. ``H(q)``
comes from the robot's dynamics (:func:`vimcert.dynamics.build_dynamics`). Like ``d_max``,
``r_w2`` is a report key the file records and ``vimcert verify`` re-proves; it is read here
as recorded (validated finite and positive), not proved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from vimcert.conditions.weighted_region import C_P
from vimcert.design.gainsfile import GainsFile
from vimcert.errors import GainsError

__all__ = ["WeightedRegionCheck", "weighted_region_check"]


@dataclass(frozen=True)
class WeightedRegionCheck:
    """``V(x) <= rho`` for the ``iss-weighted`` region (module docstring).

    Attributes
    ----------
    q_d
        The set point [rad].
    rho
        The level ``c_P r_W^2 / 2`` [J].
    eps
        The cross-term weight [1/s].
    D
        Damping [N m s/rad].
    K_hi
        The envelope's upper end [N m/rad] (used when the applied K is not given).
    mass
        ``q -> H(q)`` [kg m^2], the robot's inertia matrix.
    """

    q_d: np.ndarray
    rho: float
    eps: float
    D: np.ndarray
    K_hi: np.ndarray
    mass: Any

    def energy(self, q: np.ndarray, qdot: np.ndarray, K: np.ndarray | None = None) -> float:
        """``V(x)`` [J] at the state, with ``K`` (default ``K_hi``, an upper bound)."""
        H = np.asarray(self.mass(q), dtype=float)
        Km = self.K_hi if K is None else 0.5 * (np.asarray(K, float) + np.asarray(K, float).T)
        e = q - self.q_d
        top = float(e @ (Km + self.eps * self.D) @ e)
        return 0.5 * (top + 2.0 * self.eps * float(e @ H @ qdot) + float(qdot @ H @ qdot))


def _recorded_region(gf: GainsFile, n: int) -> tuple[float, np.ndarray] | None:
    block = gf.report.get("region")
    if not isinstance(block, dict) or "r_w2" not in block:
        return None
    r_w2 = block["r_w2"]
    if (
        isinstance(r_w2, bool)
        or not isinstance(r_w2, int | float)
        or not (math.isfinite(float(r_w2)) and float(r_w2) > 0.0)
    ):
        raise GainsError(f"region.r_w2: {r_w2!r} is not a finite positive number")
    raw = block.get("q_d", gf.q_d)
    try:
        q_d = np.asarray(raw, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise GainsError(f"region.q_d: {raw!r} is not a list of {n} numbers") from exc
    if q_d.size != n or not np.all(np.isfinite(q_d)):
        raise GainsError(f"region.q_d: {raw!r} is not a list of {n} finite numbers")
    return float(r_w2), q_d


def weighted_region_check(gf: GainsFile) -> WeightedRegionCheck | None:
    """The region check of a loaded ``iss-weighted`` gains file, or None.

    None when the file does not claim ``iss-weighted`` or records no ``region`` (a file
    that was not designed by vimcert); then only the boxes are monitored.

    Raises
    ------
    GainsError
        The ``region`` block is malformed, or the condition's ``eps`` is missing.
    """
    if "iss-weighted" not in gf.conditions:
        return None
    g = gf.gains
    n = int(g.K0.shape[0])
    found = _recorded_region(gf, n)
    if found is None:
        return None
    if g.eps is None:
        raise GainsError("iss-weighted gains need eps for the region check")
    from vimcert.dynamics import build_dynamics
    from vimcert.robot import load_robot

    record = gf.selection
    robot = load_robot(gf.robot, gf.urdf, select=None if record is None else record.selection())
    dyn = build_dynamics(robot)

    def mass(q: np.ndarray) -> np.ndarray:
        return np.asarray(dyn.H_fn(q), dtype=float)

    r_w2, q_d = found
    return WeightedRegionCheck(
        q_d=q_d,
        rho=0.5 * C_P * r_w2,
        eps=float(g.eps),
        D=np.asarray(g.D, dtype=float),
        K_hi=np.asarray(g.k_hi, dtype=float),
        mass=mass,
    )
