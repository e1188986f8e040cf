"""Parametric resonance inside the assumptions: Floquet sweep, then a time-domain check.

The stiffness ``K(t) = B (1 + a (1 + cos(2 w t)))`` with the largest admissible ``a``
(:func:`.families.parametric_amplitude`) makes the closed loop linearised at ``q_d``,
``H(q_d) e'' + D e' + K(t) e = 0``, periodic with period ``pi / w``. Its monodromy matrix
(``2n`` fundamental solutions over one period, RK4, vectorised over the candidates ``w``)
has a multiplier of modulus > 1 exactly when the linearisation is unstable, and then the
equilibrium of the full closed loop is unstable too, so no ISS claim can hold. The sweep
covers each natural frequency's principal resonance tongue; the best candidate is
re-computed with twice the steps and simulated on the full inertia ``H(q_d + e)`` from a
small ``e(0)`` along its mode, until the growth target or the step budget.

For the paper's conditions the rate is (12)'s ``(1 - alpha)/alpha``, and with a design's
near-zero damping the multiplier exceeds 1: a divergence finding like ``vimcert refute``'s
for Theorem 2. For ``iss`` designs the rate is ``2 mu``, far below the damping's loss, and
every multiplier stays below 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from vimcert.crosscheck.batch import integrate_batch
from vimcert.crosscheck.claim import StiffnessAssumption
from vimcert.crosscheck.families import Modes, parametric_amplitude
from vimcert.refute.floquet import floquet_multipliers
from vimcert.refute.resonance import violated
from vimcert.refute.theorems import HypothesisSamples, get_theorem

__all__ = ["DivergenceSearch", "search_divergence"]

#: Detunings scanned around each principal resonance, in units of a quarter amplitude.
DETUNINGS = np.linspace(-1.5, 1.5, 31)


@dataclass(frozen=True)
class DivergenceSearch:
    """The parametric-resonance search's outcome.

    Attributes
    ----------
    found
        Whether a diverging admissible schedule was found (multiplier > 1 at both step
        counts and time-domain growth reaching the target inside the region).
    multiplier, multiplier_fine
        Best Floquet multiplier at ``steps`` and ``2 steps`` per period.
    candidates
        Schedules swept.
    schedule
        The best schedule (``B``, ``a``, ``w``, formula).
    growth_factor
        ``max |e|`` over the last period over ``|e(0)|`` in the time domain.
    horizon_s
        Simulated time.
    inside_region
        The trajectory stayed in the joint box and the speed box.
    margins
        Theorem 2's hypothesis margins sampled along the trajectory (>= 0: hold).
    system
        The diverging closed loop (set point, inertia there, D, alpha, e(0)).
    reason
        Why the verdict is what it is.
    """

    found: bool
    multiplier: float
    multiplier_fine: float
    candidates: int
    schedule: dict[str, Any]
    growth_factor: float
    horizon_s: float
    inside_region: bool
    margins: dict[str, float]
    system: dict[str, Any]
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return dict(self.__dict__)


def search_divergence(
    dyn: Any,
    ws: Any,
    q_d: np.ndarray,
    D: np.ndarray,
    stiffness: StiffnessAssumption,
    modes: Modes,
    alpha: float | None,
    *,
    target_growth: float = 2.0,
    steps_per_period: int = 24,
    max_steps: int = 60_000,
) -> DivergenceSearch:
    """Sweep the parametric family, then re-check its best candidate (module docstring).

    Parameters
    ----------
    dyn, ws
        Dynamics and workspace of the robot.
    q_d
        Set point.
    D
        Damping.
    stiffness
        The admissible schedules.
    modes
        Linearised modes at ``q_d``.
    alpha
        Park–Choi's alpha for the sampled Theorem 2 margins (None: not sampled).
    target_growth
        Growth of ``|x|`` that counts as divergence in the time domain.
    steps_per_period
        RK4 steps per excitation period.
    max_steps
        Work budget of the time-domain check.

    Notes
    -----
    The phases are :func:`_sweep_tongues`, :func:`_time_domain_check`,
    :func:`_sampled_margins` and :func:`_missing_evidence`; what stays here is the two
    outcomes' records (an eleven-field result each), which read best side by side.
    """
    B = stiffness.base
    sweep = _sweep_tongues(D, stiffness, modes, steps_per_period)
    best = sweep.best
    a, w = float(sweep.a[best]), float(sweep.w[best])
    mu_best, mu_fine = float(sweep.mu[best]), sweep.mu_fine
    schedule = {
        "K_base": B.tolist(),
        "a": a,
        "w_rad_s": w,
        "formula": f"K(t) = K_lo (1 + {a:.6g} (1 + cos({2 * w:.6g} t)))",
    }
    system = {"q_d": q_d.tolist(), "H_at_q_d": modes.H.tolist(), "D": D.tolist(), "alpha": alpha}
    if not (mu_best > 1.0 and mu_fine > 1.0):
        return DivergenceSearch(
            False,
            mu_best,
            mu_fine,
            int(sweep.mu.size),
            schedule,
            math.nan,
            0.0,
            True,
            {},
            system,
            f"every Floquet multiplier <= 1 (best {mu_best:.9g}): no parametric "
            "resonance inside the rate bound outweighs the damping",
        )
    check = _time_domain_check(
        dyn,
        ws,
        q_d,
        D,
        B,
        modes,
        a,
        w,
        mu_fine,
        sweep.w_fast,
        target_growth,
        steps_per_period,
        max_steps,
    )
    margins: dict[str, float] = {}
    if alpha is not None:
        margins = _sampled_margins(dyn, q_d, D, B, a, w, alpha, check.run)
    reasons = _missing_evidence(check, margins, target_growth)
    found = not reasons
    if found:
        reasons.append(
            f"Floquet multiplier {mu_fine:.9g} > 1 (linearised at q_d): |x| grows without bound; "
            f"on the full inertia it grew {check.growth:.4g}x in {check.steps * check.dt:.4g} s "
            "with d = 0, inside the region, with the stiffness inside the rate bound"
        )
    n = check.e0.size
    system["e0"] = check.e0.tolist()
    system["edot0"] = [0.0] * n
    return DivergenceSearch(
        found,
        mu_best,
        mu_fine,
        int(sweep.mu.size),
        schedule,
        check.growth,
        check.steps * check.dt,
        check.inside,
        margins,
        system,
        "; ".join(reasons),
    )


@dataclass(frozen=True)
class _TongueSweep:
    """The Floquet sweep over every mode's principal resonance tongue.

    Attributes
    ----------
    w, a
        Candidate half-frequencies (rad/s) and amplitudes.
    mu
        Their multipliers (``-inf`` where RK4 blew up).
    best
        Index of the largest multiplier.
    mu_fine
        The best candidate's multiplier at twice its step count.
    w_fast
        Fastest time scale of the closed loop (rad/s), which every step must resolve.
    """

    w: np.ndarray
    a: np.ndarray
    mu: np.ndarray
    best: int
    mu_fine: float
    w_fast: float


def _sweep_tongues(
    D: np.ndarray, stiffness: StiffnessAssumption, modes: Modes, steps_per_period: int
) -> _TongueSweep:
    """Floquet multipliers of the detunings around each natural frequency, and the best one."""
    B, r, f_hi = stiffness.base, stiffness.rate, stiffness.f_hi
    ws_list, as_list = [], []
    for w_n in modes.frequencies:
        a0 = parametric_amplitude(r, float(w_n), 1.0, f_hi)
        centre = float(w_n) * math.sqrt(1.0 + a0)
        for det in DETUNINGS:
            w = centre * (1.0 + 0.25 * a0 / (1.0 + a0) * det)
            ws_list.append(w)
            as_list.append(parametric_amplitude(r, w, 1.0, f_hi))
    w_arr, a_arr = np.array(ws_list), np.array(as_list)
    # The monodromy integrates every mode: the step must also resolve the fastest time scale
    # (h w_fast <= 1/2), the stiffest mode or the fastest damping rate D/H (light wrists).
    damping_rate = float(scipy.linalg.eigh(D, modes.H, eigvals_only=True).max())
    w_fast = (
        float(modes.frequencies.max()) * math.sqrt(1.0 + 2.0 * float(a_arr.max())) + damping_rate
    )
    groups = np.arange(w_arr.size) // DETUNINGS.size
    mu = np.empty(w_arr.size)
    steps_of: dict[int, int] = {}
    for i in np.unique(groups).tolist():
        sel = groups == i
        steps_of[i] = max(
            steps_per_period * 4, math.ceil(2.0 * math.pi * w_fast / float(w_arr[sel].min()))
        )
        mu[sel] = floquet_multipliers(modes.H, D, B, a_arr[sel], w_arr[sel], steps_of[i])
    mu = np.where(np.isfinite(mu), mu, -np.inf)
    best = int(np.argmax(mu))
    mu_fine = float(
        floquet_multipliers(
            modes.H, D, B, a_arr[[best]], w_arr[[best]], 2 * steps_of[int(groups[best])]
        )[0]
    )
    return _TongueSweep(w_arr, a_arr, mu, best, mu_fine, w_fast)


@dataclass(frozen=True)
class _TimeDomainCheck:
    """The best schedule simulated on the full closed loop.

    Attributes
    ----------
    run
        The batch run (states kept).
    e0
        Initial position error (rad), along the resonant mode.
    dt, steps
        RK4 step (s) and steps taken.
    growth
        ``max |e|`` over the last period over ``|e(0)|``.
    inside
        The trajectory stayed in the joint box and the speed box.
    """

    run: Any
    e0: np.ndarray
    dt: float
    steps: int
    growth: float
    inside: bool


def _time_domain_check(
    dyn: Any,
    ws: Any,
    q_d: np.ndarray,
    D: np.ndarray,
    B: np.ndarray,
    modes: Modes,
    a: float,
    w: float,
    mu_fine: float,
    w_fast: float,
    target_growth: float,
    steps_per_period: int,
    max_steps: int,
) -> _TimeDomainCheck:
    """Simulate ``K(t) = B (1 + a (1 + cos 2wt))`` from a small ``e(0)`` along its mode."""
    period = math.pi / w
    # RK4 only has to stay stable on the unexcited fast modes: h w_fast <= 1
    per_period = max(steps_per_period, math.ceil(period * w_fast))
    dt = period / per_period
    growth_per_period = math.log(mu_fine)
    # twice the linearised prediction: e(0) along a mode is not the growing Floquet solution
    periods = math.ceil(2.0 * math.log(target_growth) / growth_per_period) + 1
    steps = min(max_steps, periods * per_period)
    # Start small: the velocity grows with the error, and the region caps it at vmax.
    shape = modes.shapes[:, int(np.argmin(np.abs(modes.frequencies * math.sqrt(1 + a) - w)))]
    w_max = float(modes.frequencies.max()) * math.sqrt(1.0 + 2.0 * a)
    e_amp = 0.25 * float(np.min(ws.v_max)) / (target_growth * w_max)
    x0 = np.concatenate([e_amp * shape, np.zeros(shape.size)])
    params = {
        "k_kind": np.array([0]),
        "f0": np.array([1.0]),
        "amp": np.array([a]),
        "w": np.array([w]),
        "f_cap": np.array([1.0 + 2.0 * a]),
        "d_kind": np.array([0]),
        "d_dir": np.zeros((1, shape.size)),
        "d_freq": np.zeros(1),
        "d_bar": np.zeros(1),
        "x0": x0[None, :],
    }
    run = integrate_batch(
        dyn,
        q_d,
        D,
        B,
        0.0,
        params,
        eps=0.0,
        dt=dt,
        steps=steps,
        v_max=ws.v_max,
        q_min=ws.q_min,
        q_max=ws.q_max,
        keep_states=True,
    )
    assert run.states is not None
    # growth of the position error, as vimcert refute measures it (|x| mixes rad and rad/s)
    e_norm = np.linalg.norm(run.states[0, :, : shape.size], axis=1)
    last = run.t >= run.t[-1] - period
    growth = float(np.nanmax(e_norm[last]) / e_norm[0])
    inside = bool(run.speed_ratio[0] <= 1.0 and not run.box_exit[0])
    return _TimeDomainCheck(run, x0[: shape.size], dt, steps, growth, inside)


def _missing_evidence(
    check: _TimeDomainCheck, margins: dict[str, float], target_growth: float
) -> list[str]:
    """Why the simulated run is not a divergence finding (empty: it is one)."""
    reasons = []
    if not check.growth >= target_growth:
        reasons.append(
            f"time-domain growth {check.growth:.4g} below {target_growth:g} in {check.steps} steps"
        )
    if not check.inside:
        reasons.append("the trajectory left the region before reaching the target")
    failed = violated(margins)
    if failed:
        reasons.append(f"hypotheses violated along it: {', '.join(failed)}")
    return reasons


def _sampled_margins(
    dyn: Any,
    q_d: np.ndarray,
    D: np.ndarray,
    B: np.ndarray,
    a: float,
    w: float,
    alpha: float,
    run: Any,
) -> dict[str, float]:
    """Theorem 2's hypothesis margins sampled along the simulated trajectory."""
    n = q_d.size
    X = run.states[0]
    Q, QD = q_d + X[:, :n], X[:, n:]
    H, Hdot = dyn.H_Hdot_batch(Q, QD)
    f = 1.0 + a * (1.0 + np.cos(2.0 * w * run.t))
    fdot = -2.0 * a * w * np.sin(2.0 * w * run.t)
    samples = HypothesisSamples(alpha, f[:, None, None] * B, fdot[:, None, None] * B, D, H, Hdot)
    return get_theorem("park-choi-2020/theorem-2").margins(samples)
