"""How the design and verify commands print gains and states in their tables."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["matrix_text", "state_text"]


def matrix_text(m: np.ndarray) -> str:
    """A gain matrix for a table: ``diag(...)`` when diagonal, else its rows."""
    m = np.asarray(m, dtype=float)
    if np.allclose(m, np.diag(np.diag(m))):
        return "diag(" + ", ".join(f"{v:.6g}" for v in np.diag(m)) + ")"
    return "[" + "; ".join(", ".join(f"{v:.6g}" for v in row) for row in m) + "]"


def state_text(ws: dict[str, Any] | None) -> str:
    """A worst state ``{"q": ..., "qd": ...}`` for a table (``-`` when there is none)."""
    if not ws:
        return "-"
    return (
        "q=["
        + ", ".join(f"{v:.4g}" for v in ws["q"])
        + "], qd=["
        + ", ".join(f"{v:.4g}" for v in ws["qd"])
        + "]"
    )
