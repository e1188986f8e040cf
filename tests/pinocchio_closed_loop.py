"""An independent closed-loop simulation of a certified iss-weighted design (Pinocchio ABA).

The certificate's closed loop is ``H(q) e'' + C(q, qdot) qdot + D e' + K e = d`` with
gravity compensated and ``q_d`` constant (``e' = qdot``): here Pinocchio's ABA with gravity
off and ``tau = -K_lo e - D qdot + d(t)``, RK4 in the joint coordinates (continuous joints
through ``(cos, sin)``). Nothing of vimcert's simulator is used. A certified region promises,
for ``sup_t |d(t)|_2 < d_max`` and ``|x(0)| <= x0_max``: ``q`` stays in the joint box and
``|qdot_i| <= vmax_i`` (for every joint H depends on), and
``|x(t)| <= overshoot e^{-decay t} |x(0)| + gamma sup |d|``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tests.random_urdf import pin_q

__all__ = ["Run", "simulate"]


@dataclass(frozen=True)
class Run:
    """The worst figures of one run: ratio of |x| to the ISS bound, box and speed excess."""

    bound_ratio: float
    box_excess: float
    speed_excess: float


def simulate(
    model: pin.Model,
    K: np.ndarray,
    D: np.ndarray,
    q_d: np.ndarray,
    x0: np.ndarray,
    disturbance: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
    region: dict[str, float],
    box: tuple[np.ndarray, np.ndarray, np.ndarray],
    active: np.ndarray,
    *,
    t_end: float,
    dt: float,
) -> Run:
    """Integrate and compare with the certified region (``box`` = (q_min, q_max, vmax))."""
    model = pin.Model(model)
    model.gravity.setZero()
    data = model.createData()
    names = tuple(model.names[j] for j in range(1, model.njoints))
    n = len(names)

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, v = x[:n], x[n:]
        tau = -K @ (q - q_d) - D @ v + disturbance(t, q - q_d, v)
        return np.concatenate([v, pin.aba(model, data, pin_q(model, names, q), v, tau)])

    x = np.concatenate([q_d + x0[:n], x0[n:]])
    lo, hi, vmax = box
    x0n = float(np.linalg.norm(x0))
    worst = Run(0.0, -np.inf, -np.inf)
    sup_d = 0.0
    t = 0.0
    while t < t_end:
        d_now = disturbance(t, x[:n] - q_d, x[n:])
        sup_d = max(sup_d, float(np.linalg.norm(d_now)))
        err = np.concatenate([x[:n] - q_d, x[n:]])
        bound = region["overshoot"] * np.exp(-region["decay_rate"] * t) * x0n
        bound += region["gamma"] * sup_d
        box_ex = np.max(np.where(active, np.maximum(x[:n] - hi, lo - x[:n]), -np.inf))
        spd_ex = np.max(np.where(active, np.abs(x[n:]) - vmax, -np.inf))
        worst = Run(
            max(worst.bound_ratio, float(np.linalg.norm(err)) / bound if bound > 0 else np.inf),
            max(worst.box_excess, float(box_ex)),
            max(worst.speed_excess, float(spd_ex)),
        )
        k1 = rhs(t, x)
        k2 = rhs(t + dt / 2, x + dt / 2 * k1)
        k3 = rhs(t + dt / 2, x + dt / 2 * k2)
        k4 = rhs(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
    return worst
