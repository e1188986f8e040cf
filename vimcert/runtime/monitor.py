"""``StateMonitor``: is the measured state inside the region the certificate covers?

The certificate is proved on the joint box and the speed box; for ``iss`` its guarantees
hold inside the ball ``|x| <= R`` around the set point, ``x = (q - q_d, qdot)``
(:mod:`vimcert.runtime.assumptions`); for ``iss-weighted`` inside the sublevel set
``V(x) <= rho`` of its Lyapunov function, an ellipsoid for each q
(:mod:`vimcert.runtime.region`). A state outside any of them is outside what was proved: the monitor names which and by how much, so the controller can react (stop,
lower the speed, fall back to a constant stiffness).

Examples
--------
>>> from pathlib import Path
>>> m = StateMonitor.from_gains(Path(__file__).parents[2] / "examples" / "park-choi-2link.yaml")
>>> m.check([0.1, 0.2], [0.5, -0.5]).inside
True
>>> r = m.check([0.1, 0.2], [0.5, -2.5])
>>> r.inside, r.violations
(False, ['speed box: joint 2 |qdot| = 2.5 > vmax 2 rad/s'])
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from vimcert.design.gainsfile import load_gains
from vimcert.runtime.assumptions import Assumptions, read_assumptions
from vimcert.runtime.region import WeightedRegionCheck, weighted_region_check

__all__ = ["MonitorReport", "StateMonitor"]


@dataclass(frozen=True)
class MonitorReport:
    """One check.

    Attributes
    ----------
    inside
        Every region contains the state.
    violations
        One line per region left (joint, value and bound, with units).
    joint_margin, speed_margin
        Smallest distance to the joint box [rad] and the speed box [rad/s] (< 0: outside).
    iss_margin
        ``R - |x|`` (< 0: outside the ``iss`` ball), or None.
    weighted_margin
        ``rho - V(x)`` [J] (< 0: outside the ``iss-weighted`` region; with ``K_hi`` in V
        unless the applied K was given), or None.
    """

    inside: bool
    violations: list[str] = field(default_factory=list)
    joint_margin: float = 0.0
    speed_margin: float = 0.0
    iss_margin: float | None = None
    weighted_margin: float | None = None


@dataclass(frozen=True)
class StateMonitor:
    """Checks measured states against a certificate's region.

    Attributes
    ----------
    assumptions
        The certificate's assumptions.
    weighted
        The ``iss-weighted`` region's check, or None (another condition, or no recorded
        region).
    """

    assumptions: Assumptions
    weighted: WeightedRegionCheck | None = None

    @classmethod
    def from_gains(cls, path: str | os.PathLike[str]) -> StateMonitor:
        """The monitor of a gains file (validated, never executed)."""
        return cls(read_assumptions(path), weighted_region_check(load_gains(path)))

    def check(
        self,
        q: np.ndarray | list[float],
        qdot: np.ndarray | list[float],
        K: np.ndarray | None = None,
    ) -> MonitorReport:
        """Check one measured state (a non-finite measurement is outside everything).

        Parameters
        ----------
        q, qdot
            Joint positions [rad] and speeds [rad/s].
        K
            The stiffness applied now [N m/rad] (``iss-weighted`` only: makes the region
            check exact; without it the check uses ``K_hi`` and is conservative).
        """
        a = self.assumptions
        q = np.asarray(q, dtype=float).reshape(-1)
        v = np.asarray(qdot, dtype=float).reshape(-1)
        if q.size != a.n or v.size != a.n:
            raise ValueError(f"q and qdot need {a.n} entries, got {q.size} and {v.size}")
        bad: list[str] = []
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            w_bad = None if self.weighted is None else -np.inf
            return MonitorReport(
                False, ["measurement: not finite"], -np.inf, -np.inf, -np.inf, w_bad
            )
        joint = np.minimum(q - a.q_min, a.q_max - q)
        speed = a.vmax - np.abs(v)
        for i in np.flatnonzero(joint < 0):
            bound = a.q_min[i] if q[i] < a.q_min[i] else a.q_max[i]
            side = "<" if q[i] < a.q_min[i] else ">"
            bad.append(f"joint box: joint {i + 1} q = {q[i]:.6g} {side} {bound:.6g} rad")
        for i in np.flatnonzero(speed < 0):
            bad.append(
                f"speed box: joint {i + 1} |qdot| = {abs(v[i]):.6g} > vmax {a.vmax[i]:.6g} rad/s"
            )
        iss_margin = None
        if a.iss_radius is not None and a.q_d is not None:
            norm = float(np.sqrt(np.sum((q - a.q_d) ** 2) + np.sum(v**2)))
            iss_margin = a.iss_radius - norm
            if iss_margin < 0:
                bad.append(f"iss region: |x| = {norm:.6g} > R = {a.iss_radius:.6g} (rad, rad/s)")
        weighted_margin = None
        if self.weighted is not None:
            energy = self.weighted.energy(q, v, K)
            weighted_margin = self.weighted.rho - energy
            if not weighted_margin >= 0:
                bad.append(
                    f"iss-weighted region: V = {energy:.6g} J > rho = {self.weighted.rho:.6g} J"
                )
        return MonitorReport(
            not bad, bad, float(joint.min()), float(speed.min()), iss_margin, weighted_margin
        )
