"""The steps every parametric-resonance falsification search shares.

A search (:func:`vimcert.refute.refute_theorem` on a scalar system,
:func:`vimcert.refute.refute_on_robot` on an arm, :func:`vimcert.crosscheck.divergence.search_divergence`
inside a gains file's assumptions) runs the same four steps, and each step has one
implementation here or in :mod:`vimcert.refute.floquet`:

1. a candidate grid of excitation frequencies around the natural frequencies, the amplitude
   pushed just inside the rate bound (:data:`NATURAL_FREQUENCY_SCALES`, :data:`DETUNING_RATIOS`,
   :func:`pushed_amplitude`);
2. a Floquet sweep ranking the candidates by growth per period (:mod:`vimcert.refute.floquet`,
   :func:`log_growth`);
3. a time-domain re-check of the best candidate long enough for the predicted growth
   (:func:`periods_to_reach`), rerun at half the step (:func:`dt_check`,
   :func:`time_domain_shortfalls`);
4. the verdict's reasons: every hypothesis margin sampled along the run must be >= 0
   (:func:`violated`).

Each caller keeps its own candidate family and its own time-domain model (constant inertia,
the arm's full inertia, the gains file's closed loop), so their numbers stay their own.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from vimcert.errors import InputError

__all__ = [
    "AMPLITUDE_SAFETY",
    "DETUNING_RATIOS",
    "DT_TOLERANCE",
    "NATURAL_FREQUENCY_SCALES",
    "check_damping",
    "dt_check",
    "log_growth",
    "periods_to_reach",
    "pushed_amplitude",
    "time_domain_shortfalls",
    "violated",
]

#: Fraction of the largest admissible amplitude used, so (12) holds with a positive margin.
AMPLITUDE_SAFETY = 1.0 - 1e-3
#: Halving dt may change the growth factor by less than this (relative).
DT_TOLERANCE = 0.01
#: Natural frequencies swept, in units of the rate bound ``c`` of (12) (rad/s).
NATURAL_FREQUENCY_SCALES = np.array([0.25, 0.5, 1.0, 2.0])
#: Excitation half-frequency over natural frequency: the principal resonance tongue and around.
DETUNING_RATIOS = np.linspace(0.5, 1.3, 33)


def check_damping(damping: float) -> None:
    """Reject a damping (``--damping``) that is not a finite number > 0."""
    if not (math.isfinite(damping) and damping > 0):
        raise InputError(f"--damping must be a finite number > 0, got {damping}")


def pushed_amplitude(c: float, w: np.ndarray) -> np.ndarray:
    """The amplitude ``a`` at :data:`AMPLITUDE_SAFETY` of (12)'s limit ``c / sqrt(c^2 + 4 w^2)``.

    Examples
    --------
    >>> float(pushed_amplitude(1.0, np.array([0.0]))[0])
    0.999
    """
    return AMPLITUDE_SAFETY * c / np.sqrt(c * c + 4.0 * w * w)


def log_growth(mu: np.ndarray) -> np.ndarray:
    """Growth per period, ``log mu``, of Floquet multipliers; ``-inf`` where ``mu`` is not finite."""
    return np.where(np.isfinite(mu), np.log(np.maximum(np.nan_to_num(mu), 1e-300)), -np.inf)


def periods_to_reach(target_growth: float, growth_per_period: float, max_periods: int) -> int:
    """Periods for the predicted growth to reach the target, plus a margin of 20 %.

    At least 2 periods and at most ``max_periods`` (the budget).
    """
    periods = math.ceil(1.2 * math.log(target_growth) / growth_per_period) + 1
    return min(max(periods, 2), max_periods)


def dt_check(dt: float, coarse: float, dt_half: float, fine: float) -> dict[str, Any]:
    """The step-halving evidence: both growth factors and their relative change.

    Examples
    --------
    >>> dt_check(0.1, 100.0, 0.05, 100.5)["ok"]
    True
    """
    rel = abs(fine - coarse) / max(fine, 1e-300)
    return {
        "dt": dt,
        "growth_factor": coarse,
        "dt_half": dt_half,
        "growth_factor_half": fine,
        "rel_change": rel,
        "tolerance": DT_TOLERANCE,
        "ok": rel < DT_TOLERANCE,
    }


def time_domain_shortfalls(growth: float, target_growth: float, rel: float) -> list[str]:
    """Why a re-checked run is no evidence of divergence: too little growth, or dt-sensitive.

    Examples
    --------
    >>> time_domain_shortfalls(5.0, 10.0, 0.02)
    ['growth factor 5 below 10', 'halving dt changed the growth factor by 2.00%']
    >>> time_domain_shortfalls(50.0, 10.0, 0.001)
    []
    """
    reasons = []
    if not growth >= target_growth:
        reasons.append(f"growth factor {growth:.4g} below {target_growth:.4g}")
    if not rel < DT_TOLERANCE:
        reasons.append(f"halving dt changed the growth factor by {rel:.2%}")
    return reasons


def violated(margins: dict[str, float]) -> list[str]:
    """Names of the hypotheses whose margin is not >= 0 (NaN counts as violated), in order.

    Examples
    --------
    >>> violated({"cond12": 0.1, "cond13": -1e-9, "H_spd": float("nan")})
    ['cond13', 'H_spd']
    """
    return [k for k, v in margins.items() if not v >= 0]
