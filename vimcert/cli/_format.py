"""How the design and verify commands print gains and states in their tables."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

__all__ = ["covered_text", "matrix_text", "plain", "state_text"]


def plain(text: str) -> str:
    r"""``text`` shown as is: rich would read ``[rad, rad/s]`` as a style tag and drop it.

    Examples
    --------
    >>> print(plain("|x(0)| <= 0.3 [rad, rad/s]"))
    |x(0)| <= 0.3 \[rad, rad/s]
    """
    from rich.markup import escape

    return escape(text)


def covered_text(workspace: dict[str, Any]) -> str:
    """What a certificate covers: the joint box and the speed box, with units.

    Examples
    --------
    >>> covered_text({"q_min": [-1.0, -2.0], "q_max": [1.0, 2.0], "v_max": [2.0, 2.0]})
    'q in [-1, 1] x [-2, 2] rad, |qdot_i| <= [2, 2] rad/s'
    """
    box = " x ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(workspace["q_min"], workspace["q_max"]))
    speeds = ", ".join(f"{v:.4g}" for v in workspace["v_max"])
    return f"q in {box} rad, |qdot_i| <= [{speeds}] rad/s"


def matrix_text(m: np.ndarray) -> str:
    """A gain matrix for a table: ``diag(...)`` when diagonal, else its rows."""
    import numpy as np

    m = np.asarray(m, dtype=float)
    if np.allclose(m, np.diag(np.diag(m))):
        return "diag(" + ", ".join(f"{v:.6g}" for v in np.diag(m)) + ")"
    return "[" + "; ".join(", ".join(f"{v:.6g}" for v in row) for row in m) + "]"


def state_text(ws: dict[str, Any] | None) -> str:
    """A worst state ``{"q": ..., "qd": ...}`` for a table (``-`` when there is none).

    Examples
    --------
    >>> state_text({"q": [0.5, 1.0], "qd": [0.0, -2.0]})
    'q=[0.5, 1] rad, qd=[0, -2] rad/s'
    """
    if not ws:
        return "-"
    return (
        "q=["
        + ", ".join(f"{v:.4g}" for v in ws["q"])
        + "] rad, qd=["
        + ", ".join(f"{v:.4g}" for v in ws["qd"])
        + "] rad/s"
    )
