"""The worst-case batch of a falsification: each joint's worst input on RK4's fixed grid.

For each joint, quantity and sign, :func:`vimcert.crosscheck.families.worst_case_table`
gives the exact worst-case disturbance of the loop linearised at the set point; this module
sizes its horizon, writes the tables into a batch's parameters and joins its run to the
families' run, one row per scenario.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from vimcert.crosscheck.batch import BatchRun
from vimcert.crosscheck.families import WORST_CASE_LATE, worst_case_table

__all__ = ["concat_runs", "worst_case_steps", "worst_case_tables"]


def worst_case_steps(
    H: np.ndarray, D: np.ndarray, K: np.ndarray, dt: float, steps: int, cap: int
) -> int:
    """RK4 steps of the worst-case batch: the slowest mode settled to 0.1 %, within budget.

    The worst case's peak is at :data:`WORST_CASE_LATE` of the horizon at the latest, so the
    horizon is ``ln(1000) / lambda_slow / WORST_CASE_LATE``: at least ``steps`` (the
    families' budget), at most ``cap`` steps.
    """
    n = H.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(H, K), -np.linalg.solve(H, D)]])
    slow = float(np.min(np.abs(np.linalg.eigvals(a).real)))
    want = math.log(1000.0) / slow / WORST_CASE_LATE if slow > 0 else math.inf
    need = cap if not math.isfinite(want) else math.ceil(want / dt)
    return int(min(max(need, steps), cap))


def concat_runs(a: BatchRun, b: BatchRun) -> BatchRun:
    """Two batches on the same step as one (``b``'s rows after ``a``'s; the shorter padded
    with NaN, which the plots leave out)."""
    steps = max(a.t.size, b.t.size)

    def pad(x: np.ndarray | None) -> np.ndarray | None:
        if x is None:
            return None
        out = np.full((x.shape[0], steps, *x.shape[2:]), np.nan)
        out[:, : x.shape[1]] = x
        return out

    def both(x: np.ndarray | None, y: np.ndarray | None) -> np.ndarray | None:
        if x is None or y is None:
            return None
        return np.concatenate([x, y], axis=0)

    def padded(x: np.ndarray | None, y: np.ndarray | None) -> np.ndarray | None:
        return both(pad(x), pad(y))

    x_norm = padded(a.x_norm, b.x_norm)
    factors = padded(a.factors, b.factors)
    assert x_norm is not None and factors is not None
    return BatchRun(
        t=a.t if a.t.size >= b.t.size else b.t,
        x_norm=x_norm,
        speed_ratio=np.concatenate([a.speed_ratio, b.speed_ratio]),
        box_exit=np.concatenate([a.box_exit, b.box_exit]),
        states=padded(a.states, b.states),
        factors=factors,
        w_norm=padded(a.w_norm, b.w_norm),
        joint_peak=both(a.joint_peak, b.joint_peak),
        work=a.work,
    )


def worst_case_tables(
    batch: Any,
    p: dict[str, np.ndarray],
    H_d: np.ndarray,
    D: np.ndarray,
    base: np.ndarray,
    dt: float,
    steps: int,
) -> None:
    """Fill the worst-case inputs of the batch's table scenarios (:func:`worst_case_table`).

    Each is the linear loop's worst case at the set point with that scenario's constant
    stiffness ``f0 K_lo``; its predicted linear peak is recorded beside the scenario.
    """
    rows = [m for m, code in enumerate(p["d_target"]) if code >= 0]
    n = H_d.shape[0]
    tables = np.zeros((len(rows), 2 * steps + 1, n))
    p["d_row"] = np.full(len(batch.names), -1, dtype=int)
    for r, m in enumerate(rows):
        K = float(p["f0"][m]) * base
        tables[r], t_peak, gain = worst_case_table(H_d, D, K, int(p["d_target"][m]), dt, steps)
        p["d_row"][m] = r
        batch.describe[m]["t_peak_s"] = t_peak
        batch.describe[m]["linear_peak"] = gain * float(p["d_bar"][m])
    p["d_table"] = tables
    p["d_step"] = np.asarray(0.5 * dt)
