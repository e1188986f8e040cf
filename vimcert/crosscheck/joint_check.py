"""Each joint's peak in a falsification against the gains file's per-joint ultimate bounds."""

from __future__ import annotations

from typing import Any

import numpy as np

from vimcert.crosscheck.batch import BatchRun
from vimcert.design.gainsfile import GainsFile
from vimcert.io import to_jsonable

__all__ = ["joint_check", "merge_joints"]


def joint_check(
    gf: GainsFile, batch: Any, run: BatchRun, p: dict[str, np.ndarray], tolerance: float
) -> dict[str, Any] | None:
    """Each joint's peak against the file's per-joint ultimate bound, from ``x(0) = 0``.

    From rest the state never leaves the ultimate set (the sublevel set of V that contains
    it is invariant), so ``|e_i(t)| <= gamma_position_i sup|d|`` and ``|e'_i(t)| <=
    gamma_speed_i sup|d|`` at every time: the peak over the run is the test. None when the
    file states no per-joint bound (a file written before it was stated). A ratio above
    ``1 + tolerance`` (the integration error's slack) is a violation.
    """
    region = gf.report.get("region")
    if not isinstance(region, dict) or run.joint_peak is None:
        return None
    gp, gs = region.get("gamma_position"), region.get("gamma_speed")
    if not isinstance(gp, list) or not isinstance(gs, list):
        return None
    gains = np.asarray([*gp, *gs], dtype=float)
    n = len(gp)
    rest = [
        m
        for m in range(len(batch.names))
        if float(np.linalg.norm(p["x0"][m])) == 0.0 and float(p["d_bar"][m]) > 0.0
    ]
    if not rest:
        return None
    ratios = np.vstack([run.joint_peak[m] / (gains * float(p["d_bar"][m])) for m in rest])
    ratios = np.where(np.isfinite(ratios), ratios, np.inf)
    worst = np.max(ratios, axis=0)
    at = [batch.names[rest[int(i)]] for i in np.argmax(ratios, axis=0)]
    violations = [
        {"scenario": batch.names[m], "joint_ratio": float(np.max(ratios[k])), "ok": False}
        for k, m in enumerate(rest)
        if np.max(ratios[k]) > 1.0 + tolerance
    ]
    d = float(max(p["d_bar"][m] for m in rest))
    return to_jsonable(
        {
            "scenarios": len(rest),
            "d_sup_Nm": d,
            "bound_position_rad": (gains[:n] * d).tolist(),
            "bound_speed_rad_s": (gains[n:] * d).tolist(),
            "ratio_position": worst[:n].tolist(),
            "ratio_speed": worst[n:].tolist(),
            "worst_ratio": float(np.max(worst)),
            "worst_scenario": at,
            "violations": violations,
            "evidence": "sampled",
        }
    )


def merge_joints(a: dict[str, Any] | None, b: dict[str, Any] | None) -> dict[str, Any] | None:
    """Two per-joint checks (:func:`joint_check`) of disjoint scenario sets as one.

    Each ratio is already per its scenario's ``sup|d|``, so the merged ratio of a joint is
    the larger; the stated bounds are those at the larger ``sup|d|`` (linear in it).
    """
    if a is None or b is None:
        return a if b is None else b
    ra = [*a["ratio_position"], *a["ratio_speed"]]
    rb = [*b["ratio_position"], *b["ratio_speed"]]
    worst = [max(x, y) for x, y in zip(ra, rb, strict=True)]
    at = [
        wa if x >= y else wb
        for x, y, wa, wb in zip(ra, rb, a["worst_scenario"], b["worst_scenario"], strict=True)
    ]
    n = len(a["ratio_position"])
    top = a if a["d_sup_Nm"] >= b["d_sup_Nm"] else b
    return {
        **a,
        "scenarios": a["scenarios"] + b["scenarios"],
        "d_sup_Nm": top["d_sup_Nm"],
        "bound_position_rad": top["bound_position_rad"],
        "bound_speed_rad_s": top["bound_speed_rad_s"],
        "ratio_position": worst[:n],
        "ratio_speed": worst[n:],
        "worst_ratio": max(worst),
        "worst_scenario": at,
        "violations": [*a["violations"], *b["violations"]],
    }
