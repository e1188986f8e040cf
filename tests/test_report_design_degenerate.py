"""The gain-design table flags a degenerate certificate (decay below the 10 s floor).

Oracle: :func:`vimcert.design.degenerate.degenerate_reason` on the row's decay rate; a row
above the floor (the false variant) reads "certified" and has no such paragraph.
"""

from __future__ import annotations

from typing import Any

from vimcert.design.degenerate import degenerate_reason
from vimcert.report.model import Paragraph, Table, Verdict
from vimcert.report.sections.design import _section_content


def _design(condition: str, decay: float) -> dict[str, Any]:
    return {
        "condition": condition,
        "status": "certified",
        "certified": True,
        "parameter": 1e-4,
        "K0": [[180.0, 0.0], [0.0, 120.0]],
        "D": [[5.0, 0.0], [0.0, 3.0]],
        "objective": 8.0,
        "objective_kind": "damping-only",
        "iterations": 1,
        "degenerate": degenerate_reason(decay, 1e-4),
        "notes": [],
        "command": f"vimcert design --condition {condition}",
    }


def _text(block: Any) -> str:
    return "".join(p if isinstance(p, str) else getattr(p, "text", "") for p in block.parts)


def test_a_slow_certificate_is_flagged_and_a_fast_one_is_not() -> None:
    run = {
        "workspace": {"v_max": [3.0, 3.0]},
        "file": "g.yaml",
        "checks": [],
        "designs": [_design("iss", 1e-4), _design("iss-weighted", 0.2)],
    }
    blocks, _ = _section_content({"planar2": run})
    (table,) = [b for b in blocks if isinstance(b, Table) and "objective (minimised)" in b.header]
    words = {row[0].text: row[1].text for row in table.rows if isinstance(row[1], Verdict)}
    assert words == {"iss": "certified, degenerate", "iss-weighted": "certified"}
    said = [_text(b) for b in blocks if isinstance(b, Paragraph)]
    reason = degenerate_reason(1e-4, 1e-4)
    assert reason is not None and "time constant 1e+04 s" in reason["reason"]
    assert any("is degenerate" in t and reason["reason"] in t for t in said), said
    assert sum("is degenerate" in t for t in said) == 1
