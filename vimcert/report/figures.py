"""The paper's Figures 3 and 5, redrawn from a simulation log with the paper's panel layout.

Figure 3 (2-link): (a) V, (b) Vdot, (c) K and Kdot, (d) the margin of (13), (e) the external
force, (f) the external joint torques, (g) velocity errors, (h) position errors. Figure 5
(6-DoF) has no force panel: (e) joint torques, (f) velocity errors, (g) position errors. Two
extra panels follow the paper's: the margin of (12) and the asymmetry of K.

Every panel has a y label with its unit, legends sit above the axes (never on the data),
and panel (b) uses a symmetric-log axis so the positive Vdot the paper's Fig. 3b/5b do not
show stays visible next to the large negative spikes. The paper plots the bound (21); this
figure plots the exact Vdot with the actual Kdot.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.ticker import NullLocator

from vimcert.report.svg import figure_svg, new_figure

__all__ = ["MAX_POINTS", "paper_figure_svg"]

#: Points per curve (min/max envelopes per bin keep spikes visible).
MAX_POINTS = 400


def _envelope(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-bin time, min and max of ``y`` (so a decimated curve keeps its extremes)."""
    y = np.asarray(y, dtype=float)
    starts = np.unique(np.linspace(0, t.size, min(MAX_POINTS, t.size), endpoint=False).astype(int))
    return t[starts], np.minimum.reduceat(y, starts), np.maximum.reduceat(y, starts)


def _curve(ax: Any, t: np.ndarray, y: np.ndarray, **kw: Any) -> None:
    tt, lo, hi = _envelope(t, y)
    (line,) = ax.plot(tt, hi, lw=0.9, **kw)
    span = float(np.nanmax(hi) - np.nanmin(lo)) if hi.size else 0.0
    if hi.size and float(np.nanmax(hi - lo)) > 0.01 * span:
        # Only where a bin hides real variation: the band shows the min-max envelope.
        ax.fill_between(tt, lo, hi, color=line.get_color(), alpha=0.35, lw=0)


def _legend(ax: Any, ncol: int) -> None:
    """A legend in one row just above the axes, with the panel's title lifted above it."""
    ax.legend(
        loc="lower left",
        bbox_to_anchor=(0.0, 1.0),
        ncol=max(1, min(ncol, 6)),
        fontsize=7.5,
        frameon=False,
        handlelength=1.2,
        columnspacing=0.8,
        borderaxespad=0.1,
    )
    title = ax.get_title(loc="left")
    if title:
        ax.set_title(title, loc="left", fontsize=9, pad=15)


def paper_figure_svg(log: Any, figure: int, alpha: float) -> str:
    """The paper's Figure ``figure`` (3 or 5) from ``log``, as deterministic SVG.

    Long on purpose: one block per panel of the paper's figure, in the paper's order, so
    that each can be checked against the printed figure.

    Parameters
    ----------
    log
        A :class:`vimcert.simulate.log.SimulationLog`.
    figure
        3 (with the external-force panel) or 5 (without).
    alpha
        The run's alpha (for the label of (12)).
    """
    t = np.asarray(log.t)
    n = int(log.e.shape[1])
    panels = [
        "V",
        "Vdot",
        "K",
        "c13",
        *(["f"] if figure == 3 else []),
        "d",
        "edot",
        "e",
        "c12",
        "asym",
    ]
    rows = (len(panels) + 1) // 2
    letters = "abcdefghijkl"
    with new_figure(rows, 2, width=10.0, height=2.35 * rows) as (fig, axes):
        flat = list(np.asarray(axes).ravel())
        for k, (name, ax) in enumerate(zip(panels, flat)):
            tag = f"({letters[k]})"
            if name == "V":
                _curve(ax, t, log.V)
                ax.set_title(f"{tag} V, Eq. (14)", loc="left", fontsize=9)
                ax.set_ylabel("V [J]", fontsize=8)
            elif name == "Vdot":
                _curve(ax, t, log.Vdot, color="#1f4e89")
                pos = np.asarray(log.Vdot) > 0
                tt, _, hi = _envelope(t, np.asarray(log.Vdot))
                ax.fill_between(
                    tt,
                    0,
                    1,
                    where=hi > 0,
                    color="#a4161a",
                    alpha=0.18,
                    lw=0,
                    transform=ax.get_xaxis_transform(),
                    label="Vdot > 0",
                )
                # Linear within +-1 W, logarithmic beyond: the small positive excursions and
                # the large negative spikes are both readable.
                ax.set_yscale("symlog", linthresh=1.0, linscale=1.0)
                ax.yaxis.set_minor_locator(NullLocator())
                ax.axhline(0, color="k", lw=0.5)
                ax.set_title(
                    f"{tag} exact Vdot (paper: bound (21)), {np.mean(pos):.0%} > 0",
                    loc="left",
                    fontsize=9,
                )
                ax.set_ylabel("Vdot [W] (symlog)", fontsize=8)
                _legend(ax, 1)
            elif name == "K":
                for i in range(n):
                    _curve(ax, t, log.K[:, i, i], label=f"K{i + 1}{i + 1}")
                ax.set_title(f"{tag} K(t), Eq. (26)", loc="left", fontsize=9)
                ax.set_ylabel("K_ii [N m/rad]", fontsize=8)
                twin = ax.twinx()
                for i in range(n):
                    tt, lo, hi = _envelope(t, log.Kdot[:, i, i])
                    twin.plot(tt, hi, ":", lw=0.7, color=f"C{i}")
                    twin.plot(tt, lo, ":", lw=0.7, color=f"C{i}")
                twin.set_ylabel("Kdot_ii, dotted [N m/(rad s)]", fontsize=7.5)
                twin.grid(False)
                _legend(ax, n)
            elif name == "c13":
                _curve(ax, t, log.cond13, color="#146c2e")
                ax.axhline(0, color="#a4161a", lw=0.8)
                ax.set_title(f"{tag} margin of (13) (< 0: violated)", loc="left", fontsize=9)
                ax.set_ylabel("margin [N m s/rad]", fontsize=8)
            elif name == "f":
                for k2, label in enumerate(("fx", "fy", "fz", "mx", "my", "mz")):
                    if np.any(log.f_ext[:, k2]):
                        _curve(ax, t, log.f_ext[:, k2], label=label)
                ax.set_title(f"{tag} external force", loc="left", fontsize=9)
                ax.set_ylabel("f_ext [N]", fontsize=8)
                _legend(ax, 2)
            elif name in {"d", "edot", "e"}:
                data = {"d": log.d, "edot": log.edot, "e": log.e}[name]
                for i in range(n):
                    _curve(ax, t, data[:, i], label=f"{name}{i + 1}")
                title, unit = {
                    "d": ("external joint torques, Eq. (7)", "d [N m]"),
                    "edot": ("velocity error", "e' [rad/s]"),
                    "e": ("position error", "e [rad]"),
                }[name]
                ax.set_title(f"{tag} {title}", loc="left", fontsize=9)
                ax.set_ylabel(unit, fontsize=8)
                _legend(ax, n)
            elif name == "c12":
                _curve(ax, t, log.cond12, color="#a4161a")
                ax.axhline(0, color="k", lw=0.5)
                share = float(np.mean(np.asarray(log.cond12) > 0))
                ax.set_title(
                    f"{tag} margin of (12), alpha = {alpha:g}: > 0 (violated) on {share:.0%}",
                    loc="left",
                    fontsize=9,
                )
                ax.set_ylabel("λ_max [N m/(rad s)]", fontsize=8)
            elif name == "asym":
                _curve(ax, t, log.K_asymmetry, color="0.3")
                ax.set_title(f"{tag} asymmetry of K(t)", loc="left", fontsize=9)
                ax.set_ylabel("||K - K^T|| [N m/rad]", fontsize=8)
        for ax in flat[len(panels) :]:
            ax.set_visible(False)
        for ax in flat[: len(panels)]:
            ax.set_xlabel("t [s]", fontsize=8)
        fig.tight_layout(h_pad=2.2, w_pad=2.0)
        return figure_svg(fig)
