"""The certified filter against the energy tank (and rule (26) unfiltered), on two tasks.

:func:`compare_filters` runs the sampled 1 kHz loop (:mod:`vimcert.runtime.sampled`) with
rule (26) requests through each filter, on

* ``fig3``: the paper's Fig. 3 task (planar2, scenario ``park-choi-fig3``) with the
  certified requirement of :func:`vimcert.simulate.certified.fig3_gains` (``90 I <= K <=
  240 I``, ``mu = 1 1/s``; :func:`~vimcert.simulate.certified.certify_fig3` proves it over the
  workspace), over a horizon ten times the paper's (the square-wave force keeps acting);
* ``ur5``: the paper's Fig. 5 arm and load (UR5, 5 kg weight, ``K0 = 80 I``, ``D = 0.8 I``)
  with its set point moved every second (``pi/4``, ``-pi/4``, ``0`` on every joint) and the
  envelope ``40 I <= K <= 160 I``, ``mu = 1 1/s``, a requirement *not* certified here (the
  certified ``iss`` design of the 6-DoF arm takes over ten minutes: ``vimcert bench --area
  design``); the hypotheses are what a certificate of it would assume.

Per run: tracking error, the share of the request delivered
(``1 - ||K - sym(R)||_F / ||sym(R)||_F``, mean over ticks, floored at 0), the share of
periods on which the certificate's hypotheses on K hold
(:func:`vimcert.runtime.hypotheses.schedule_margins`, the code the simulation's margins
use), the share of ticks inside the certified region (joint and speed box), and, for
stability over the long horizon, the largest ``|x| = |(e, qdot)|`` over its last tenth.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from vimcert.conditions import Gains
from vimcert.progress import ProgressFn
from vimcert.runtime.hypotheses import hypotheses_hold, schedule_margins
from vimcert.runtime.sampled import FILTERS, SampledRun, run_sampled

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "HORIZONS",
    "FilterComparison",
    "compare_filters",
    "comparison_figure",
    "run_metrics",
    "ur5_task",
]

#: Horizons [s] per task: (full, quick).
HORIZONS = {"fig3": (20.0, 2.0), "ur5": (6.0, 0.3)}
#: The tank's initial energy, switch-off level and cap [J] (the same on both tasks).
TANK = {"T0": 1.0, "T_min": 0.01, "T_max": 2.0}
_LABELS = {"none": "rule (26), unfiltered", "safe": "certified filter", "tank": "energy tank"}


def ur5_task() -> tuple[dict[str, Any], Gains, np.ndarray]:
    """The UR5 task: its scenario, the (uncertified) requirement and the speed box [rad/s]."""
    from vimcert.simulate.scenarios import scenario_spec

    spec = scenario_spec("park-choi-fig5")
    spec = copy.deepcopy(spec)
    spec["name"] = "ur5-setpoints"
    spec["targets"] = [
        {"t": 0.0, "q": [math.pi / 4] * 6},
        {"t": 1.0, "q": [-math.pi / 4] * 6},
        {"t": 2.0, "q": [0.0] * 6},
    ]
    n = 6
    gains = Gains(
        K0=80.0 * np.eye(n),
        D=0.8 * np.eye(n),
        mu=1.0,
        K_lo=40.0 * np.eye(n),
        K_hi=160.0 * np.eye(n),
    )
    return spec, gains, np.full(n, math.pi)


def run_metrics(
    run: SampledRun, gains: Gains, vmax: np.ndarray, q_min: np.ndarray, q_max: np.ndarray
) -> dict[str, Any]:
    """The comparison's figures of one run (module docstring), with units in the keys."""
    ok = np.isfinite(run.K).all(axis=(1, 2)) & np.isfinite(run.q).all(axis=1)
    last = int(np.flatnonzero(ok)[-1]) if ok.any() else 0
    K, q, v, e, R = (a[: last + 1] for a in (run.K, run.q, run.qdot, run.e, run.request))
    k_scale = float(np.abs(gains.k_hi).max())
    if K.shape[0] >= 2:
        held = hypotheses_hold(schedule_margins(K, run.dt, gains), k_scale)
        per = {key: val[: K.shape[0] - 1] for key, val in held.items()}
    else:
        per = {key: np.zeros(0, bool) for key in ("asymmetry", "envelope", "rate")}
    stiffness = per["asymmetry"] & per["envelope"] & per["rate"]
    region = np.all(np.abs(v) <= vmax[None], axis=1) & np.all((q >= q_min) & (q <= q_max), axis=1)
    both = stiffness & region[:-1] if stiffness.size else stiffness
    Rs = 0.5 * (R + np.swapaxes(R, 1, 2))
    with np.errstate(over="ignore", invalid="ignore"):
        rel = np.linalg.norm(K - Rs, axis=(1, 2)) / np.linalg.norm(Rs, axis=(1, 2))
    delivered = np.clip(1.0 - rel[1:], 0.0, 1.0)
    delivered = np.where(np.isfinite(delivered), delivered, 0.0)
    err = np.linalg.norm(e, axis=1)
    x = np.sqrt(err**2 + np.sum(v**2, axis=1))
    tail = max(1, x.size // 10)
    return {
        "filter": run.filter,
        "completed": bool(run.completed),
        "ticks": int(run.t.size - 1),
        "max_error_rad": float(err.max()),
        "rms_error_rad": float(np.sqrt(np.mean(err**2))),
        "delivered_share": float(delivered.mean()) if delivered.size else 0.0,
        "K_hypotheses_share": float(stiffness.mean()) if stiffness.size else 0.0,
        "asymmetry_share": float(per["asymmetry"].mean()) if stiffness.size else 0.0,
        "envelope_share": float(per["envelope"].mean()) if stiffness.size else 0.0,
        "rate_share": float(per["rate"].mean()) if stiffness.size else 0.0,
        "region_share": float(region.mean()),
        "all_hypotheses_share": float(both.mean()) if both.size else 0.0,
        "late_max_abs_x": float(x[-tail:].max()),
        "tank_min_J": float(np.nanmin(run.tank)) if np.isfinite(run.tank).any() else None,
    }


@dataclass(frozen=True)
class FilterComparison:
    """Every run and its figures.

    Attributes
    ----------
    runs
        ``{task: {filter: SampledRun}}``.
    metrics
        ``{task: {filter: dict}}`` (:func:`run_metrics`).
    tasks
        Per task: the horizon [s], whether the requirement is certified, the envelope.
    gains
        Per task, the requirement.
    """

    runs: dict[str, dict[str, SampledRun]]
    metrics: dict[str, dict[str, dict[str, Any]]]
    tasks: dict[str, dict[str, Any]]
    gains: dict[str, Gains]

    def table(self) -> list[dict[str, Any]]:
        """One row per (task, filter)."""
        return [
            {"task": task, "label": _LABELS[f], **m}
            for task, rows in self.metrics.items()
            for f, m in rows.items()
        ]


def compare_filters(
    *,
    quick: bool = False,
    horizons: dict[str, float] | None = None,
    certify: bool = True,
    progress: ProgressFn | None = None,
) -> FilterComparison:
    """Run rule (26) unfiltered, the certified filter and the energy tank on both tasks.

    Parameters
    ----------
    quick
        The quick horizons of :data:`HORIZONS` (2 s and 0.3 s) instead of the full ones.
    horizons
        Per-task overrides [s].
    certify
        Prove the Fig. 3 requirement over the workspace (``verify_gains``; a few seconds).
    progress
        Progress callback.

    Examples
    --------
    >>> c = compare_filters(horizons={"fig3": 0.2, "ur5": 0.02}, certify=False)
    >>> {r["label"]: r["K_hypotheses_share"] for r in c.table() if r["task"] == "fig3"}["certified filter"]
    1.0
    """
    from vimcert.robot import load_robot
    from vimcert.simulate.certified import FIG3_VMAX, certify_fig3, fig3_gains
    from vimcert.simulate.scenarios import scenario_spec

    chosen = {task: h[1] if quick else h[0] for task, h in HORIZONS.items()}
    chosen.update(horizons or {})
    fig3 = fig3_gains()
    ur5_spec, ur5_gains, ur5_vmax = ur5_task()
    tasks: dict[str, tuple[dict[str, Any], Gains, np.ndarray, str]] = {
        "fig3": (scenario_spec("park-choi-fig3"), fig3.gains, np.asarray(FIG3_VMAX), "planar2"),
        "ur5": (ur5_spec, ur5_gains, ur5_vmax, "ur5"),
    }
    runs: dict[str, dict[str, SampledRun]] = {}
    metrics: dict[str, dict[str, dict[str, Any]]] = {}
    info: dict[str, dict[str, Any]] = {}
    for task, (spec, gains, vmax, robot_name) in tasks.items():
        robot = load_robot(robot_name)
        runs[task], metrics[task] = {}, {}
        for f in FILTERS:
            run = run_sampled(spec, gains, f, t_end=chosen[task], tank=TANK, progress=progress)
            runs[task][f] = run
            metrics[task][f] = run_metrics(run, gains, vmax, robot.q_min, robot.q_max)
        certified: bool | None = None
        if task == "fig3" and certify:
            certified = bool(certify_fig3().ok)
        info[task] = {
            "horizon_s": chosen[task],
            "certified": certified,
            "K_lo": gains.k_lo.tolist(),
            "K_hi": gains.k_hi.tolist(),
            "mu": gains.mu,
            "vmax": vmax.tolist(),
            "robot": robot_name,
        }
    return FilterComparison(runs, metrics, info, {t: v[1] for t, v in tasks.items()})


def comparison_figure(comparison: FilterComparison, task: str) -> Figure:
    """Tracking error, stiffness, rate and envelope margins of every filter on one task.

    Examples
    --------
    >>> c = compare_filters(horizons={"fig3": 0.05, "ur5": 0.01}, certify=False)
    >>> [a.get_ylabel() for a in comparison_figure(c, "fig3").axes]  # doctest: +NORMALIZE_WHITESPACE
    ['|e| [rad]', 'K_11 [N m/rad]', 'rate margin [N m/(rad s)]', 'envelope margin [N m/rad]']
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vimcert.runtime.hypotheses import stiffness_margins

    g = comparison.gains[task]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True, constrained_layout=True)
    ax = ax.ravel()
    colors = {"none": "C3", "safe": "C0", "tank": "C2"}
    for f, run in comparison.runs[task].items():
        ok = np.isfinite(run.K).all(axis=(1, 2))
        t, K = run.t[ok], run.K[ok]
        c, label = colors[f], _LABELS[f]
        ax[0].plot(t, np.linalg.norm(run.e[ok], axis=1), color=c, label=label, lw=1)
        ax[1].plot(t, K[:, 0, 0], color=c, label=label, lw=1)
        if K.shape[0] >= 2:
            Kdot = np.diff(K, axis=0) / run.dt
            m = stiffness_margins(K[:-1], Kdot, g.k_lo, g.k_hi, g.mu)
            ax[2].plot(t[:-1], m["rate"], color=c, label=label, lw=1)
            ax[3].plot(t[:-1], m["envelope"], color=c, label=label, lw=1)
    req = comparison.runs[task]["none"]
    ok = np.isfinite(req.request).all(axis=(1, 2))
    ax[1].plot(req.t[ok], req.request[ok, 0, 0], color="k", ls=":", lw=1, label="request")
    for k in (g.k_lo[0, 0], g.k_hi[0, 0]):
        ax[1].axhline(k, color="0.5", lw=0.6, ls="--")
    for a in ax[2:]:
        a.axhline(0.0, color="k", lw=0.6)
        a.set_yscale("symlog", linthresh=1.0)
        a.set_xlabel("t [s]")
    ax[0].set_ylabel("|e| [rad]")
    ax[0].set_title("tracking error")
    ax[0].legend(fontsize=8)
    ax[1].set_ylabel("K_11 [N m/rad]")
    ax[1].set_title("stiffness applied (request dotted, envelope dashed)", fontsize=9)
    ax[2].set_ylabel("rate margin [N m/(rad s)]")
    ax[2].set_title("lambda_min(2 mu K - Kdot) per period (>= 0 holds)", fontsize=9)
    ax[3].set_ylabel("envelope margin [N m/rad]")
    ax[3].set_title("min(lambda_min(K - K_lo), lambda_min(K_hi - K)) (>= 0 holds)", fontsize=9)
    return fig
