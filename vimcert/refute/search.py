"""Search Park–Choi Theorem 2's hypotheses for a closed loop that diverges with d = 0.

The search (n = 1) uses parametric excitation, ``K(t) = K0 (1 + a cos(2 w t + phi))``, with the
amplitude pushed to ``(1 - 1e-3) a_max(alpha, w)`` (see :mod:`vimcert.refute.schedules`) so that
(12) holds with a strictly positive analytic margin. The free choices are the inertia ``h`` and
the natural frequency ``w0 = sqrt(K0 / h)``: the hypotheses are not scale invariant, so for a
user's damping ``D`` the search picks ``h`` large enough that the damping loss ``D / (2 h)``
per unit time stays below the pumping gain allowed by (12), then sweeps ``w`` around the
resonance ``w0``. Candidates are ranked by their Floquet multiplier (growth per period);
the best is then re-checked in the time domain at ``dt`` and ``dt / 2``.

A candidate is reported ``refuted`` only when every hypothesis margin is >= 0 (sampled at every
step and analytic for the closed-form schedule), the Floquet multiplier exceeds 1 (so growth
is unbounded, not transient), the simulated growth factor reaches the target, and halving
``dt`` changes it by less than 1 %. Otherwise the verdict is ``not refuted`` (never "verified").
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vimcert.conditions.blocks import paper_eq13_lower_matrix
from vimcert.progress import ProgressFn, report_progress
from vimcert.refute.floquet import mathieu_multipliers
from vimcert.refute.resonance import (
    DETUNING_RATIOS,
    NATURAL_FREQUENCY_SCALES,
    check_damping,
    dt_check,
    log_growth,
    periods_to_reach,
    pushed_amplitude,
    time_domain_shortfalls,
    violated,
)
from vimcert.refute.scalar import simulate_scalar
from vimcert.refute.schedules import ParametricSchedule, rate_coefficient
from vimcert.refute.theorems import get_theorem

__all__ = ["RefutationResult", "not_refuted", "refute_theorem", "verify_scalar_counterexample"]


@dataclass(frozen=True)
class RefutationResult:
    """Outcome of a falsification search.

    Attributes
    ----------
    verdict
        ``"refuted"`` or ``"not refuted"``.
    theorem
        The theorem's name.
    system
        The closed loop found (n, H, D, alpha, e0).
    schedule
        The stiffness schedule (closed form).
    hypotheses_margin
        Worst sampled margin of each hypothesis over the horizon (>= 0 exactly when it holds).
    analytic_margin
        Exact worst margins for the closed-form schedule.
    growth_factor
        ``max |e|`` over the last period divided by ``|e(0)|``.
    horizon_s
        Simulated time.
    dt_check
        Growth factor at dt and dt/2 and their relative change.
    floquet_multiplier
        Largest Floquet multiplier modulus of the periodic closed loop (> 1: unbounded growth).
    search
        What was searched.
    reason
        Why the verdict is what it is.
    """

    verdict: str
    theorem: str
    system: dict[str, Any]
    schedule: ParametricSchedule | None
    hypotheses_margin: dict[str, float]
    analytic_margin: dict[str, float]
    growth_factor: float
    horizon_s: float
    dt_check: dict[str, Any]
    floquet_multiplier: float
    search: dict[str, Any] = field(default_factory=dict)
    reason: str = ""

    @property
    def refuted(self) -> bool:
        """Whether a counterexample was found and re-checked."""
        return self.verdict == "refuted"

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (the ``vimcert refute --json`` document)."""
        return {
            "verdict": self.verdict,
            "theorem": self.theorem,
            "system": self.system,
            "K_schedule": self.schedule.describe() if self.schedule else "",
            "schedule": self.schedule.to_dict() if self.schedule else None,
            "hypotheses_margin": self.hypotheses_margin,
            "analytic_margin": self.analytic_margin,
            "growth_factor": self.growth_factor,
            "horizon_s": self.horizon_s,
            "dt_check": self.dt_check,
            "floquet_multiplier": self.floquet_multiplier,
            "evidence": "sampled",
            "search": self.search,
            "reason": self.reason,
        }


def not_refuted(
    theorem: str,
    system: dict[str, Any],
    search: dict[str, Any],
    floquet_multiplier: float,
    reason: str,
) -> RefutationResult:
    """The ``not refuted`` result of a sweep that found no parametrically unstable candidate."""
    return RefutationResult(
        verdict="not refuted",
        theorem=theorem,
        system=system,
        schedule=None,
        hypotheses_margin={},
        analytic_margin={},
        growth_factor=float("nan"),
        horizon_s=0.0,
        dt_check={},
        floquet_multiplier=floquet_multiplier,
        search=search,
        reason=reason,
    )


def _analytic_margins(
    alpha: float, h: float, delta: float, schedule: ParametricSchedule
) -> dict[str, float]:
    kmin = schedule.analytic_min_eig()
    return {
        "cond12": schedule.analytic_rate_margin(alpha),
        # H is constant, so ||1/2 Hdot|| = 0 and (13) reduces to (1-alpha)/2 K + D > 0.
        "cond13": paper_eq13_lower_matrix(kmin, delta, alpha),
        "K_symmetric_pd": kmin,
        "D_constant_pd": delta,
        "H_spd": h,
        "alpha_in_0_1": min(alpha, 1.0 - alpha),
    }


def verify_scalar_counterexample(
    alpha: float,
    h: float,
    delta: float,
    schedule: ParametricSchedule,
    horizon: float,
    dt: float,
    *,
    e0: float = 0.1,
    target_growth: float = 100.0,
    theorem: str = "park-choi-2020/theorem-2",
    search: dict[str, Any] | None = None,
) -> RefutationResult:
    """Re-check one scalar candidate and return the verdict with all its evidence.

    Parameters
    ----------
    alpha, h, delta
        Park–Choi's alpha, the inertia and the damping.
    schedule
        Closed-form stiffness schedule.
    horizon, dt
        Simulated time and RK4 step (also rerun at ``dt / 2``).
    e0
        Initial position error.
    target_growth
        Growth factor that counts as divergence over the horizon.
    theorem
        Theorem name.
    search
        Search metadata to carry into the result.

    Examples
    --------
    The hand-found resonant counterexample (docs/audit.md; H = 1, D = 0.01, alpha = 3/4, K = 1 + 0.1357 cos 2t):

    >>> import numpy as np
    >>> s = ParametricSchedule(np.array([[1.0]]), 0.1357, 1.0)
    >>> r = verify_scalar_counterexample(0.75, 1.0, 0.01, s, 100.0, 0.02, target_growth=10.0)
    >>> r.verdict, r.growth_factor > 10
    ('refuted', True)
    """
    thm = get_theorem(theorem)
    coarse = simulate_scalar(thm, alpha, h, delta, schedule, horizon, dt, e0)
    fine = simulate_scalar(thm, alpha, h, delta, schedule, horizon, dt / 2, e0)
    step_check = dt_check(coarse.dt, coarse.growth_factor, fine.dt, fine.growth_factor)
    mu = _scalar_multiplier(h, delta, schedule)
    analytic = _analytic_margins(alpha, h, delta, schedule)
    margins = {k: min(coarse.margins[k], fine.margins[k]) for k in coarse.margins}
    reasons = _scalar_reasons(
        margins, analytic, mu, coarse.growth_factor, step_check["rel_change"], target_growth
    )
    verdict = "not refuted" if reasons else "refuted"
    if not reasons:
        reasons.append(
            "all hypotheses hold (sampled at every step and analytically) while |e| grows "
            f"by {coarse.growth_factor:.4g}x with d = 0; Floquet multiplier {mu:.6g} > 1"
        )
    return RefutationResult(
        verdict=verdict,
        theorem=theorem,
        system=_scalar_system(alpha, h, delta, schedule, e0),
        schedule=schedule,
        hypotheses_margin=margins,
        analytic_margin=analytic,
        growth_factor=coarse.growth_factor,
        horizon_s=horizon,
        dt_check=step_check,
        floquet_multiplier=mu,
        search=search or {},
        reason="; ".join(reasons),
    )


def _scalar_multiplier(h: float, delta: float, schedule: ParametricSchedule) -> float:
    """The candidate's Floquet multiplier at 800 steps per period (finer than the sweep's)."""
    return float(
        mathieu_multipliers(
            np.array([h]),
            np.array([delta]),
            np.array([float(schedule.K0[0, 0])]),
            np.array([schedule.a]),
            np.array([schedule.w]),
            steps=800,
        )[0]
    )


def _scalar_reasons(
    margins: dict[str, float],
    analytic: dict[str, float],
    mu: float,
    growth: float,
    rel: float,
    target_growth: float,
) -> list[str]:
    """Why the scalar candidate is not a counterexample (empty: it is one)."""
    failed = violated(margins) + violated(analytic)
    reasons = []
    if failed:
        reasons.append(f"hypotheses violated: {', '.join(sorted(set(failed)))}")
    if not mu > 1.0:
        reasons.append(f"Floquet multiplier {mu:.6g} <= 1 (no unbounded growth)")
    return reasons + time_domain_shortfalls(growth, target_growth, rel)


def _scalar_system(
    alpha: float, h: float, delta: float, schedule: ParametricSchedule, e0: float
) -> dict[str, Any]:
    """The scalar closed loop as the result states it."""
    k0 = float(schedule.K0[0, 0])
    return {
        "n": 1,
        "H": [[h]],
        "D": [[delta]],
        "alpha": alpha,
        "d": 0.0,
        "e0": [e0],
        "edot0": [0.0],
        # The hypotheses are not scale invariant: what matters is the damping ratio.
        "natural_frequency": math.sqrt(k0 / h),
        "damping_ratio": delta / (2.0 * math.sqrt(k0 * h)),
    }


def _scalar_candidates(alpha: float, delta: float) -> dict[str, np.ndarray]:
    """The candidate grid: inertia scale x natural frequency x detuning."""
    c = rate_coefficient(alpha)
    # Smallest inertia first, so the answer is as natural as the damping allows.
    hs = np.unique(np.array([1.0, *(delta / c * np.array([4.0, 40.0, 400.0, 4000.0]))]))
    hs = np.sort(hs[hs > 0])
    w0s = c * NATURAL_FREQUENCY_SCALES
    H, W0, R = np.meshgrid(hs, w0s, DETUNING_RATIOS, indexing="ij")
    w = (W0 * R).ravel()
    a = pushed_amplitude(c, w)
    return {"h": H.ravel(), "k0": (H * W0**2).ravel(), "w": w, "a": a}


def _least_inertia_unstable(h: np.ndarray, growth_per_period: np.ndarray) -> int | None:
    """The fastest-growing unstable candidate of the smallest inertia that has one (None: none).

    Ascending inertia: the most natural system the damping allows.
    """
    for value in np.unique(h):
        mask = (h == value) & (growth_per_period > 0.0)
        if np.any(mask):
            idx = np.flatnonzero(mask)
            return int(idx[np.argmax(growth_per_period[idx])])
    return None


def refute_theorem(
    theorem: str,
    alpha: float,
    damping: float = 0.01,
    *,
    target_growth: float = 1e3,
    max_periods: int = 3000,
    steps_per_period: int = 200,
    e0: float = 0.1,
    progress: ProgressFn | None = None,
) -> RefutationResult:
    """Search a theorem's hypotheses for a system that diverges with d = 0.

    Long on purpose: the search's phases in order (sweep, best candidate, time-domain re-
    check at dt and dt/2, verdict), each a few lines.

    Parameters
    ----------
    theorem
        ``park-choi-2020/theorem-2``.
    alpha
        Park–Choi's alpha, in (0, 1).
    damping
        The damping ``D`` (scalar, > 0) that the system must use.
    target_growth
        Growth of ``|e|`` over the horizon that counts as divergence.
    max_periods
        Budget: the longest horizon, in excitation periods.
    steps_per_period
        RK4 steps per excitation period (halved for the dt check).
    e0
        Initial position error.
    progress
        Progress callback.

    Returns
    -------
    RefutationResult
        ``refuted`` with a re-checked counterexample, or ``not refuted`` within the budget.

    Examples
    --------
    >>> r = refute_theorem("park-choi-2020/theorem-2", alpha=0.5, damping=0.1,
    ...                    target_growth=50.0)
    >>> r.verdict, all(m >= 0 for m in r.hypotheses_margin.values())
    ('refuted', True)
    """
    get_theorem(theorem)
    rate_coefficient(alpha)
    check_damping(damping)
    started = time.perf_counter()
    report_progress(progress, 0, 3, "refute: Floquet sweep")
    cand = _scalar_candidates(alpha, damping)
    delta = np.full_like(cand["h"], damping)
    mu = mathieu_multipliers(cand["h"], delta, cand["k0"], cand["a"], cand["w"], steps=300)
    growth_per_period = log_growth(mu)
    search = {
        "method": "parametric excitation, Floquet sweep over inertia scale, natural "
        "frequency and detuning; amplitude at (1 - 1e-3) of the (12) limit",
        "candidates": int(mu.size),
        "unstable_candidates": int(np.sum(growth_per_period > 0.0)),
    }
    best = _least_inertia_unstable(cand["h"], growth_per_period)
    if best is None:
        return not_refuted(
            theorem,
            {"n": 1, "alpha": alpha, "D": [[damping]]},
            search,
            float(np.nanmax(mu)) if np.any(np.isfinite(mu)) else float("nan"),
            "no parametrically unstable candidate in the search grid",
        )
    h = float(cand["h"][best])
    w = float(cand["w"][best])
    schedule = ParametricSchedule(np.array([[float(cand["k0"][best])]]), float(cand["a"][best]), w)
    period = math.pi / w
    periods = periods_to_reach(target_growth, growth_per_period[best], max_periods)
    search["h"] = h
    search["w_over_w0"] = w / math.sqrt(float(cand["k0"][best]) / h)
    search["wall_s_sweep"] = time.perf_counter() - started
    report_progress(progress, 1, 3, "refute: time-domain check")
    result = verify_scalar_counterexample(
        alpha,
        h,
        damping,
        schedule,
        horizon=periods * period,
        dt=period / steps_per_period,
        e0=e0,
        target_growth=target_growth,
        theorem=theorem,
        search=search,
    )
    search["wall_s"] = time.perf_counter() - started
    report_progress(progress, 3, 3, "refute: done")
    return result
