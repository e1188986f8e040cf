"""Figure panels (a)-(h) of the paper's Figures 3 and 5, plus (12)'s violation and K's asymmetry.

Long logs are strided to :data:`MAX_POINTS` samples per line for drawing; the share of
samples violating (12) in panel (i)'s title is computed on the full log. Panels: (a) V of (14); (b) Vdot, exact and numerical; (c) K and Kdot entries; (d) the margin
of (13); (e) f_ext; (f) d; (g) velocity errors; (h) position errors; (i) lambda_max of (12),
with the violated samples shaded; (j) ||K - K^T||.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")  # files only, never a window

import matplotlib.pyplot as plt
import numpy as np

from vimcert.errors import ScenarioError
from vimcert.simulate.log import SimulationLog

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from vimcert.crosscheck import FalsificationResult
    from vimcert.simulate.run import SimulationResult

__all__ = ["falsification_figure", "figure_panels", "write_plots"]


#: At most this many samples per line; longer logs are strided (the npz log keeps them all).
MAX_POINTS = 4000


def _decimated(log: SimulationLog, limit: int) -> SimulationLog:
    stride = max(1, -(-log.t.size // limit))
    if stride == 1:
        return log
    return SimulationLog(**{k: v[::stride] for k, v in log.arrays().items()})


def figure_panels(result: SimulationResult) -> Figure:
    """All panels of one run in one figure.

    Parameters
    ----------
    result
        A finished run.

    Examples
    --------
    >>> from vimcert.simulate import run_scenario
    >>> fig = figure_panels(run_scenario("park-choi-fig3", t_end=0.05))
    >>> len(fig.axes)  # ten panels, plus the Kdot axis twinned on panel (c)
    11
    """
    log = _decimated(result.log, MAX_POINTS)
    t = log.t
    n = log.e.shape[1]
    fig, axes = plt.subplots(5, 2, figsize=(11, 14), sharex=True, constrained_layout=True)
    ax = axes.ravel()
    ax[0].plot(t, log.V)
    ax[0].set_title("(a) V, Eq. (14)")
    ax[1].plot(t, log.Vdot, label="exact (actual Kdot)")
    ax[1].plot(t, log.dVdt_num, "--", lw=0.8, label="numerical dV/dt")
    ax[1].axhline(0, color="k", lw=0.5)
    finite = log.Vdot[np.isfinite(log.Vdot)]
    if finite.size:  # the numerical derivative spikes at set-point jumps: scale to the exact one
        lo, hi = float(finite.min()), float(finite.max())
        pad = 0.1 * (hi - lo) + 1e-12
        if np.isfinite(pad):
            ax[1].set_ylim(lo - pad, hi + pad)
    ax[1].set_title("(b) Vdot")
    ax[1].legend(fontsize=7, loc="upper right")
    for i in range(n):
        ax[2].plot(t, log.K[:, i, i], lw=1, label=f"K{i + 1}{i + 1}")
    off = [(i, j) for i in range(n) for j in range(n) if i != j and np.any(log.K[:, i, j])]
    for k, (i, j) in enumerate(off):
        # Many off-diagonal entries for n > 2: one legend entry for all of them.
        label = f"K{i + 1}{j + 1}" if n <= 2 else ("off-diagonal" if k == 0 else None)
        ax[2].plot(
            t, log.K[:, i, j], lw=0.6 if n > 2 else 1, color=None if n <= 2 else "0.6", label=label
        )
    twin = ax[2].twinx()
    for i in range(n):
        twin.plot(t, log.Kdot[:, i, i], ":", lw=0.8)
    twin.set_ylabel("Kdot_ii (dotted)", fontsize=7)
    ax[2].set_title("(c) K (solid) and Kdot diagonal (dotted)")
    ax[2].legend(fontsize=6, ncol=2, loc="upper right")
    ax[3].plot(t, log.cond13)
    ax[3].axhline(0, color="r", lw=0.5)
    ax[3].set_title("(d) margin of (13): ||(1-a)/2 K + D||_l - ||Hdot/2||")
    for k, name in enumerate(("fx", "fy", "fz", "mx", "my", "mz")):
        if np.any(log.f_ext[:, k]):
            ax[4].plot(t, log.f_ext[:, k], label=name)
    ax[4].set_title("(e) f_ext (world axes)")
    if np.any(log.f_ext):
        ax[4].legend(fontsize=7, loc="upper right")
    for i in range(n):
        ax[5].plot(t, log.d[:, i], label=f"d{i + 1}")
        ax[6].plot(t, log.edot[:, i], label=f"edot{i + 1}")
        ax[7].plot(t, log.e[:, i], label=f"e{i + 1}")
    ax[5].set_title("(f) d = J^T f, Eq. (7)")
    ax[6].set_title("(g) velocity errors")
    ax[7].set_title("(h) position errors")
    for a in ax[5:8]:
        a.legend(fontsize=6, ncol=min(n, 3), loc="upper right")
    ax[8].plot(t, log.cond12)
    ax[8].fill_between(t, 0, log.cond12, where=log.cond12 > 0, color="r", alpha=0.3)
    ax[8].axhline(0, color="k", lw=0.5)
    share = float(np.mean(result.log.cond12 > 0))
    ax[8].set_title(f"(i) lambda_max(sym Kdot - (1-a)/a K): (12) violated on {share:.1%}")
    ax[9].plot(t, log.K_asymmetry)
    ax[9].set_title("(j) ||K - K^T||")
    for a in axes[-1]:
        a.set_xlabel("t [s]")
    fig.suptitle(f"{result.summary['scenario']} ({result.summary['robot']})")
    return fig


def write_plots(result: SimulationResult, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write ``panels.svg`` and ``panels.png`` into ``out_dir`` (atomically)."""
    import io

    from vimcert.io import atomic_write_bytes

    fig = figure_panels(result)
    paths = []
    try:
        for ext in ("svg", "png"):
            buf = io.BytesIO()
            fig.savefig(buf, format=ext, dpi=110, metadata={"Date": None} if ext == "svg" else None)
            paths.append(atomic_write_bytes(Path(out_dir) / f"panels.{ext}", buf.getvalue()))
    except OSError as exc:
        raise ScenarioError(f"cannot write plots to {out_dir}: {exc}") from exc
    finally:
        plt.close(fig)
    return paths


def falsification_figure(result: FalsificationResult, worst: int = 6) -> Figure:
    """Measured ``|x(t)|`` of the worst scenarios against their certified ISS bounds.

    Parameters
    ----------
    result
        A falsification with a certified bound (``iss`` gains).
    worst
        How many scenarios to draw (the highest ratio of measured to bound).

    Examples
    --------
    >>> from vimcert.crosscheck import FalsifyBudget, IssBound, falsify_gains
    >>> from pathlib import Path
    >>> path = Path(__file__).parents[2] / "examples" / "park-choi-2link.yaml"
    >>> bound = IssBound(gamma=1.0, overshoot=2.0, decay_rate=0.0, d_max=0.1, x0_max=0.01)
    >>> r = falsify_gains(path, condition="paper-eq34", bound=bound,
    ...                   budget=FalsifyBudget(max_scenarios=4, steps=50, divergence_steps=10))
    >>> [a.get_xlabel() for a in falsification_figure(r).axes]
    ['t [s]', 'scenario (sorted)']
    """
    if result.run is None or result.bound is None:
        raise ScenarioError("the falsification has no certified bound to plot against")
    run, bound = result.run, result.bound
    order = sorted(range(len(result.scenarios)), key=lambda m: -result.scenarios[m]["ratio"])
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 8), constrained_layout=True)
    stride = max(1, -(-run.t.size // MAX_POINTS))
    t = run.t[::stride]
    for m in order[:worst]:
        row = result.scenarios[m]
        line = top.semilogy(t, run.x_norm[m, ::stride], lw=1, label=row["scenario"])[0]
        top.semilogy(
            t, bound.at(t, row["x0_norm"], row["d_sup_Nm"]), "--", lw=0.8, color=line.get_color()
        )
    top.set_xlabel("t [s]")
    top.set_ylabel("|x| = sqrt(|e|^2 + |edot|^2) [rad, rad/s]")
    top.set_title("worst scenarios: measured |x(t)| (solid) and certified ISS bound (dashed)")
    # below the axes: inside, the legend covered the decaying traces it names
    top.legend(fontsize=6, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    ratios = [result.scenarios[m]["ratio"] for m in order]
    bottom.bar(range(len(ratios)), ratios, color=["r" if r > 1 else "C0" for r in ratios])
    bottom.axhline(1.0, color="k", lw=0.8)
    bottom.set_xlabel("scenario (sorted)")
    bottom.set_ylabel("max_t |x(t)| / bound(t) [-]")
    bottom.set_title(f"{len(ratios)} scenarios; above 1 would contradict the certificate")
    return fig
