"""The weighted design stopped by its certified check: the enclosure's slack binds.

The counterexample-guided loop (:mod:`vimcert.design.cegis`) raises the design slack when
the certified check fails at a state the design itself satisfies (no counterexample): the
enclosure over-estimates the margin's loss by more than the slack. When the raised slack
leaves the sampled SDP infeasible, the requirement was met on every sample at the smaller
slack, so neither the requirement nor the region binds; the certified check does, on the
box where its bound is worst. This module builds that diagnosis.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vimcert.design.cegis import CegisOutcome
from vimcert.errors import InfeasibleDesign

__all__ = ["enclosure_binds", "slack_ran_out"]


def slack_ran_out(outcome: CegisOutcome) -> bool:
    """Whether the loop ended infeasible right after raising the slack for the enclosure.

    True when the final SDP has no gains, a certified check failed before it, and the
    loop's last action was a slack raise (not a counterexample: after one, the samples
    themselves may bind).
    """
    actions = [entry.get("action") for entry in outcome.history if "action" in entry]
    return (
        outcome.solution.gains is None
        and outcome.certificate is not None
        and not outcome.certificate.certified
        and bool(actions)
        and actions[-1] == "raised slack"
    )


def _box(detail: dict[str, Any]) -> str:
    box = detail.get("worst_box")
    if not box:
        return "not recorded"
    lo, hi = np.asarray(box["q_min"], dtype=float), np.asarray(box["q_max"], dtype=float)
    return " x ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(lo, hi, strict=True)) + " rad"


def _checked_slack(outcome: CegisOutcome) -> float | None:
    """The largest slack at which the loop still had gains to check."""
    slacks = [float(e["slack"]) for e in outcome.history if "slack" in e]
    return max(slacks) if slacks else None


def enclosure_binds(outcome: CegisOutcome, requirement: str, boxes: int) -> InfeasibleDesign:
    """The diagnosis of :func:`slack_ran_out`: the certified check's enclosure slack binds.

    Parameters
    ----------
    outcome
        The loop's end state (``slack_ran_out(outcome)`` holds).
    requirement
        The requirement in words (``"|d| <= 23.73 N m"``).
    boxes
        The allowance of each certified check [boxes].
    """
    cert = outcome.certificate
    if cert is None:  # not a slack_ran_out outcome: nothing was checked to name
        return InfeasibleDesign(
            f"the sampled SDP does not meet {requirement} at the loop's slack",
            "lower the requirement",
        )
    worst = cert.worst_state or {}
    q = ", ".join(f"{v:.4g}" for v in worst.get("q", []))
    sampled = (
        ""
        if cert.worst_margin is None
        else f" (the design's own margin there: {cert.worst_margin:.4g})"
    )
    checked = _checked_slack(outcome)
    at = "" if checked is None else f" at design slack {checked:.3g}"
    used = cert.detail.get("boxes_used", cert.detail.get("boxes"))
    spent = "" if used is None else f" ({used} used)"
    return InfeasibleDesign(
        "the certified check's enclosure slack binds: the sampled SDP meets "
        f"{requirement}{at}, but on at most {cert.detail.get('check_boxes', boxes)} boxes "
        f"per check{spent} the certified check proved only lambda_min >= "
        f"{cert.margin_lower:.4g} (0 required) where the sampled states show no violation"
        f"{sampled}; raising the design slack to {outcome.slack:.3g} for the enclosure leaves "
        f"no damping that meets the requirement on the samples; binding box (the branch and "
        f"bound's worst at the end): {_box(cert.detail)}, worst state q = ({q}) rad",
        f"raise --check-boxes (now {boxes}) for a finer check, lower --tol, split the joint "
        "box, or lower the requirement slightly (the samples are not what binds)",
    )
