"""All scenarios of a falsification integrated at once: ``H(q_d + e) e'' + D e' + f(t) B e = d``.

This is the closed loop (9) of controller (6) about a set point (the one the certificates
are about), on the full configuration-dependent inertia (vimcert's CasADi CRBA, tested
against Pinocchio), vectorised over the batch: one ``H`` evaluation and one batched solve per
stage for every scenario together.

Two integrators, each defined once in :mod:`vimcert.simulate`, chosen by
:func:`plan_integration`: fixed-step RK4 (:func:`vimcert.simulate.integrate.rk4_step`), and
for a stiff arm (a wrist whose ``D / H`` is 10^4 1/s: RK4 needs ``h <= 0.5 / max eig(H^-1 D)``)
the adaptive Radau IIA of :mod:`vimcert.simulate.stiff`, on a stated per-component tolerance.

The state per scenario is ``(e, e', f)``; ``f`` is the stiffness factor of the switching law
(``f' = r f`` below its cap, reset to 1 between steps when ``e^T B e`` passes a minimum,
clamped to its cap, and never applied above the cap inside a step). Between steps these are
drops of K, which the one-sided rate bound allows; the adaptive integrator is told of each
(:meth:`~vimcert.simulate.stiff.RadauBatch.replace`). Inputs that switch inside a step: RK4
takes them into its stages as values of modulus ``<= d_bar``, so the applied input stays
within the bound; the adaptive integrator samples them once per step (a square wave at the
step's midpoint, the feedback at its start, at least four steps per half period) and holds
them, an admissible input whose response it then resolves to its tolerance.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vimcert.progress import ProgressFn, report_progress
from vimcert.simulate.integrate import rk4_step
from vimcert.simulate.stiff import RadauBatch

__all__ = [
    "MIN_HORIZON_S",
    "STIFF_RTOL",
    "BatchRun",
    "IntegrationPlan",
    "integrate_batch",
    "plan_integration",
]

#: The horizon a falsification wants at least [s]: long enough to see the decay.
MIN_HORIZON_S = 5.0
#: ... or this many time constants of the slowest linearised mode, if longer ...
DECAYS = 3.0
#: ... but never longer than this [s] (a barely damped mode decays for hours).
MAX_HORIZON_S = 60.0
#: Local error tolerance of the stiff integrator, relative per component.
STIFF_RTOL = 1e-5
#: RK4 stays while its stability limit reaches this fraction of the wanted horizon (1 / 4):
#: a mildly stiff batch is cheaper in RK4's short horizon than in Radau's implicit steps.
RK4_REACH = 4.0
#: Steps the stiff integrator may take per RK4 step of the budget: each input jump (a square
#: wave's switch, a held feedback's update, a reset) restarts the wrist's fast transient,
#: which an accurate step must resolve; about 8 right-hand sides a step, so 5 x 4000 Radau
#: steps are still less work than the 4 x 2 x stiffness-ratio RK4 needs for the horizon.
STIFF_STEPS_PER_RK4_STEP = 5
#: Samples of a stiff run at least (its largest step is the horizon over this).
MIN_SAMPLES = 1000
#: A scenario whose state grows this many times past the batch's scale has blown up.
BLOWUP = 1e12


@dataclass(frozen=True)
class IntegrationPlan:
    """How a falsification integrates its batch, and why.

    Attributes
    ----------
    method
        ``"rk4"`` (fixed step) or ``"radau-iia"`` (adaptive, implicit).
    dt
        RK4's step, or the stiff integrator's largest step [s].
    steps
        RK4's steps, or the stiff integrator's step budget.
    horizon_s
        The horizon asked for [s] (RK4: ``steps * dt``).
    damping_rate
        ``max eig(H^-1 D)`` at the set point [1/s]: RK4 needs ``dt <= 0.5 / damping_rate``.
    stiffness_ratio
        ``damping_rate`` times the wanted horizon: RK4 needs twice that many steps.
    wanted_horizon_s
        ``max(MIN_HORIZON_S, DECAYS / slowest decay rate)``, at most ``MAX_HORIZON_S`` [s].
    reason
        Why this method, in a sentence.
    rtol
        The stiff integrator's tolerance (None for RK4).
    """

    method: str
    dt: float
    steps: int
    horizon_s: float
    damping_rate: float
    stiffness_ratio: float
    wanted_horizon_s: float
    reason: str
    rtol: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return dict(self.__dict__)


def _slowest_decay(H: np.ndarray, D: np.ndarray, B: np.ndarray) -> float:
    """Slowest decay rate [1/s] of the linearised closed loop ``H e'' + D e' + B e = 0``."""
    n = H.shape[0]
    Hi = np.linalg.inv(H)
    Acl = np.block([[np.zeros((n, n)), np.eye(n)], [-Hi @ B, -Hi @ D]])
    return float(np.min(-np.linalg.eigvals(Acl).real))


def plan_integration(
    H_d: np.ndarray, D: np.ndarray, B: np.ndarray, dt_accuracy: float, steps: int
) -> IntegrationPlan:
    """Choose the integrator: RK4 unless its stability limit keeps it short of the horizon.

    RK4 runs ``steps`` steps of ``min(dt_accuracy, 0.5 / damping_rate)``. When the stability
    limit is the smaller and ``steps`` of it do not reach a quarter of the wanted horizon
    (the stiffness ratio ``damping_rate * horizon`` is above ``2 steps``), the batch is
    stiff: Radau IIA
    runs the wanted horizon on at most ``STIFF_STEPS_PER_RK4_STEP * steps`` adaptive steps.

    Parameters
    ----------
    H_d, D, B
        Inertia at the set point, damping and the stiffness base ``K_lo``.
    dt_accuracy
        RK4's step for accuracy (a fraction of the fastest period) [s].
    steps
        The step budget.

    Examples
    --------
    A 1 kg m^2 joint with D = 10 N m s/rad is not stiff; a 0.0066 kg m^2 wrist with D = 180 is:

    >>> import numpy as np
    >>> plan_integration(np.eye(1), 10 * np.eye(1), 200 * np.eye(1), 0.01, 4000).method
    'rk4'
    >>> p = plan_integration(0.0066 * np.eye(1), 180 * np.eye(1), 200 * np.eye(1), 0.01, 4000)
    >>> p.method, round(p.stiffness_ratio)
    ('radau-iia', 136364)
    """
    rate = float(np.max(np.linalg.eigvals(np.linalg.solve(H_d, D)).real))
    dt_stable = 0.5 / rate
    wanted = min(MAX_HORIZON_S, max(MIN_HORIZON_S, DECAYS / _slowest_decay(H_d, D, B)))
    ratio = rate * wanted
    dt = min(dt_accuracy, dt_stable)
    common = {"damping_rate": rate, "stiffness_ratio": ratio, "wanted_horizon_s": wanted}
    if dt_stable >= dt_accuracy or RK4_REACH * steps * dt_stable >= wanted:
        why = (
            "RK4: the accuracy step binds"
            if dt_stable >= dt_accuracy
            else f"RK4: stiffness ratio {ratio:.3g}, its step budget reaches {steps * dt:.3g} s"
        )
        return IntegrationPlan("rk4", dt, steps, steps * dt, **common, reason=why)
    return IntegrationPlan(
        "radau-iia",
        wanted / MIN_SAMPLES,
        STIFF_STEPS_PER_RK4_STEP * steps,
        wanted,
        **common,
        reason=(
            f"stiff: max eig(H^-1 D) = {rate:.4g} 1/s, so RK4 needs dt <= {dt_stable:.3g} s and "
            f"{2 * ratio:.3g} steps for {wanted:.3g} s (budget {steps}); Radau IIA (implicit, "
            "L-stable) damps the fast mode at any step"
        ),
        rtol=STIFF_RTOL,
    )


@dataclass(frozen=True)
class BatchRun:
    """What the batch integration measured.

    Attributes
    ----------
    t
        Sample times (s), ``(N + 1,)``.
    x_norm
        ``|x(t)|`` per scenario and sample, ``(M, N + 1)`` (NaN after a blow-up).
    speed_ratio
        ``max_t max_i |e'_i| / vmax_i`` per scenario.
    box_exit
        Whether ``q_d + e`` left the joint box.
    states
        Full ``(M, N + 1, 2n)`` states when asked for, else None.
    factors
        The stiffness factor ``f`` per scenario and sample, ``(M, N + 1)``.
    w_norm
        ``|x(t)|_W = sqrt(e^T K_lo e + e'^T H(q_d + e) e')`` per scenario and sample, with the
        true inertia along the trajectory, when asked for (``energy_weight``), else None.
    joint_peak
        ``max_t |x_i(t)|`` per scenario and state component ``(M, 2n)``: each joint's
        largest position error [rad] and speed [rad/s] (NaN for a scenario that blew up).
    """

    t: np.ndarray
    x_norm: np.ndarray
    speed_ratio: np.ndarray
    box_exit: np.ndarray
    states: np.ndarray | None
    factors: np.ndarray
    w_norm: np.ndarray | None = None
    joint_peak: np.ndarray | None = None
    work: dict[str, Any] = field(default_factory=dict)


def _factor(p: dict[str, np.ndarray], t: float, f_state: np.ndarray) -> np.ndarray:
    closed = p["f0"] + p["amp"] * (1.0 + np.cos(2.0 * p["w"] * t))
    # inside a step the state may pass the cap before the clamp: K is never applied above it
    return np.where(p["k_kind"] == 0, closed, np.minimum(f_state, p["f_cap"]))


def _held_inputs(
    p: dict[str, np.ndarray], t: float, h: float, e: np.ndarray, v: np.ndarray, eps: float
) -> np.ndarray:
    """The switched inputs (square waves, feedback) sampled for the step ``[t, t + h]``.

    The square wave at the step's midpoint, the feedback at its start: held over the step,
    each is an admissible input (``|d| <= d_bar``, measurable) whose response the adaptive
    integrator resolves to its tolerance, the switching moved to a step boundary.
    """
    return _disturbance(p, t + 0.5 * h, e, v, eps)


def _disturbance(
    p: dict[str, np.ndarray],
    t: float,
    e: np.ndarray,
    v: np.ndarray,
    eps: float,
    held: np.ndarray | None = None,
) -> np.ndarray:
    """The disturbance of every scenario at ``t``; ``held`` replaces the switched kinds."""
    kind, bar = p["d_kind"], p["d_bar"][:, None]
    if held is not None:
        d = np.where((kind == 1)[:, None], bar * p["d_dir"], held)
        return np.where(
            (kind == 3)[:, None], bar * p["d_dir"] * np.sin(p["d_freq"][:, None] * t), d
        )
    phase = p["d_freq"][:, None] * t
    d = np.zeros_like(e)
    d = np.where((kind == 1)[:, None], bar * p["d_dir"], d)
    d = np.where((kind == 2)[:, None], bar * p["d_dir"] * np.sign(np.sin(phase)), d)
    d = np.where((kind == 3)[:, None], bar * p["d_dir"] * np.sin(phase), d)
    w = v + eps * e
    norm = np.linalg.norm(w, axis=1, keepdims=True)
    push = np.divide(w, norm, out=np.zeros_like(w), where=norm > 0)
    d = np.where((kind == 4)[:, None], bar * push, d)
    table = p.get("d_table")
    if table is not None and table.shape[0]:
        # unit inputs sampled at the RK4 stage times (half steps); rows by "d_row"
        j = min(round(t / float(p["d_step"])), table.shape[1] - 1)
        row = p["d_row"]
        d = np.where((kind == 5)[:, None], bar * table[np.maximum(row, 0), j], d)
    return d


def integrate_batch(
    dyn: Any,
    q_d: np.ndarray,
    D: np.ndarray,
    B: np.ndarray,
    rate: float,
    params: dict[str, np.ndarray],
    *,
    eps: float,
    dt: float,
    steps: int,
    v_max: np.ndarray,
    q_min: np.ndarray,
    q_max: np.ndarray,
    keep_states: bool = False,
    energy_weight: np.ndarray | None = None,
    progress: ProgressFn | None = None,
    plan: IntegrationPlan | None = None,
) -> BatchRun:
    """Integrate every scenario of ``params`` (:meth:`ScenarioBatch.arrays`) for ``steps`` steps.

    Parameters
    ----------
    dyn
        :class:`vimcert.dynamics.Dynamics` of the robot.
    q_d
        Set point (rad).
    D, B
        Damping and the stiffness base ``K_lo``.
    rate
        ``r`` of the switching law (1/s), already inside the admissible rate.
    params
        Scenario parameters.
    eps
        Weight of the feedback disturbance's ``e' + eps e``.
    dt, steps
        Fixed RK4 step (s) and the number of steps (the work budget); for a stiff
        ``plan``, the largest step and the step budget.
    v_max, q_min, q_max
        The region, for the exit checks.
    keep_states
        Also return every state (small batches only).
    energy_weight
        ``K_lo`` of the energy norm ``|x|_W`` to record (one more ``H`` evaluation per
        sample), or None.
    progress
        Progress callback.
    plan
        :func:`plan_integration`'s choice; None is RK4 on ``dt`` and ``steps``. A stiff
        plan runs its horizon (or stops at the step budget: ``work["horizon_reached_s"]``).

    Notes
    -----
    Kept whole: the right-hand side and the recorder are closures over the batch's arrays,
    and the step loop touches each of those arrays every step; apart, they would travel as
    one mutable record, which hides what each step reads and writes.
    """
    M, n = params["x0"].shape[0], q_d.size
    y = np.concatenate([params["x0"], params["f0"][:, None]], axis=1)
    cap = params["f_cap"]
    switching = params["k_kind"] == 1

    held: list[np.ndarray] = []  # the stiff integrator's inputs for its current step

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        e, v, f_state = y[:, :n], y[:, n : 2 * n], y[:, 2 * n]
        f = _factor(params, t, f_state)
        H = dyn.H_batch(q_d[None, :] + e)
        d = _disturbance(params, t, e, v, eps, held[0] if held else None)
        force = d - v @ D.T - f[:, None] * (e @ B.T)
        acc = np.linalg.solve(H, force[:, :, None])[:, :, 0]
        growth = np.where(switching & (f_state < cap), rate * f_state, 0.0)
        return np.concatenate([v, acc, growth[:, None]], axis=1)

    x_norm = np.full((M, steps + 1), np.nan)
    factors = np.full((M, steps + 1), np.nan)
    states = np.full((M, steps + 1, 2 * n), np.nan) if keep_states else None
    w_norm = None if energy_weight is None else np.full((M, steps + 1), np.nan)
    speed = np.zeros(M)
    peak = np.zeros((M, 2 * n))
    box = np.zeros(M, dtype=bool)
    alive = np.ones(M, dtype=bool)
    every = max(1, steps // 100)

    def record(k: int, y: np.ndarray, t: float) -> None:
        x = y[:, : 2 * n]
        ok = alive & np.all(np.isfinite(x), axis=1)
        alive[:] = ok
        x_norm[ok, k] = np.linalg.norm(x[ok], axis=1)
        factors[ok, k] = _factor(params, t, y[:, 2 * n])[ok]
        if states is not None:
            states[ok, k] = x[ok]
        if w_norm is not None and energy_weight is not None and ok.any():
            e, v = x[ok, :n], x[ok, n:]
            H = dyn.H_batch(q_d[None, :] + e)
            w2 = np.einsum("mi,ij,mj->m", e, energy_weight, e)
            w2 += np.einsum("mi,mij,mj->m", v, H, v)
            w_norm[ok, k] = np.sqrt(np.maximum(w2, 0.0))
        speed[ok] = np.maximum(speed[ok], np.max(np.abs(x[ok, n:]) / v_max, axis=1))
        peak[ok] = np.maximum(peak[ok], np.abs(x[ok]))
        q = q_d + x[ok, :n]
        box[ok] |= np.any((q < q_min) | (q > q_max), axis=1)

    with np.errstate(over="ignore", invalid="ignore"):  # a diverging scenario overflows
        record(0, y, 0.0)

        def hold(t: float, h: float, y: np.ndarray) -> None:
            held[:] = [_held_inputs(params, t, h, y[:, :n], y[:, n : 2 * n], eps)]

        advance, commit = _stepper(plan, rhs, hold, y, params, dt, B)
        t_end = steps * dt if plan is None or plan.method == "rk4" else plan.horizon_s
        times, k = [0.0], 0
        while k < steps and (plan is None or plan.method == "rk4" or times[-1] < t_end):
            energy_rate = np.einsum("mi,ij,mj->m", y[:, :n], B, y[:, n : 2 * n])
            t, y = advance(k, times[-1], y, t_end)
            y[~alive] = np.nan
            after = np.einsum("mi,ij,mj->m", y[:, :n], B, y[:, n : 2 * n])
            reset = switching & (energy_rate < 0) & (after >= 0)
            y[reset, 2 * n] = 1.0
            clamp = y[:, 2 * n] > cap
            y[:, 2 * n] = np.minimum(y[:, 2 * n], cap)
            commit(y, reset | clamp)
            record(k + 1, y, t)
            times.append(t)
            k += 1
            if k % every == 0:
                report_progress(progress, k, steps, "falsifying")
    keep = slice(0, k + 1)
    return BatchRun(
        t=np.arange(steps + 1) * dt if plan is None or plan.method == "rk4" else np.array(times),
        x_norm=x_norm[:, keep],
        speed_ratio=speed,
        box_exit=box,
        states=None if states is None else states[:, keep],
        factors=factors[:, keep],
        w_norm=None if w_norm is None else w_norm[:, keep],
        joint_peak=np.where(alive[:, None], peak, np.nan),
        work=_work(plan, k, times, advance),
    )


def _stepper(
    plan: IntegrationPlan | None,
    rhs: Callable[[float, np.ndarray], np.ndarray],
    hold: Callable[[float, float, np.ndarray], None],
    y0: np.ndarray,
    params: dict[str, np.ndarray],
    dt: float,
    B: np.ndarray,
) -> tuple[Any, Callable[[np.ndarray, np.ndarray], None]]:
    """``advance(k, t, y, t_end) -> (t', y')`` and ``commit(y, changed rows)`` of the method."""
    if plan is None or plan.method == "rk4":

        def rk4(k: int, _t: float, y: np.ndarray, _t_end: float) -> tuple[float, np.ndarray]:
            out: np.ndarray = rk4_step(rhs, k * dt, y, dt)
            return (k + 1) * dt, out

        return rk4, lambda _y, _rows: None
    assert plan.rtol is not None
    n = (y0.shape[1] - 1) // 2
    # the batch's scale: its largest initial state or static deflection d / K_lo, per unit
    lam = float(np.min(np.linalg.eigvalsh(0.5 * (B + B.T))))
    scale = max(
        float(np.max(np.abs(params["x0"]), initial=0.0)),
        float(np.max(params["d_bar"], initial=0.0)) / lam,
    )
    scale = scale if scale > 0 else 1.0
    atol = np.concatenate([np.full(2 * n, plan.rtol * scale), [plan.rtol]])
    # switched inputs are held per step: at least 4 steps per half period of a square wave
    square = params["d_freq"][(params["d_kind"] == 2) & (params["d_bar"] > 0)]
    w_sq = float(np.max(square, initial=0.0))
    h_max = plan.dt if w_sq == 0 else min(plan.dt, math.pi / w_sq / 4.0)
    solver = RadauBatch(rhs, 0.0, y0, rtol=plan.rtol, atol=atol, h_max=h_max, hold=hold)

    def radau(_k: int, _t: float, _y: np.ndarray, t_end: float) -> tuple[float, np.ndarray]:
        solver.step(t_end, h_min=1e-12 * t_end)
        blown = np.max(np.abs(solver.y[:, : 2 * n]), axis=1) > BLOWUP * scale
        if blown.any():
            solver.drop(blown)
        return solver.t, solver.y.copy()

    radau.solver = solver  # type: ignore[attr-defined]  # for the work count
    radau.scale = scale  # type: ignore[attr-defined]
    return radau, solver.replace


def _work(plan: IntegrationPlan | None, k: int, times: list[float], advance: Any) -> dict[str, Any]:
    """What the integration did: the method, its steps and (stiff) its Newton work."""
    if plan is None or plan.method == "rk4":
        return {"method": "rk4", "steps": k, "rhs_evaluations": 4 * k}
    steps = np.diff(times)
    return {
        "method": plan.method,
        **advance.solver.work.to_dict(),
        "rtol": plan.rtol,
        "atol_state": plan.rtol * advance.scale,
        "horizon_reached_s": times[-1],
        "step_min_s": float(np.min(steps)) if steps.size else 0.0,
        "step_max_s": float(np.max(steps)) if steps.size else 0.0,
    }
