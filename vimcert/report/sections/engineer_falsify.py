"""The engineer section's falsification evidence: worst-case simulation of a designed gains file.

:func:`falsification` runs :func:`vimcert.crosscheck.falsify_gains` (what ``vimcert verify
FILE --simulate`` runs) and keeps what the section prints: the verdict, the worst scenario of
each stiffness and disturbance family against its certified bound, and the plots;
:func:`falsification_blocks` renders it.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from vimcert.crosscheck import falsify_gains
from vimcert.report.model import Block, Code, Plot, Strong, Table, Verdict, paragraph
from vimcert.report.sections.formatting import fmt
from vimcert.report.svg import figure_svg, new_figure

__all__ = [
    "falsification",
    "falsification_blocks",
    "family_svg",
    "joint_blocks",
    "worst_by_family",
]


def worst_by_family(scenarios: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Worst measured |x| against its bound, per stiffness family and per disturbance family."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for row in scenarios:
        groups[("stiffness", row["stiffness"])].append(row)
        groups[("disturbance", row["disturbance"])].append(row)
    out = []
    for (kind, name), rows in groups.items():
        worst = max(rows, key=lambda r: r["ratio"])
        out.append(
            {
                "kind": kind,
                "family": name,
                "scenarios": len(rows),
                "worst_abs_x_W": worst.get("worst_abs_x_W"),
                "bound_W_at_worst": worst.get("bound_W_at_worst"),
                "ratio_W": worst.get("ratio_W", worst["ratio"]),
                "worst_abs_x": worst["worst_abs_x"],
                "bound_at_worst": worst["bound_at_worst"],
                "ratio_euclidean": worst.get("ratio_euclidean", worst["ratio"]),
                "ok": all(r["ok"] for r in rows),
            }
        )
    return out


def family_svg(title: str, families: list[dict[str, Any]]) -> str:
    """Per family: the worst measured |x| over the certified bound (weighted and Euclidean)."""
    labels = [f"{f['family']} ({f['scenarios']})" for f in families]
    y = np.arange(len(families))
    with new_figure(width=7.0, height=0.9 + 0.28 * len(families)) as (fig, ax):
        ax.barh(y - 0.2, [f["ratio_W"] for f in families], 0.4, label="weighted |x|_W / bound")
        ax.barh(y + 0.2, [f["ratio_euclidean"] for f in families], 0.4, label="|x| / bound")
        ax.axvline(1.0, color="k", lw=0.8)
        ax.set_yticks(y, labels, fontsize=7)
        ax.invert_yaxis()
        ax.set_xscale("log")
        ax.set_xlabel("worst measured |x(t)| / certified ISS bound at that t [-] (1 = bound)")
        ax.set_ylabel("scenario family (count)")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.0, 1.08), ncol=2, frameon=False)
        return figure_svg(fig)


def falsification(path: Path, label: str) -> dict[str, Any]:
    """The worst-case simulation falsification of the gains file at ``path``, as plain data.

    Parameters
    ----------
    path
        A gains file (what ``vimcert verify PATH --simulate`` reads).
    label
        The design's name in the family plot's title.
    """
    from vimcert.simulate.plots import falsification_figure

    res = falsify_gains(path)
    doc = res.to_dict()
    out: dict[str, Any] = {
        "verdict": res.verdict,
        "ok": res.ok,
        "violations": len(res.violations),
        "scenarios": len(res.scenarios),
        "work": doc.get("work"),
        "divergence": res.divergence.to_dict(),
        "families": worst_by_family(res.scenarios),
        "joints": res.joints,
        "traces_svg": "",
        "families_svg": "",
    }
    if res.bound is not None and res.run is not None:
        fig = falsification_figure(res)
        try:
            out["traces_svg"] = figure_svg(fig)
        finally:
            import matplotlib.pyplot as plt

            plt.close(fig)
        out["families_svg"] = family_svg(
            f"{label}: worst scenario of each family against the certified bound",
            out["families"],
        )
    return out


def falsification_blocks(name: str, f: dict[str, Any], command: str) -> list[Block]:
    """The verdict paragraph, the per-family table and the plots of one falsification.

    Parameters
    ----------
    name
        The design's name.
    f
        :func:`falsification`'s data.
    command
        The command that regenerates it.
    """
    blocks: list[Block] = [
        paragraph(
            Strong(f"Falsification of {name}"),
            ": ",
            Verdict("inside the bound" if f["ok"] and not f["divergence"]["found"] else "violated"),
            f" ({f['verdict']}; {f['scenarios']} scenarios, {f['violations']} above their "
            "bound; sampled, not a proof). Regenerate: ",
            Code(command),
            ".",
        )
    ]
    if f["families"]:
        blocks.append(
            Table(
                (
                    "family",
                    "scenarios",
                    "worst |x|_W [sqrt(J)]",
                    "bound_W there",
                    "ratio_W",
                    "worst |x| [rad, rad/s]",
                    "ratio |x|",
                ),
                tuple(
                    (
                        f"{row['kind']}: {row['family']}",
                        str(row["scenarios"]),
                        fmt(row["worst_abs_x_W"]),
                        fmt(row["bound_W_at_worst"]),
                        fmt(row["ratio_W"]),
                        fmt(row["worst_abs_x"]),
                        fmt(row["ratio_euclidean"]),
                    )
                    for row in f["families"]
                ),
                caption=f"{name}: the worst scenario of each family against its certified ISS "
                "bound at the same instant (a ratio above 1 would contradict the certificate)",
            )
        )
    blocks.extend(joint_blocks(name, f.get("joints")))
    if f["families_svg"]:
        blocks.append(Plot(f"falsify-{name}-families", f["families_svg"], f"{name}: per family"))
    if f["traces_svg"]:
        blocks.append(
            Plot(
                f"falsify-{name}-traces",
                f["traces_svg"],
                f"{name}: the worst scenarios' measured |x(t)| (solid) and certified bound "
                "(dashed); below, every scenario's ratio",
            )
        )
    return blocks


def joint_blocks(name: str, joints: dict[str, Any] | None) -> list[Block]:
    """Each joint's certified ultimate bound beside the largest peak the search found.

    From rest, at the search's ``sup|d|``: the bound (rad, rad/s), the peak over every
    scenario from rest (sampled), and the bound over the peak (how conservative the bound
    is; the target is at most 5). Nothing when the file states no per-joint bound.
    """
    if not joints:
        return []
    n = len(joints["ratio_position"])
    rows = []
    for kind, unit, bounds, ratios in (
        ("position", "rad", joints["bound_position_rad"], joints["ratio_position"]),
        ("speed", "rad/s", joints["bound_speed_rad_s"], joints["ratio_speed"]),
    ):
        for i in range(n):
            ratio = float(ratios[i])
            rows.append(
                (
                    f"joint {i + 1} {kind} [{unit}]",
                    fmt(bounds[i]),
                    fmt(ratio * float(bounds[i])),
                    fmt(1.0 / ratio) if ratio > 0 else "-",
                )
            )
    return [
        Table(
            ("joint", "certified bound", "worst found (sampled)", "bound / worst"),
            tuple(rows),
            caption=f"{name}: each joint's certified ultimate bound from rest at sup|d| = "
            f"{fmt(joints['d_sup_Nm'])} N m against the largest peak of {joints['scenarios']} "
            "scenarios from rest (the worst-case inputs of the linearised loop among them)",
        )
    ]
