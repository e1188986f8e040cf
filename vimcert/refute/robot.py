"""Theorem 2 on a real arm: parametric excitation of the closed loop ``H(q) e'' + D e' + K(t) e = 0``.

The robot's inertia is not free, so the search works around a configuration ``q*`` with the
largest ``lambda_max(H)`` (the least damped mode, damping rate ``D / (2 lambda_max)``), takes
``K0 = w0^2 H(q*)`` (symmetric positive definite, every linearised mode at ``w0``) and the schedule
``K(t) = K0 (1 + a cos(2 w t))`` with ``a`` at the (12) limit, and sweeps ``w0`` and ``w`` by the
Floquet multiplier of the top mode. The closed loop is then simulated on the full inertia
``H(q* + e)`` (Pinocchio CRBA), from ``e(0)`` along the top mode, small enough that the
state-dependent hypothesis (13) keeps a non-negative margin at every sample until the growth
target is reached. (Eq. (9) is the exact closed loop of controller (6); the simulator's tests
hold it to 1e-9.)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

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
from vimcert.refute.schedules import ParametricSchedule, rate_coefficient
from vimcert.refute.search import RefutationResult, not_refuted
from vimcert.refute.theorems import HypothesisSamples, Theorem, get_theorem
from vimcert.simulate.integrate import rk4_step_second_order

__all__ = ["refute_on_robot"]


def _simulate(
    theorem: Theorem,
    body: Any,
    q_star: np.ndarray,
    D: np.ndarray,
    schedule: ParametricSchedule,
    alpha: float,
    e0: np.ndarray,
    horizon: float,
    dt: float,
) -> tuple[float, dict[str, float]]:
    steps = max(1, round(horizon / dt))
    dt = horizon / steps
    n = q_star.size
    K0 = schedule.K0

    def acc(t: float, e: np.ndarray, v: np.ndarray) -> np.ndarray:
        K = schedule.scalar(t) * K0
        return np.linalg.solve(body.mass(q_star + e), -D @ v - K @ e)

    e, v = e0.astype(float).copy(), np.zeros(n)
    E = np.empty((steps + 1, n))
    Vs = np.empty((steps + 1, n))
    E[0], Vs[0] = e, v
    last_step = steps
    for k in range(steps):
        e, v = rk4_step_second_order(acc, k * dt, e, v, dt)
        if not (np.all(np.isfinite(e)) and np.all(np.isfinite(v))):
            last_step = k  # explicit RK4 blew up (dt too large for the fastest mode)
            break
        E[k + 1], Vs[k + 1] = e, v
    times = np.linspace(0.0, horizon, steps + 1)
    if last_step < steps:
        # a numerical blow-up is no evidence of growth: growth NaN (never "refuted"), the
        # hypotheses checked on the finite part of the run
        E, Vs, times = E[: last_step + 1], Vs[: last_step + 1], times[: last_step + 1]
    H = np.array([body.mass(q_star + x) for x in E])
    Hdot = np.array([body.hdot(q_star + x, w) for x, w in zip(E, Vs)])
    margins = theorem.margins(
        HypothesisSamples(alpha, schedule.K(times), schedule.Kdot(times), D, H, Hdot)
    )
    period = math.pi / schedule.w
    last = times >= horizon - period
    norms = np.linalg.norm(E, axis=1)
    if last_step < steps:
        return math.nan, margins
    return float(norms[last].max() / norms[0]), margins


@dataclass(frozen=True)
class _TopMode:
    """The configuration with the largest inertia eigenvalue and that mode."""

    body: Any
    robot_name: str
    q_star: np.ndarray
    H_star: np.ndarray
    h: float
    direction: np.ndarray


def _top_mode(robot_name: str) -> _TopMode:
    """Phase 1: the least damped configuration ``q*`` (largest ``lambda_max(H)`` of 256)."""
    from vimcert.robot import load_robot
    from vimcert.simulate.rigid_body import RigidBody

    robot = load_robot(robot_name)
    body = RigidBody(robot.model.copy(), robot.to_pinocchio_q)
    n = robot.n
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -math.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, math.pi)
    rng = np.random.default_rng(0)
    configs = np.vstack([np.zeros(n), rng.uniform(lo, hi, (255, n))])
    top = [float(np.linalg.eigvalsh(body.mass(q))[-1]) for q in configs]
    q_star = configs[int(np.argmax(top))]
    H_star = body.mass(q_star)
    lam, vecs = np.linalg.eigh(H_star)
    return _TopMode(body, robot.name, q_star, H_star, float(lam[-1]), vecs[:, -1])


@dataclass(frozen=True)
class _Sweep:
    """The Floquet sweep of the top mode: candidates and the best one."""

    w0: np.ndarray
    w: np.ndarray
    a: np.ndarray
    mu: np.ndarray
    growth: np.ndarray
    best: int


def _sweep(c: float, h: float, damping: float) -> _Sweep:
    """Phase 2: Floquet multipliers of the top mode over natural frequency and detuning."""
    w0s = c * NATURAL_FREQUENCY_SCALES
    W0, R = np.meshgrid(w0s, DETUNING_RATIOS, indexing="ij")
    w = (W0 * R).ravel()
    a = pushed_amplitude(c, w)
    k0 = (W0**2).ravel() * h  # top mode of K0 = w0^2 H*: stiffness w0^2 h on inertia h
    mu = mathieu_multipliers(np.full_like(w, h), np.full_like(w, damping), k0, a, w, steps=300)
    growth = log_growth(mu)
    return _Sweep(W0.ravel(), w, a, mu, growth, int(np.argmax(growth)))


def _time_domain_check(
    thm: Theorem,
    mode: _TopMode,
    D: np.ndarray,
    schedule: ParametricSchedule,
    alpha: float,
    horizon: float,
    dt: float,
) -> tuple[np.ndarray, float, float, dict[str, float]]:
    """Phase 3: simulate on the full inertia at dt and dt/2; returns e0, both growths, margins."""
    # (13) needs ||Hdot|| / 2 below lambda_min((1-alpha)/2 K + D) >= damping; Hdot grows with the
    # velocity ~ w0 |e|, so start small enough that |e| stays in that regime at the target.
    e_amp = 1e-3
    for _ in range(4):
        e0 = e_amp * mode.direction
        coarse, margins = _simulate(
            thm, mode.body, mode.q_star, D, schedule, alpha, e0, horizon, dt
        )
        if margins["cond13"] >= 0:
            break
        e_amp /= 10.0
    fine, margins_half = _simulate(
        thm, mode.body, mode.q_star, D, schedule, alpha, e0, horizon, dt / 2
    )
    return e0, coarse, fine, {k: min(margins[k], margins_half[k]) for k in margins}


def _verdict_reasons(
    margins: dict[str, float],
    analytic: dict[str, float],
    coarse: float,
    rel: float,
    target_growth: float,
) -> list[str]:
    """Phase 4: why the candidate is not a counterexample (empty: it is one)."""
    reasons = [f"hypothesis {k} violated (margin {margins[k]:.3g})" for k in violated(margins)]
    reasons += [f"{k} violated analytically" for k in violated(analytic)]
    return reasons + time_domain_shortfalls(coarse, target_growth, rel)


def _search_record(mode: _TopMode, sweep: _Sweep) -> dict[str, Any]:
    """What the robot search swept, as the result states it."""
    return {
        "method": "parametric excitation of the top inertia mode at q*, Floquet sweep over "
        "natural frequency and detuning; amplitude at (1 - 1e-3) of the (12) limit",
        "candidates": int(sweep.mu.size),
        "unstable_candidates": int(np.sum(sweep.growth > 0)),
        "q_star": mode.q_star.tolist(),
    }


def _robot_system(mode: _TopMode, D: np.ndarray, alpha: float) -> dict[str, Any]:
    """The arm's closed loop at ``q*`` (the initial state is added once it is chosen)."""
    return {
        "n": mode.q_star.size,
        "robot": mode.robot_name,
        "q_star": mode.q_star.tolist(),
        "H_at_q_star": mode.H_star.tolist(),
        "D": D.tolist(),
        "alpha": alpha,
        "d": 0.0,
    }


def refute_on_robot(
    theorem: str,
    robot_name: str,
    alpha: float,
    damping: float,
    *,
    target_growth: float = 1e3,
    steps_per_period: int = 100,
    max_periods: int = 400,
    progress: ProgressFn | None = None,
) -> RefutationResult:
    """Search Theorem 2's hypotheses on a built-in or URDF arm for a diverging closed loop.

    Parameters
    ----------
    theorem
        ``park-choi-2020/theorem-2``.
    robot_name
        A built-in robot (``planar2``...).
    alpha
        Park–Choi's alpha, in (0, 1).
    damping
        ``D = damping * I`` (> 0).
    target_growth
        Growth of ``|e|`` that counts as divergence.
    steps_per_period
        RK4 steps per excitation period (halved for the dt check).
    max_periods
        Budget: the longest horizon, in periods.
    progress
        Progress callback.

    Returns
    -------
    RefutationResult
        ``refuted`` only with every hypothesis margin >= 0 at every sample, growth reaching the
        target, and a dt/2 change below 1 %; ``not refuted`` otherwise (for instance when the
        robot's inertia cannot outweigh the damping).

    Notes
    -----
    The phases are :func:`_top_mode`, :func:`_sweep`, :func:`_time_domain_check` and
    :func:`_verdict_reasons`; what stays here is the schedule they share and the result's
    record, which read best in one place.

    Examples
    --------
    >>> r = refute_on_robot("park-choi-2020/theorem-2", "planar2", 0.5, 0.01, target_growth=20.0)
    >>> r.verdict, r.system["robot"]
    ('refuted', 'planar2-tips')
    """
    thm = get_theorem(theorem)
    c = rate_coefficient(alpha)
    check_damping(damping)
    started = time.perf_counter()
    mode = _top_mode(robot_name)
    n = mode.q_star.size
    report_progress(progress, 0, 3, "refute: Floquet sweep of the top mode")
    sweep = _sweep(c, mode.h, damping)
    best = sweep.best
    D = damping * np.eye(n)
    search = _search_record(mode, sweep)
    system = _robot_system(mode, D, alpha)
    if not sweep.growth[best] > 0:
        return not_refuted(
            theorem,
            system,
            search,
            float(np.nanmax(sweep.mu)),
            f"the damping {damping} outweighs the pumping (12) allows for this robot's "
            f"largest inertia {mode.h:.4g}: no parametrically unstable candidate",
        )
    w0 = float(sweep.w0[best])
    schedule = ParametricSchedule(w0**2 * mode.H_star, float(sweep.a[best]), float(sweep.w[best]))
    period = math.pi / schedule.w
    periods = periods_to_reach(target_growth, sweep.growth[best], max_periods)
    horizon = periods * period
    dt = period / steps_per_period
    report_progress(progress, 1, 3, "refute: time-domain check on the full inertia")
    e0, coarse, fine, margins = _time_domain_check(thm, mode, D, schedule, alpha, horizon, dt)
    step_check = dt_check(dt, coarse, dt / 2, fine)
    analytic = {
        "cond12": schedule.analytic_rate_margin(alpha),
        "K_symmetric_pd": schedule.analytic_min_eig(),
        "D_constant_pd": damping,
        "alpha_in_0_1": min(alpha, 1.0 - alpha),
    }
    reasons = _verdict_reasons(margins, analytic, coarse, step_check["rel_change"], target_growth)
    verdict = "not refuted" if reasons else "refuted"
    if not reasons:
        reasons.append(
            f"all hypotheses hold at every sample on the full inertia H(q) of {mode.robot_name} "
            f"while |e| grows by {coarse:.4g}x with d = 0 (linearised Floquet multiplier "
            f"{float(sweep.mu[best]):.6g} > 1)"
        )
    system["e0"] = e0.tolist()
    system["edot0"] = [0.0] * n
    search["wall_s"] = time.perf_counter() - started
    report_progress(progress, 3, 3, "refute: done")
    return RefutationResult(
        verdict=verdict,
        theorem=theorem,
        system=system,
        schedule=schedule,
        hypotheses_margin=margins,
        analytic_margin=analytic,
        growth_factor=coarse,
        horizon_s=horizon,
        dt_check=step_check,
        floquet_multiplier=float(sweep.mu[best]),
        search=search,
        reason="; ".join(reasons),
    )
