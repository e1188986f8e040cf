"""A sampled-data control loop: the stiffness is decided once per control period by a filter.

The plant and controller (6) are the closed loop of :mod:`vimcert.simulate` (full
rigid-body dynamics, RK4 on the scenario's own step). Every control period ``T``
(1 ms: a 1 kHz loop):

1. the requested stiffness is advanced by the paper's rule (26) evaluated on the measured
   state (:class:`vimcert.simulate.policies.PaperUpdateRule`, with the true external torque
   and Hdot): ``R_{k+1} = R_k + T Kdot_26``; the request is the rule's own schedule,
   whatever the filter applied;
2. a filter turns ``R_{k+1}`` into the stiffness applied over the next period: ``none`` (the
   request itself, as rule (26) asks), ``safe`` (:class:`vimcert.runtime.SafeStiffness`,
   in C when a compiler is available, bit-identical to Python) or ``tank``
   (:class:`vimcert.runtime.EnergyTank`);
3. the plant is integrated over the period with that stiffness held, as a real 1 kHz
   controller holds its gains.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vimcert.progress import ProgressFn, report_progress
from vimcert.runtime.filter import SafeStiffness
from vimcert.runtime.tank import EnergyTank

__all__ = ["FILTERS", "SampledRun", "run_sampled"]

#: The filters :func:`run_sampled` knows.
FILTERS = ("none", "safe", "tank")


@dataclass(frozen=True)
class SampledRun:
    """One sampled-data run, per control tick ``k = 0..N``.

    Attributes
    ----------
    t
        Tick times [s].
    q, qdot, e
        Joint positions [rad], speeds [rad/s] and error ``q - q_d`` [rad].
    K
        The stiffness applied from tick k on [N m/rad] (``K[0] = K0``).
    request
        The requested stiffness at tick k [N m/rad].
    tank
        The tank's energy [J] (the ``tank`` filter), else NaN.
    completed
        Whether the state stayed finite to the end.
    filter
        The filter's name.
    dt
        The control period [s].
    """

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    e: np.ndarray
    K: np.ndarray
    request: np.ndarray
    tank: np.ndarray
    completed: bool
    filter: str
    dt: float


def _safe_filter(gains: Any) -> Any:
    """The C filter when it can be compiled, else the Python one (the same numbers)."""
    from vimcert.cbuild import find_compiler

    flt = SafeStiffness.from_gains(gains)
    if find_compiler() is None:
        return flt
    from vimcert.runtime.csource import CFilter

    return CFilter(flt)


def run_sampled(
    spec: dict[str, Any],
    gains: Any,
    filter_name: str,
    *,
    t_end: float,
    control_dt: float = 1e-3,
    tank: dict[str, float] | None = None,
    progress: ProgressFn | None = None,
) -> SampledRun:
    """Run a scenario's task with rule (26) requests through a filter.

    Long on purpose: the control loop in one piece: what is sampled, filtered, held and
    integrated each control period, in that order.

    Parameters
    ----------
    spec
        A scenario mapping (its robot, gains, targets, force, rule (26)'s alpha and
        epsilon; its own ``dt`` is the integration step and must divide ``control_dt``).
    gains
        A :class:`vimcert.conditions.Gains`: the envelope and rate of the ``safe`` filter,
        ``K_lo`` as the tank's constant part.
    filter_name
        One of :data:`FILTERS`.
    t_end
        Horizon [s].
    control_dt
        The control period [s].
    tank
        ``T0``, ``T_min``, ``T_max`` of the tank [J].
    progress
        Progress callback.
    """
    from vimcert.simulate.integrate import rk4_step
    from vimcert.simulate.policies import PaperUpdateRule
    from vimcert.simulate.scenarios import build_scenario

    if filter_name not in FILTERS:
        raise ValueError(f"unknown filter {filter_name!r}")
    rule_spec = spec.get("policy") or {}
    rule = PaperUpdateRule(float(spec.get("alpha", 0.75)), float(rule_spec.get("epsilon", 0.1)))
    base = dict(spec, policy={"kind": "constant"})
    sc = build_scenario(base, t_end=t_end)
    loop = sc.loop
    n = loop.n
    sub = max(1, round(control_dt / sc.dt))
    h = control_dt / sub
    ticks = round(t_end / control_dt)
    flt: Any = None
    tk: EnergyTank | None = None
    if filter_name == "safe":
        flt = _safe_filter(gains)
    elif filter_name == "tank":
        cfg = {"T0": 1.0, "T_min": 0.01, "T_max": 2.0, **(tank or {})}
        tk = EnergyTank(np.array(gains.k_lo, float), loop.D, cfg["T0"], cfg["T_min"], cfg["T_max"])
    K = np.array(loop.K0, dtype=float)
    if flt is not None:
        K = np.array(flt.K, dtype=float)
    elif tk is not None:
        K = tk.K.copy()
    R = np.array(loop.K0, dtype=float)
    x = sc.x0.copy()
    out_q = np.full((ticks + 1, n), np.nan)
    out_v = np.full((ticks + 1, n), np.nan)
    out_e = np.full((ticks + 1, n), np.nan)
    out_K = np.full((ticks + 1, n, n), np.nan)
    out_R = np.full((ticks + 1, n, n), np.nan)
    out_T = np.full(ticks + 1, np.nan)
    completed = True
    every = max(1, ticks // 100)
    for k in range(ticks + 1):
        t = k * control_dt
        theta, v = x[:n], x[n : 2 * n]
        held = loop.held(t + 0.5 * h)
        e = theta - held.q_d
        out_q[k], out_v[k], out_e[k], out_K[k], out_R[k] = theta, v, e, K, R
        out_T[k] = tk.T if tk is not None else np.nan
        if k == ticks:
            break
        d = loop.external_torque(theta, held)
        Hdot = loop.controller.hdot(theta, v)
        with np.errstate(over="ignore", invalid="ignore"):
            R = R + control_dt * rule.kdot(R, e, v, d, Hdot)
        if flt is not None:
            K = np.array(flt.step(R, control_dt), dtype=float)
        elif tk is not None:
            K = tk.step(R, control_dt, e, v)
        else:
            K = np.array(R, dtype=float)
        loop.K0 = K  # a constant-stiffness loop reads its stiffness here: held this period
        with np.errstate(over="ignore", invalid="ignore"):
            for j in range(sub):
                tj = t + j * h
                hj = loop.held(tj + 0.5 * h)

                def f(_t: float, y: np.ndarray, hj: Any = hj) -> np.ndarray:
                    return loop.rhs(y, hj)

                x = rk4_step(f, tj, x, h)
        if not np.all(np.isfinite(x)):
            completed = False
            break
        if k % every == 0:
            report_progress(progress, k, ticks, f"sampled loop ({filter_name})")
    return SampledRun(
        t=np.arange(ticks + 1) * control_dt,
        q=out_q,
        qdot=out_v,
        e=out_e,
        K=out_K,
        request=out_R,
        tank=out_T,
        completed=completed,
        filter=filter_name,
        dt=control_dt,
    )
