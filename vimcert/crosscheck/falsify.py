"""``falsify_gains``: a worst-case simulation search inside a certificate's assumptions.

For an ``iss`` or ``iss-weighted`` design the search runs every scenario of :mod:`.families` (stiffness inside the
envelope and rate, disturbances within the certified bound, initial states on the boundary
of the certified region) on the full closed loop (:mod:`.batch`) and compares the measured
``|x(t)|`` with the certified ISS bound at every sample (:class:`.claim.IssBound`). A
scenario above its bound, or leaving the region the certificate says it stays in, is a
**violation**: the certificate (or the file's bound) is wrong, and ``ok`` is False; so is a
divergence found inside the file's assumptions.

For every condition it also runs the parametric-resonance search (:mod:`.divergence`). For
gains designed to the paper's (37) or (34) the rate is (12)'s, and the search is expected to
find divergence: a finding about the paper's Theorem 2, reported with the diverging system.

Deterministic: the families are fixed, the work is counted in scenarios and RK4 steps
(:class:`FalsifyBudget`), and nothing depends on the wall clock.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from vimcert.conditions.blocks import NUMPY, iss_matrices
from vimcert.conditions.registry import condition_class, missing_gains, names
from vimcert.crosscheck.batch import BatchRun, IntegrationPlan, integrate_batch, plan_integration
from vimcert.crosscheck.claim import (
    D_SAFETY,
    IssBound,
    StiffnessAssumption,
    iss_bound,
    set_point,
    stiffness_assumption,
)
from vimcert.crosscheck.divergence import DivergenceSearch, search_divergence
from vimcert.crosscheck.families import (
    RATE_SAFETY,
    REVERSAL,
    REVERSAL_TIMES,
    build_batch,
    closed_loop_modes,
    reversal_frequency,
)
from vimcert.crosscheck.joint_check import joint_check, merge_joints
from vimcert.crosscheck.worst_case import concat_runs, worst_case_steps, worst_case_tables
from vimcert.design.context import Context, gains_context
from vimcert.design.gainsfile import GainsFile, load_gains
from vimcert.errors import GainsError
from vimcert.io import to_jsonable
from vimcert.progress import ProgressFn, report_progress

__all__ = ["BOUND_TOLERANCE", "FalsificationResult", "FalsifyBudget", "falsify_gains"]

#: Relative slack on the bound for the integration error (RK4 at >= 40 steps per period).
BOUND_TOLERANCE = 1e-6


@dataclass(frozen=True)
class FalsifyBudget:
    """The work a falsification may do (counted, never timed).

    Attributes
    ----------
    max_scenarios
        Scenarios in the batch (the family product is strided down to this).
    steps
        RK4 steps of every scenario.
    worst_case_steps
        At most this many RK4 steps for the worst-case inputs (their own batch, over a
        horizon in which the slowest mode settles); None: three times ``steps``; 0 skips
        them. They run only for a file that states per-joint bounds (what they test).
    steps_per_period
        Steps per period of the fastest linearised mode (sets dt).
    divergence_steps
        Step budget of the parametric-resonance time-domain check.
    target_growth
        Growth of ``|x|`` that counts as divergence.
    """

    max_scenarios: int = 256
    steps: int = 4000
    worst_case_steps: int | None = None
    steps_per_period: int = 40
    divergence_steps: int = 60_000
    target_growth: float = 2.0

    @property
    def worst_case_cap(self) -> int:
        """The step cap of the worst-case batch (``worst_case_steps``, default ``3 steps``)."""
        return 3 * self.steps if self.worst_case_steps is None else self.worst_case_steps

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return {**self.__dict__, "worst_case_steps": self.worst_case_cap}


@dataclass(frozen=True)
class FalsificationResult:
    """A falsification's outcome.

    Attributes
    ----------
    condition
        The certificate falsified.
    robot
        The robot's name.
    stiffness
        The admissible stiffness schedules used.
    bound
        The certified ISS bound (None for the paper's conditions).
    d_bar
        Disturbance bound used (N m).
    scenarios
        One row per scenario: what it ran and what it measured.
    divergence
        The parametric-resonance search.
    work
        Scenarios, steps, dt, horizon.
    run
        The batch's samples (for plots; not serialised).
    wall_s
        Wall time (informative only).
    """

    condition: str
    robot: str
    stiffness: StiffnessAssumption
    bound: IssBound | None
    d_bar: float
    scenarios: list[dict[str, Any]]
    divergence: DivergenceSearch
    work: dict[str, Any]
    run: BatchRun | None = field(default=None, repr=False)
    wall_s: float = 0.0
    joints: dict[str, Any] | None = None

    @property
    def violations(self) -> list[dict[str, Any]]:
        """Scenarios above their certified bound (also a joint's) or outside the region."""
        joint = [] if self.joints is None else self.joints["violations"]
        return [s for s in self.scenarios if not s["ok"]] + joint

    @property
    def ok(self) -> bool:
        """No scenario contradicts the certificate and no schedule inside the file's
        assumptions diverges (for the paper's gains that divergence is the finding about
        Theorem 2, and still a stability claim the simulation broke: not ok)."""
        return not self.violations and not self.divergence.found

    @property
    def worst(self) -> dict[str, Any] | None:
        """The scenario closest to (or furthest above) its bound."""
        return max(self.scenarios, key=lambda s: s["ratio"]) if self.scenarios else None

    @property
    def verdict(self) -> str:
        """One phrase: what the simulation found."""
        if self.violations:
            return f"VIOLATION: {len(self.violations)} scenario(s) exceed the certified bound"
        if self.divergence.found:
            return "diverges inside the assumptions (finding)"
        if self.bound is None and condition_class(self.condition).has_region:
            return "no divergence found (the file states no ISS bound to test)"
        if self.bound is None:
            return "no divergence found"
        return "inside the certified bound"

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form (the ``simulation`` block of ``vimcert verify --simulate --json``)."""
        return to_jsonable(
            {
                "ok": self.ok,
                "verdict": self.verdict,
                "condition": self.condition,
                "robot": self.robot,
                "evidence": "sampled",
                "assumptions": {
                    "stiffness": self.stiffness.to_dict(),
                    "d_bar_Nm": self.d_bar,
                    "x0_norm": None if self.bound is None else self.bound.x0_max,
                    "norm": "|x| = sqrt(|e|^2 + |edot|^2) [rad, rad/s]"
                    + (
                        ""
                        if self.bound is None or self.bound.weight_floor is None
                        else "; and |x|_W = sqrt(e^T K_lo e + edot^T H(q) edot) [sqrt(J)]"
                        " against sqrt(w) times the bound"
                    ),
                },
                "certified_bound": None if self.bound is None else self.bound.to_dict(),
                "worst": self.worst,
                "violations": len(self.violations),
                "scenarios": self.scenarios,
                "divergence": self.divergence.to_dict(),
                "work": self.work,
                "joints": self.joints,
                "wall_s": self.wall_s,
            }
        )


def _condition(gf: GainsFile, condition: str | None) -> str:
    if condition is not None:
        return condition
    # the first condition that states a region (and whose constants the file gives)
    listed = gf.conditions or (names(has_region=True) if gf.gains.alpha is None else ())
    for name in listed:
        if condition_class(name).has_region and not missing_gains(name, gf.gains):
            return name
    if gf.conditions:
        return gf.conditions[0]
    raise GainsError("the gains file names no condition to falsify")


def _scenario_verdicts(
    batch: Any, run: BatchRun, bound: IssBound, x0_norms: np.ndarray, d_bars: np.ndarray
) -> list[dict[str, Any]]:
    """One row per scenario: its worst ratio to the certified bound and whether it holds."""
    rows = []
    weighted = bound.weight_floor is not None and run.w_norm is not None
    for m, name in enumerate(batch.names):
        B = bound.at(run.t, float(x0_norms[m]), float(d_bars[m]))
        x = run.x_norm[m]
        diverged = bool(np.any(~np.isfinite(x)))
        ratio_t = np.where(np.isfinite(x), x / B, np.inf)
        extra: dict[str, Any] = {}
        if weighted:
            assert run.w_norm is not None and bound.weight_floor is not None
            # the proved form |x|_W <= sqrt(w) B(t) (claim module docstring); its ratio is
            # >= the Euclidean one whenever |x|_W >= sqrt(w)|x| holds, so the max is the test
            B_w = math.sqrt(bound.weight_floor) * B
            x_w = run.w_norm[m]
            ratio_w = np.where(np.isfinite(x_w), x_w / B_w, np.inf)
            kw = int(np.argmax(ratio_w))
            extra = {
                "worst_abs_x_W": float(np.nanmax(x_w)),
                "bound_W_at_worst": float(B_w[kw]),
                "ratio_W": float(ratio_w[kw]),
                "ratio_euclidean": float(np.max(ratio_t)),
            }
            ratio_t = np.maximum(ratio_t, ratio_w)
        k = int(np.argmax(ratio_t))
        ratio = float(ratio_t[k])
        left = bool(run.speed_ratio[m] > 1.0 or run.box_exit[m])
        rows.append(
            {
                "scenario": name,
                **batch.describe[m],
                "x0": batch.x0[m].tolist(),
                "x0_norm": float(x0_norms[m]),
                "d_sup_Nm": float(d_bars[m]),
                "worst_abs_x": float(np.nanmax(x)),
                "t_worst_s": float(run.t[k]),
                "bound_at_worst": float(B[k]),
                "ratio": ratio,
                **extra,
                "max_speed_over_vmax": float(run.speed_ratio[m]),
                "left_region": left,
                "diverged": diverged,
                "ok": bool(ratio <= 1.0 + BOUND_TOLERANCE and not left and not diverged),
            }
        )
    return rows


def falsify_gains(
    source: GainsFile | str | os.PathLike[str],
    *,
    condition: str | None = None,
    budget: FalsifyBudget | None = None,
    bound: IssBound | None = None,
    context: Context | None = None,
    progress: ProgressFn | None = None,
) -> FalsificationResult:
    """Search a gains file's certificate for a trajectory that contradicts it.

    Long on purpose: the search's phases in order (load, bound, scenario families,
    divergence, verdict), each a few lines.

    Parameters
    ----------
    source
        A gains file path or a loaded :class:`GainsFile`.
    condition
        The certificate to falsify (default: ``iss`` if claimed, else the first claimed).
    budget
        Work budget.
    bound
        The ISS bound to test (default: the file's ``iss`` block); tests pass a wrong one to
        show the check can fail.
    context
        A preloaded robot/dynamics/workspace.
    progress
        Progress callback.

    Returns
    -------
    FalsificationResult

    Examples
    --------
    >>> from pathlib import Path
    >>> path = Path(__file__).parents[2] / "examples" / "park-choi-2link.yaml"
    >>> r = falsify_gains(path, budget=FalsifyBudget(divergence_steps=100))
    >>> r.condition, r.divergence.found, r.ok
    ('paper-eq37', False, True)
    """
    started = time.perf_counter()
    budget = budget or FalsifyBudget()
    gf = source if isinstance(source, GainsFile) else load_gains(source)
    name = _condition(gf, condition)
    ctx = context or gains_context(gf)
    ws, dyn, g = ctx.ws, ctx.dyn, gf.gains
    stiffness = stiffness_assumption(gf, name)
    q_d = set_point(gf, ws.q_min, ws.q_max)
    H_d = dyn.H_batch(q_d[None, :])[0]
    modes = closed_loop_modes(0.5 * (H_d + H_d.T), stiffness.base)
    D = 0.5 * (g.D + g.D.T)
    report_progress(progress, 0, 2, "falsify: parametric resonance")
    divergence = search_divergence(
        dyn,
        ws,
        q_d,
        D,
        stiffness,
        modes,
        g.alpha if condition_class(name).parameter == "alpha" else None,
        target_growth=budget.target_growth,
        steps_per_period=budget.steps_per_period // 2 + 4,
        max_steps=budget.divergence_steps,
    )
    if bound is None and condition_class(name).has_region:
        bound = iss_bound(gf, name)
    sweep = _ScenarioSweep([], None, None, {}, 0.0)
    if bound is not None:
        sweep = _scenario_sweep(gf, ctx, stiffness, modes, q_d, H_d, D, bound, budget, progress)
    report_progress(progress, 2, 2, "falsify: done")
    return FalsificationResult(
        condition=name,
        robot=ctx.robot.name,
        stiffness=stiffness,
        bound=bound,
        d_bar=sweep.d_bar,
        scenarios=sweep.rows,
        divergence=divergence,
        work={"budget": budget.to_dict(), **sweep.work},
        run=sweep.run,
        wall_s=time.perf_counter() - started,
        joints=sweep.joints,
    )


@dataclass(frozen=True)
class _ScenarioSweep:
    """The scenario families run against the certified bound.

    Attributes
    ----------
    rows
        One verdict per scenario (:func:`_scenario_verdicts`).
    joints
        The per-joint check (:func:`joint_check`).
    run
        The batch's samples.
    work
        Set point, scenarios, steps, dt and horizon.
    d_bar
        Disturbance bound used (N m).
    """

    rows: list[dict[str, Any]]
    joints: dict[str, Any] | None
    run: BatchRun | None
    work: dict[str, Any]
    d_bar: float


def _scenario_sweep(
    gf: GainsFile,
    ctx: Context,
    stiffness: StiffnessAssumption,
    modes: Any,
    q_d: np.ndarray,
    H_d: np.ndarray,
    D: np.ndarray,
    bound: IssBound,
    budget: FalsifyBudget,
    progress: ProgressFn | None,
) -> _ScenarioSweep:
    """Run every scenario family on the full closed loop and compare with the bound.

    The worst-case inputs (:func:`worst_case_table`) run as a second batch over a horizon
    long enough for the slowest mode to settle (:func:`worst_case_steps`), the others over
    ``budget.steps``; only when the file states per-joint bounds, the peaks they target.
    """
    ws, dyn, g = ctx.ws, ctx.dyn, gf.gains
    d_bar = D_SAFETY * bound.d_max
    eps = float(g.eps or 0.0)
    zero = np.zeros_like(H_d)
    P = iss_matrices(stiffness.base, stiffness.base, D, H_d, zero, eps, NUMPY)[0]
    full = build_batch(stiffness, modes, d_bar, bound.x0_max, P, budget.max_scenarios)
    is_table = np.asarray(full.d_target, dtype=int) >= 0
    batch, table_batch = (
        full.subset(np.flatnonzero(~is_table)),
        full.subset(np.flatnonzero(is_table)),
    )
    p = batch.arrays()
    f_top = float(np.max(full.arrays()["f_cap"]))
    w_top = float(modes.frequencies.max()) * math.sqrt(f_top)
    # resolve the fastest mode; RK4 also needs h D/H <= 1/2, which a stiff wrist makes tiny
    plan = plan_integration(
        H_d, D, stiffness.base, 2.0 * math.pi / w_top / budget.steps_per_period, budget.steps
    )
    for when, late in REVERSAL_TIMES:
        w_rev = reversal_frequency(H_d, D, stiffness.base, plan.horizon_s, late)
        tag = f"({when})"
        rev = [
            r["disturbance"].startswith(REVERSAL) and r["disturbance"].endswith(tag)
            for r in batch.describe
        ]
        p["d_freq"] = np.where(rev, w_rev, p["d_freq"])
    report_progress(progress, 1, 2, f"falsify: {len(full)} scenarios")

    def run_batch(params: dict[str, np.ndarray], how: IntegrationPlan) -> BatchRun:
        return integrate_batch(
            dyn,
            q_d,
            D,
            stiffness.base,
            RATE_SAFETY * stiffness.rate,
            params,
            eps=eps,
            dt=how.dt,
            steps=how.steps,
            v_max=ws.v_max,
            q_min=ws.q_min,
            q_max=ws.q_max,
            energy_weight=None if bound.weight_floor is None else stiffness.base,
            plan=how,
        )

    run = run_batch(p, plan)
    rows = _scenario_verdicts(batch, run, bound, np.linalg.norm(p["x0"], axis=1), p["d_bar"])
    joints = joint_check(gf, batch, run, p, BOUND_TOLERANCE)
    work: dict[str, Any] = {
        "q_d": q_d.tolist(),
        "scenarios": len(batch),
        "steps": run.work["steps"],
        "dt_s": plan.dt,
        "horizon_s": float(run.t[-1]),
        "integrator": {**plan.to_dict(), "step_budget": plan.steps, **run.work},
    }
    # the worst-case inputs are tables on RK4's fixed grid; a stiff batch (Radau's adaptive
    # steps) runs the families only, and its work record says so
    if plan.method != "rk4" and len(table_batch):
        work["worst_case"] = {"scenarios": 0, "skipped": "stiff batch: no fixed step grid"}
    elif len(table_batch) and budget.worst_case_cap > 0 and joints is not None:
        dt = plan.dt
        steps = worst_case_steps(H_d, D, stiffness.base, dt, budget.steps, budget.worst_case_cap)
        pt = table_batch.arrays()
        worst_case_tables(table_batch, pt, H_d, D, stiffness.base, dt, steps)
        run_t = run_batch(pt, replace(plan, steps=steps, horizon_s=steps * dt))
        rows += _scenario_verdicts(
            table_batch, run_t, bound, np.linalg.norm(pt["x0"], axis=1), pt["d_bar"]
        )
        joints = merge_joints(joints, joint_check(gf, table_batch, run_t, pt, BOUND_TOLERANCE))
        run = concat_runs(run, run_t)  # one row per scenario, as the rows are ordered
        work["scenarios"] += len(table_batch)
        work["worst_case"] = {
            "scenarios": len(table_batch),
            "steps": steps,
            "horizon_s": steps * dt,
        }
    return _ScenarioSweep(rows, joints, run, work, d_bar)
