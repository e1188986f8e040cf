"""The usual alternative: a passivity energy tank that gates the variable part of the stiffness.

The formulation is that of F. Ferraguti, C. Secchi and C. Fantuzzi, "A tank-based approach
to impedance control with variable stiffness", IEEE ICRA 2013, written in joint space
(``e = q - q_d``, a constant set point so ``e' = qdot``). The stiffness is split as
``K(t) = K_c + K_v(t)``, with ``K_c`` constant (here the envelope's ``K_lo``). The loop
``H e'' + D e' + K_c e - w x_t = d`` is passive with storage
``1/2 e'^T H e' + 1/2 e^T K_c e`` when ``w = 0``; the variable part enters through a tank
with state ``x_t`` and energy ``T = x_t^2 / 2``:

    x_t' = (sigma / x_t) e'^T D e' - w^T e',      w = -K_v e / x_t  if T >= T_min, else 0,

so that the robot sees ``K_c + K_v`` and ``T' = sigma e'^T D e' + e'^T K_v e`` while the
tank is active: it stores (a share ``sigma`` of) the energy the damping dissipates and pays
for the power the variable spring injects. ``sigma = 1`` while ``T <= T_max`` (else 0, which
bounds the stored energy). When ``T`` falls to ``T_min`` the variable part is switched off,
``K = K_c``, until dissipation refills the tank. Robot and tank together are then passive,
whatever ``K_v(t)`` is asked for.

Here it runs at the control rate: each period the request is symmetrised (the formulation
assumes a symmetric stiffness), ``K_v = sym(R) - K_c`` is applied if the tank holds more than
``T_min``, and ``T`` is advanced over the period with the measured ``e, e'`` (explicit Euler;
the energy is clamped at 0). The tank keeps passivity; it does not keep K inside an envelope
or its rate below ``2 mu K``: those are the certificate's hypotheses, which
:func:`vimcert.runtime.compare.compare_filters` counts for both filters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["EnergyTank"]


@dataclass
class EnergyTank:
    """The energy-tank stiffness filter (module docstring).

    Attributes
    ----------
    K_c
        The constant part of the stiffness [N m/rad].
    D
        The damping whose dissipation fills the tank [N m s/rad].
    T
        The tank's energy [J] (its initial value when constructed).
    T_min, T_max
        Switch-off level and cap of the tank [J].
    K
        The stiffness applied last.
    """

    K_c: np.ndarray
    D: np.ndarray
    T: float = 1.0
    T_min: float = 0.01
    T_max: float = 2.0
    K: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    last_status: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.K.size == 0:
            self.K = np.array(self.K_c, dtype=float)

    def step(
        self, K_requested: np.ndarray, dt: float, e: np.ndarray, edot: np.ndarray
    ) -> np.ndarray:
        """The stiffness for the next period, and the tank advanced over it.

        Parameters
        ----------
        K_requested
            The request (non-finite requests hold the previous K).
        dt
            The period [s].
        e, edot
            The measured error [rad] and its rate [rad/s] at the start of the period.
        """
        R = np.asarray(K_requested, dtype=float)
        if not np.all(np.isfinite(R)):
            self.last_status = ["held: request"]
            return self.K.copy()
        K_v = 0.5 * (R + R.T) - self.K_c
        active = self.T_min <= self.T
        if not active:
            K_v = np.zeros_like(K_v)
        sigma = 1.0 if self.T_max >= self.T else 0.0
        power = sigma * float(edot @ self.D @ edot) + float(edot @ K_v @ e)
        self.T = max(0.0, self.T + dt * power)
        self.K = self.K_c + K_v
        self.last_status = [] if active else ["tank empty"]
        return self.K.copy()
