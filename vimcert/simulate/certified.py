"""A certified variable-stiffness controller: the paper's Fig. 3 task, safe policy against (26).

The requirement of the corrected certificate (``iss``) is the envelope, rate and eps of the
named scenario ``park-choi-fig3-safe`` (``90 I <= K <= 240 I``, ``Kdot <= 2 mu K`` with
``mu = 1 1/s``, ``eps = 2``), the paper's damping ``D = 20 I`` and the speeds the task
reaches (``|qdot| <= (6, 15) rad/s``, :data:`FIG3_VMAX`). :func:`certify_fig3` proves it
over the whole workspace with :func:`vimcert.design.verify_gains`; nothing is typed in.

:func:`compare_fig3` then runs the task twice on the full dynamics, with the paper's rule
(26) and with the ``safe`` policy (rule (26) scaled into that envelope and rate,
:class:`~vimcert.simulate.policies.SafeEnvelope`), and evaluates the certificate's
hypotheses and inequalities on every sample:

* ``asymmetry`` ``||K - K^T||`` (the certificate needs K symmetric);
* ``envelope`` ``min(lambda_min(K - K_lo), lambda_min(K_hi - K))`` (N m/rad, >= 0);
* ``rate`` ``lambda_min(2 mu K - Kdot)`` (N m/(rad s), >= 0) (these three are
  :func:`vimcert.runtime.hypotheses.stiffness_margins`, which the run-time filter's tests use);
* ``speed`` ``min_i (vmax_i - |qdot_i|)`` (rad/s, >= 0: inside the certified region);
* ``Q_margin``, ``P_margin``: ``lambda_min(Q) - c`` and ``lambda_min(P) - c`` at the sample.

The safe run keeps every one of them (so the certificate applies on every sample); rule (26)
breaks the symmetry, the envelope and the rate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from vimcert.conditions.blocks import NUMPY, iss_matrices, iss_q_matrix
from vimcert.design.gainsfile import GainsFile, gains_from_dict
from vimcert.runtime.hypotheses import hypotheses_hold, stiffness_margins
from vimcert.simulate.log import SimulationLog
from vimcert.simulate.run import SimulationResult, run_scenario
from vimcert.simulate.scenarios import NAMED_SCENARIOS

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "FIG3_MARGIN",
    "FIG3_VMAX",
    "Fig3Comparison",
    "certificate_margins",
    "certify_fig3",
    "compare_fig3",
    "fig3_comparison_figure",
]

SAFE_SCENARIO = "park-choi-fig3-safe"
#: Speed bound of the certified region, rad/s: what the Fig. 3 task reaches (about 4.5, 13.1).
FIG3_VMAX = (6.0, 15.0)
#: The certificate's margin c (P >= c I, Q >= c I).
FIG3_MARGIN = 0.01


def fig3_gains() -> GainsFile:
    """The requirement as a gains file: the scenario's envelope, rate, eps and D."""
    spec = NAMED_SCENARIOS[SAFE_SCENARIO]
    policy = spec["policy"]
    n = len(spec["K0"])
    eye = np.eye(n)
    return gains_from_dict(
        {
            "robot": spec["robot"],
            "workspace": {"vmax": list(FIG3_VMAX)},
            "condition": "iss",
            "K0": np.diag(spec["K0"]).tolist(),
            "D": (float(spec["D"]) * eye).tolist(),
            "K_lo": (policy["k_min"] * eye).tolist(),
            "K_hi": (policy["k_max"] * eye).tolist(),
            "eps": float(spec["iss_eps"]),
            "mu": float(policy["mu"]),
            "margin": FIG3_MARGIN,
        }
    )


def certify_fig3(*, budget_s: float = 60.0) -> Any:
    """Certify the requirement over planar2's workspace (a :class:`~vimcert.design.verify.VerifyResult`)."""
    from vimcert.design import verify_gains

    return verify_gains(fig3_gains(), conditions=["iss"], bisect=False, budget_s=budget_s)


def certificate_margins(log: SimulationLog, gains: GainsFile) -> dict[str, np.ndarray]:
    """The certificate's hypotheses and inequalities at every sample (module docstring)."""
    g = gains.gains
    assert g.eps is not None
    Ks = 0.5 * (log.K + np.swapaxes(log.K, 1, 2))
    Kd = 0.5 * (log.Kdot + np.swapaxes(log.Kdot, 1, 2))
    vmax = np.asarray(gains.workspace["vmax"], dtype=float)
    Q = iss_q_matrix(Ks, Kd, g.D[None], log.H, log.Hdot, g.eps, NUMPY)
    P = iss_matrices(Ks, Ks, g.D[None], log.H, log.Hdot, g.eps, NUMPY)[0]
    hyp = stiffness_margins(log.K, log.Kdot, g.k_lo, g.k_hi, g.mu)
    return {
        **hyp,
        "speed": np.min(vmax[None] - np.abs(log.qdot), axis=1),
        "Q_margin": np.linalg.eigvalsh(0.5 * (Q + np.swapaxes(Q, 1, 2)))[:, 0] - g.margin,
        "P_margin": np.linalg.eigvalsh(0.5 * (P + np.swapaxes(P, 1, 2)))[:, 0] - g.margin,
    }


def _holds(m: dict[str, np.ndarray], k_scale: float) -> np.ndarray:
    stiffness = hypotheses_hold(m, k_scale)
    return (
        stiffness["asymmetry"]
        & stiffness["envelope"]
        & stiffness["rate"]
        & (m["speed"] >= 0)
        & (m["Q_margin"] >= 0)
        & (m["P_margin"] >= 0)
    )


@dataclass(frozen=True)
class Fig3Comparison:
    """The two runs, their per-sample certificate margins and the certificate itself.

    Attributes
    ----------
    runs
        ``{"paper26": ..., "safe": ...}`` simulation results.
    margins
        Per run, the arrays of :func:`certificate_margins`.
    holds
        Per run, whether the certificate applies at each sample.
    certified
        Whether the requirement was certified over the workspace.
    gains
        The requirement.
    """

    runs: dict[str, SimulationResult]
    margins: dict[str, dict[str, np.ndarray]]
    holds: dict[str, np.ndarray]
    certified: bool
    gains: GainsFile

    def summary(self) -> dict[str, Any]:
        """Per run: tracking error, stiffness range, worst margins, share of samples covered."""
        out: dict[str, Any] = {"certified": self.certified, "runs": {}}
        for key, run in self.runs.items():
            m, log = self.margins[key], run.log
            err = np.linalg.norm(log.e, axis=1)
            out["runs"][key] = {
                "policy": run.scenario.loop.policy.name,
                "max_tracking_error_rad": float(err.max()),
                "rms_tracking_error_rad": float(np.sqrt(np.mean(err**2))),
                "K_min_eig_range": [float(log.K_min_eig.min()), float(log.K_min_eig.max())],
                "K_max_entry": float(np.abs(log.K).max()),
                **{
                    f"worst_{k}": float(v.max() if k == "asymmetry" else v.min())
                    for k, v in m.items()
                },
                "samples": int(err.size),
                "share_certified": float(np.mean(self.holds[key])),
                "certificate_holds_on_every_sample": bool(np.all(self.holds[key])),
            }
        return out


def compare_fig3(*, t_end: float | None = None, budget_s: float = 60.0) -> Fig3Comparison:
    """Certify the requirement, run the Fig. 3 task with rule (26) and with the safe policy.

    Parameters
    ----------
    t_end
        Horizon override (s); the paper's 2 s by default.
    budget_s
        Wall-clock guard of the certificate check.

    Examples
    --------
    >>> c = compare_fig3(t_end=0.3)
    >>> s = c.summary()
    >>> s["certified"], s["runs"]["safe"]["certificate_holds_on_every_sample"]
    (True, True)
    >>> s["runs"]["paper26"]["certificate_holds_on_every_sample"]
    False
    """
    gains = fig3_gains()
    certified = bool(certify_fig3(budget_s=budget_s).ok)
    spec = NAMED_SCENARIOS[SAFE_SCENARIO]
    safe_spec = dict(spec, D=gains.gains.D.tolist())
    paper_spec = dict(safe_spec, name="park-choi-fig3", policy={"kind": "paper26", "epsilon": 0.1})
    runs = {
        "paper26": run_scenario(paper_spec, t_end=t_end),
        "safe": run_scenario(safe_spec, t_end=t_end),
    }
    k_scale = float(np.abs(gains.gains.k_hi).max())
    margins = {k: certificate_margins(r.log, gains) for k, r in runs.items()}
    holds = {k: _holds(m, k_scale) for k, m in margins.items()}
    return Fig3Comparison(runs, margins, holds, certified, gains)


def fig3_comparison_figure(comparison: Fig3Comparison) -> Figure:
    """Tracking error, stiffness and the certificate's margins of both runs, side by side.

    Examples
    --------
    >>> fig = fig3_comparison_figure(compare_fig3(t_end=0.1))
    >>> [a.get_ylabel() for a in fig.axes][:2]
    ['|e| [rad]', 'K_ii [N m/rad]']
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = comparison.gains.gains
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True, constrained_layout=True)
    ax = ax.ravel()
    styles = {"paper26": ("C3", "rule (26)"), "safe": ("C0", "safe policy")}
    for key, run in comparison.runs.items():
        color, label = styles[key]
        log, m = run.log, comparison.margins[key]
        ax[0].plot(log.t, np.linalg.norm(log.e, axis=1), color=color, label=label)
        for i in range(log.K.shape[1]):
            ax[1].plot(log.t, log.K[:, i, i], color=color, lw=1, ls="-" if i == 0 else "--")
        ax[2].plot(log.t, m["rate"], color=color, label=label)
        ax[3].plot(log.t, m["envelope"], color=color, label=label)
    for k in (float(np.linalg.eigvalsh(g.k_lo)[-1]), float(np.linalg.eigvalsh(g.k_hi)[0])):
        ax[1].axhline(k, color="k", lw=0.6, ls=":")
    for a in ax[2:]:
        a.axhline(0.0, color="k", lw=0.6)
        a.set_xlabel("t [s]")
    ax[0].set_ylabel("|e| [rad]")
    ax[0].set_title("tracking error")
    ax[0].legend(fontsize=8)
    ax[1].set_ylabel("K_ii [N m/rad]")
    ax[1].set_title("stiffness used (K_11 solid, K_22 dashed, envelope dotted)", fontsize=9)
    ax[2].set_ylabel("rate margin [N m/(rad s)]")
    ax[2].set_title("lambda_min(2 mu K - Kdot) (>= 0 holds)")
    ax[2].set_yscale("symlog", linthresh=1.0)
    ax[3].set_ylabel("envelope margin [N m/rad]")
    ax[3].set_title("min(lambda_min(K - K_lo), lambda_min(K_hi - K)) (>= 0 holds)")
    ax[3].set_yscale("symlog", linthresh=1.0)
    return fig
