"""The kernel's verdicts: a word only the kernel constructs, and what it rests on.

:class:`Verdict` is a ``str`` (so reports compare and print it) whose constructor needs
the kernel's private seal; code outside the kernel can read a verdict but cannot make one
from a string.

Examples
--------
>>> Verdict("verified")
Traceback (most recent call last):
...
TypeError: a Verdict is made by the proof kernel only
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["WORDS", "Counterexample", "Decision", "Verdict", "Witness"]

#: Step verdicts, chain states and theorem verdicts.
WORDS = frozenset(
    {
        "verified",
        "refuted",
        "inconsistent",
        "inconclusive",
        "intact",
        "broken",
        "proven",
        "not proven",
        "no steps",
        "proven from assumptions not shown consistent",
    }
)
_SEAL = object()


class Verdict(str):
    """A verdict word (``verified``, ``refuted``, ...) made by the kernel."""

    __slots__ = ()

    def __new__(cls, word: str, seal: object = None) -> Verdict:
        if seal is not _SEAL:
            raise TypeError("a Verdict is made by the proof kernel only")
        if word not in WORDS:
            raise ValueError(f"unknown verdict {word!r}")
        return super().__new__(cls, word)

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        # a cached audit (pickle) comes back through the kernel's own constructor
        return (_restore, (str(self),))


def _restore(word: str) -> Verdict:
    return Verdict(word, _SEAL)


def make(word: str) -> Verdict:
    """The kernel's constructor (kernel modules only)."""
    return Verdict(word, _SEAL)


@dataclass(frozen=True)
class Counterexample:
    """An exact instance that satisfies the assumptions and violates a step.

    Attributes
    ----------
    n
        The dimension.
    values
        Every object's value as rational strings (vectors as lists, matrices as rows).
    lhs, rhs
        Exact values of the two sides.
    """

    n: int
    values: Mapping[str, Any]
    lhs: str
    rhs: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return {"n": self.n, "values": dict(self.values), "lhs": self.lhs, "rhs": self.rhs}

    def text(self) -> str:
        """One-line form."""
        vals = ", ".join(f"{k}={v}" for k, v in self.values.items())
        return f"n={self.n}: {vals}; lhs={self.lhs}, rhs={self.rhs}"


@dataclass(frozen=True)
class Witness:
    """An exact instance at which the dynamics contradict a declaration.

    Attributes
    ----------
    n
        The dimension.
    values
        The objects' values as rational strings; every declaration, assumption and
        dynamics equation holds except ``broken``.
    broken
        The declaration the dynamics break there (``Kdot = Kdot^T``).
    equation
        The dynamics equation, as solved.
    """

    n: int
    values: Mapping[str, Any]
    broken: str
    equation: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return {
            "n": self.n,
            "values": dict(self.values),
            "broken": self.broken,
            "equation": self.equation,
        }

    def text(self) -> str:
        """One-line form."""
        vals = ", ".join(f"{k}={v}" for k, v in self.values.items())
        return f"n={self.n}: {vals}; breaks {self.broken}"


@dataclass(frozen=True)
class Decision:
    """A step's verdict, its one-line evidence, the replayable record, and the exact
    counterexample (refuted) or witness (inconsistent)."""

    verdict: Verdict
    evidence: str
    record: Mapping[str, Any] = field(default_factory=dict)
    counterexample: Counterexample | None = None
    witness: Witness | None = None
