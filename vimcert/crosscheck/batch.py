"""All scenarios of a falsification integrated at once: ``H(q_d + e) e'' + D e' + f(t) B e = d``.

This is the closed loop (9) of controller (6) about a set point (the one the certificates
are about), on the full configuration-dependent inertia (vimcert's CasADi CRBA, tested
against Pinocchio), vectorised over the batch: one ``H`` evaluation and one batched solve per
RK4 stage (:func:`vimcert.simulate.integrate.rk4_step`) for every scenario together.

The state per scenario is ``(e, e', f)``; ``f`` is the stiffness factor of the switching law
(``f' = r f`` below its cap, reset to 1 between steps when ``e^T B e`` passes a minimum,
clamped to its cap). Between steps these are drops of K, which the one-sided rate bound
allows. Inputs that switch inside a step (square waves, feedback) enter RK4's stages as
values of modulus ``<= d_bar``, so the applied input stays within the bound.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vimcert.progress import ProgressFn, report_progress
from vimcert.simulate.integrate import rk4_step

__all__ = ["BatchRun", "integrate_batch"]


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


def _factor(p: dict[str, np.ndarray], t: float, f_state: np.ndarray) -> np.ndarray:
    closed = p["f0"] + p["amp"] * (1.0 + np.cos(2.0 * p["w"] * t))
    return np.where(p["k_kind"] == 0, closed, f_state)


def _disturbance(
    p: dict[str, np.ndarray], t: float, e: np.ndarray, v: np.ndarray, eps: float
) -> np.ndarray:
    kind, bar = p["d_kind"], p["d_bar"][:, None]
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
        Fixed RK4 step (s) and the number of steps (the work budget).
    v_max, q_min, q_max
        The region, for the exit checks.
    keep_states
        Also return every state (small batches only).
    energy_weight
        ``K_lo`` of the energy norm ``|x|_W`` to record (one more ``H`` evaluation per
        sample), or None.
    progress
        Progress callback.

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

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        e, v, f_state = y[:, :n], y[:, n : 2 * n], y[:, 2 * n]
        f = _factor(params, t, f_state)
        H = dyn.H_batch(q_d[None, :] + e)
        force = _disturbance(params, t, e, v, eps) - v @ D.T - f[:, None] * (e @ B.T)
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
        for k in range(steps):
            t = k * dt
            energy_rate = np.einsum("mi,ij,mj->m", y[:, :n], B, y[:, n : 2 * n])
            y = rk4_step(rhs, t, y, dt)
            y[~alive] = np.nan
            after = np.einsum("mi,ij,mj->m", y[:, :n], B, y[:, n : 2 * n])
            reset = switching & (energy_rate < 0) & (after >= 0)
            y[reset, 2 * n] = 1.0
            y[:, 2 * n] = np.minimum(y[:, 2 * n], cap)
            record(k + 1, y, t + dt)
            if k % every == 0:
                report_progress(progress, k, steps, "falsifying")
    return BatchRun(
        t=np.arange(steps + 1) * dt,
        x_norm=x_norm,
        speed_ratio=speed,
        box_exit=box,
        states=states,
        factors=factors,
        w_norm=w_norm,
        joint_peak=np.where(alive[:, None], peak, np.nan),
    )
