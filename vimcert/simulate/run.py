"""Run a scenario: integrate, log, summarise, and optionally check convergence at dt/2."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vimcert.progress import ProgressFn
from vimcert.robot import JointSelection
from vimcert.simulate.integrate import integrate
from vimcert.simulate.log import SimulationLog, build_log
from vimcert.simulate.scenarios import Scenario, build_scenario, scenario_spec
from vimcert.simulate.summary import summarise

__all__ = ["SimulationResult", "convergence_report", "rk4_step_limit", "run_scenario", "simulate"]

#: Summary figures that are timings, not results (left out of the convergence check).
_TIMINGS = {
    "wall_s",
    "wall_integrate_s",
    "realtime_factor",
    "realtime_factor_integrate",
    "dt",
    "steps",
}


@dataclass(frozen=True)
class SimulationResult:
    """A finished run.

    Attributes
    ----------
    summary
        The summary dict (see :func:`vimcert.simulate.summary.summarise`).
    log
        Every logged array.
    scenario
        The scenario that ran.
    convergence
        The dt/2 comparison, when requested.
    """

    summary: dict[str, Any]
    log: SimulationLog
    scenario: Scenario = field(repr=False)
    convergence: dict[str, Any] | None = None

    @property
    def holds(self) -> bool:
        """Whether the run completed and its checks held (see :mod:`.summary`)."""
        return bool(self.summary["holds"]) and (
            self.convergence is None or bool(self.convergence["ok"])
        )

    def to_dict(self) -> dict[str, Any]:
        """The summary, plus the convergence report when there is one."""
        out = dict(self.summary)
        if self.convergence is not None:
            out["convergence"] = self.convergence
        return out


def rk4_step_limit(scenario: Scenario) -> float:
    """A step bound for RK4 from the closed loop linearised at the start.

    The linearisation of ``H e'' + D e' + K e = 0`` at ``q(0)`` has the eigenvalues of
    ``[[0, I], [-H^-1 K, -H^-1 D]]``; RK4 is stable for ``|lambda dt| <~ 2.78``. Light links
    (a wrist with 1e-4 kg m^2) make this bound small, and a stiffness that grows lowers it.
    """
    n = scenario.loop.n
    theta0 = scenario.x0[:n]
    H = scenario.loop.plant.mass(theta0)
    Hinv = np.linalg.inv(H)
    A = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-Hinv @ scenario.loop.K0, -Hinv @ scenario.loop.D]]
    )
    return float(2.78 / np.abs(np.linalg.eigvals(A)).max())


def simulate(
    scenario: Scenario, progress: ProgressFn | None = None, backend: str = "auto"
) -> SimulationResult:
    """Integrate and log one assembled scenario.

    Parameters
    ----------
    scenario
        From :func:`vimcert.simulate.scenarios.build_scenario`.
    progress
        Progress callback.
    backend
        ``"pinocchio"`` (the Python loop over Pinocchio), ``"casadi"`` (compiled), or
        ``"auto"`` (CasADi when the scenario supports it and a C compiler is on PATH, else
        Pinocchio).
    """
    from vimcert.cbuild import find_compiler
    from vimcert.simulate.fast import fast_supported, integrate_fast

    use_fast = backend == "casadi" or (
        backend == "auto" and fast_supported(scenario) and find_compiler() is not None
    )
    started = time.perf_counter()
    if use_fast:
        times, states, cols, loop_s = integrate_fast(scenario, progress=progress)
    else:
        times, states = integrate(
            scenario.loop,
            scenario.x0,
            scenario.t_end,
            scenario.dt,
            scenario.integrator,
            rtol=scenario.rtol,
            atol=scenario.atol,
            progress=progress,
        )
        cols = None
        loop_s = time.perf_counter() - started
    log = build_log(
        scenario.loop, times, states, scenario.alpha, scenario.iss_eps, progress, cols=cols
    )
    wall = time.perf_counter() - started
    summary = summarise(
        log,
        scenario=scenario.name,
        policy=scenario.loop.policy,
        # the log ends early when a sample (state, or K, Hdot it implies) is not finite
        completed=bool(np.all(np.isfinite(states))) and log.t.size == times.size,
        dt=scenario.dt,
        t_end=scenario.t_end,
        wall_s=wall,
        wall_integrate_s=loop_s,
        extra={
            "robot": scenario.robot.name,
            "integrator": scenario.integrator,
            "backend": "casadi" if use_fast else "pinocchio",
            "torque_source": scenario.loop.torque_source,
            "controller_mass_scale": float(
                (scenario.spec.get("controller") or {}).get("mass_scale", 1.0)
            ),
            "alpha": scenario.alpha,
            "iss_eps": scenario.iss_eps,
            **_locked(scenario),
            "targets_q": scenario.targets_q,
            "notes": list(scenario.spec.get("notes") or []),
            "dt_rk4_limit_at_start": rk4_step_limit(scenario),
        },
    )
    return SimulationResult(summary=summary, log=log, scenario=scenario)


def _flatten(d: dict[str, Any], prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        elif isinstance(v, bool):
            continue
        elif isinstance(v, int | float) and k not in _TIMINGS:
            out[key] = float(v)
    return out


def convergence_report(
    coarse: dict[str, Any], fine: dict[str, Any], tol: float = 0.01
) -> dict[str, Any]:
    """Change of every numeric summary figure from dt to dt/2.

    A figure counts as converged when its change is within ``tol`` relative (or ``tol`` times
    the larger of the two values' scale for figures near zero). Fractions of violated samples
    and the margins near a switching boundary converge slowly, so the report lists every
    figure and flags the ones that changed by more than ``tol``.
    """
    a, b = _flatten(coarse), _flatten(fine)
    figures: dict[str, dict[str, float]] = {}
    unconverged = []
    for key in sorted(set(a) & set(b)):
        change = b[key] - a[key]
        scale = max(abs(a[key]), abs(b[key]), 1e-12)
        rel = abs(change) / scale
        figures[key] = {"dt": a[key], "dt_half": b[key], "change": change, "rel_change": rel}
        if rel > tol and abs(change) > 1e-9:
            unconverged.append(key)
    return {
        "dt": coarse["dt"],
        "dt_half": fine["dt"],
        "tolerance": tol,
        "figures": figures,
        "unconverged": unconverged,
        "ok": not unconverged,
    }


def _locked(scenario: Scenario) -> dict[str, Any]:
    """The summary's ``locked`` entry, only when ``--lock``/``--joints`` reduced the robot."""
    locked = getattr(scenario.robot, "locked", ())
    return {"locked": dict(locked)} if locked else {}


def run_scenario(
    name_or_spec: str | Path | dict[str, Any],
    *,
    dt: float | None = None,
    policy: str | None = None,
    t_end: float | None = None,
    check_convergence: bool = False,
    backend: str = "auto",
    progress: ProgressFn | None = None,
    select: JointSelection | None = None,
) -> SimulationResult:
    """Run a named scenario, a YAML file or a scenario mapping.

    Parameters
    ----------
    name_or_spec
        ``park-choi-fig3``, ``park-choi-fig5``, a YAML path, or a mapping.
    dt, policy, t_end
        Overrides.
    check_convergence
        Rerun at dt/2 and report the change in every summary figure.
    backend
        See :func:`simulate`.
    progress
        Progress callback.
    select
        Joints to lock or keep (``--lock``, ``--joints``) in the scenario's robot; the
        scenario's vectors and matrices then follow the free joints.

    Examples
    --------
    >>> r = run_scenario("park-choi-fig3", t_end=0.05)
    >>> r.summary["steps"], r.log.K.shape
    (50, (51, 2, 2))
    """
    spec = dict(name_or_spec) if isinstance(name_or_spec, dict) else scenario_spec(name_or_spec)
    scenario = build_scenario(spec, dt=dt, policy=policy, t_end=t_end, select=select)
    result = simulate(scenario, progress, backend)
    if not check_convergence:
        return result
    half = build_scenario(spec, dt=scenario.dt / 2, policy=policy, t_end=t_end, select=select)
    fine = simulate(half, progress, backend)
    return SimulationResult(
        summary=result.summary,
        log=result.log,
        scenario=scenario,
        convergence=convergence_report(result.summary, fine.summary),
    )
