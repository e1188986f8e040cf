"""The :class:`Sandwich`: a sampled value and a certified bound around an extremum."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

__all__ = ["Sandwich"]


@dataclass(frozen=True)
class Sandwich:
    """``lower <= extremum <= upper`` for a supremum or infimum over a joint box.

    For a supremum (``sense="max"``) ``lower`` is attained at ``argmax`` (sampled) and
    ``upper`` is certified; for an infimum (``sense="min"``) ``lower`` is certified and
    ``upper`` is attained at ``argmax`` (then the arg-min; the name is kept uniform).

    Attributes
    ----------
    lower, upper
        The two sides.
    argmax
        Where the sampled side is attained.
    certified
        Whether the certified side is a rigorous bound over the whole box (every sub-box
        of the branch and bound accounted for, all enclosures finite).
    method
        How each side was obtained.
    gap
        ``(upper - lower) / max(|upper|, |lower|)``.
    boxes
        Sub-boxes bounded.
    time_s
        Wall time.
    converged
        Whether ``gap`` met the tolerance before the budget ran out.
    sense
        ``"max"`` or ``"min"``.
    detail
        Extra JSON-safe facts (for zeta: the maximising velocity direction).
    """

    lower: float
    upper: float
    argmax: NDArray[np.float64]
    certified: bool
    method: str
    gap: float
    boxes: int
    time_s: float
    converged: bool = False
    sense: Literal["max", "min"] = "max"
    detail: dict[str, Any] = field(default_factory=dict)

    @property
    def certified_value(self) -> float:
        """The certified side: ``upper`` for a supremum, ``lower`` for an infimum."""
        return self.upper if self.sense == "max" else self.lower

    @property
    def sampled_value(self) -> float:
        """The attained side."""
        return self.lower if self.sense == "max" else self.upper

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        out: dict[str, Any] = {
            "lower": self.lower,
            "upper": self.upper,
            "argmax": np.asarray(self.argmax).tolist(),
            "certified": self.certified,
            "converged": self.converged,
            "sense": self.sense,
            "certified_side": "upper" if self.sense == "max" else "lower",
            "method": self.method,
            "gap": self.gap,
            "boxes": self.boxes,
            "time_s": self.time_s,
        }
        out.update(self.detail)
        return out
