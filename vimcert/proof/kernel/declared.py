"""What the kernel reads of a derivation: scalar ranges, object declarations, a theorem's view.

The kernel's verdicts depend on these types, so the kernel owns them. :class:`ScalarRange`
and :class:`MatrixInfo` are the data a derivation declares (built by
:mod:`vimcert.proof.declarations` while a module runs, or by :mod:`vimcert.proof.decode`
from a document). :class:`TheoremView` and :class:`DerivationView` name every attribute
the kernel and :mod:`vimcert.proof.algebra` read of a theorem and its derivation;
:class:`vimcert.proof.declarations.Theorem` and ``Derivation`` provide them. Typing the
kernel against these views, not the declaring classes, keeps the kernel free of any import
of the declaration module (which imports the algebra the kernel's checks use).

Examples
--------
>>> from fractions import Fraction
>>> ScalarRange(lo=Fraction(0), hi=Fraction(1)).text("alpha")
'0 < alpha < 1'
>>> ScalarRange(lo=Fraction(1)).meet(ScalarRange(hi=Fraction(1))).is_empty()
True
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Protocol

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.proof.facts import Definite

__all__ = ["DerivationView", "MatrixInfo", "ScalarRange", "TheoremView"]


@dataclass(frozen=True)
class ScalarRange:
    """Bounds of a scalar: ``lo < s`` (or ``<=`` when ``lo_closed``) and ``s < hi``."""

    lo: Fraction | None = None
    hi: Fraction | None = None
    lo_closed: bool = False
    hi_closed: bool = False

    def is_empty(self) -> bool:
        """Whether no real number satisfies the bounds."""
        if self.lo is None or self.hi is None:
            return False
        if self.lo < self.hi:
            return False
        return not (self.lo == self.hi and self.lo_closed and self.hi_closed)

    def meet(self, other: ScalarRange) -> ScalarRange:
        """The intersection of two ranges."""
        lo, lo_c = self.lo, self.lo_closed
        if other.lo is not None and (
            lo is None or other.lo > lo or (other.lo == lo and not other.lo_closed)
        ):
            lo, lo_c = other.lo, other.lo_closed
        hi, hi_c = self.hi, self.hi_closed
        if other.hi is not None and (
            hi is None or other.hi < hi or (other.hi == hi and not other.hi_closed)
        ):
            hi, hi_c = other.hi, other.hi_closed
        return ScalarRange(lo, hi, lo_c, hi_c)

    def text(self, name: str) -> str:
        """Human form, e.g. ``0 < alpha < 1``."""
        left = f"{self.lo} {'<=' if self.lo_closed else '<'} " if self.lo is not None else ""
        right = f" {'<=' if self.hi_closed else '<'} {self.hi}" if self.hi is not None else ""
        return f"{left}{name}{right}" if (left or right) else f"{name} real"


@dataclass
class MatrixInfo:
    """What a derivation declares about one matrix or vector symbol."""

    symbol: sp.MatrixSymbol
    kind: str  # "vector" | "matrix"
    symmetric: bool = False
    definite: str | None = None  # "pd" | "psd" | None
    derivative: sp.MatrixSymbol | None = None
    constant: bool = False
    nonzero: bool = False
    tex: str = ""


class DerivationView(Protocol):
    """What the kernel reads of a derivation."""

    @property
    def name(self) -> str:
        """The derivation's name (in error messages)."""

    @property
    def scalars(self) -> Mapping[sp.Symbol, ScalarRange]:
        """Every declared scalar with its declared range."""

    @property
    def objects(self) -> Mapping[sp.MatrixSymbol, MatrixInfo]:
        """Every declared matrix and vector."""

    @property
    def norms(self) -> Mapping[sp.Symbol, sp.MatrixSymbol]:
        """Each declared norm symbol ``nu = |v|^2`` with its vector ``v``."""


class TheoremView(Protocol):
    """What the kernel reads of a theorem."""

    @property
    def id(self) -> str:
        """The theorem's id."""

    @property
    def derivation(self) -> DerivationView:
        """The derivation that declares it."""

    @property
    def constant(self) -> set[sp.MatrixSymbol]:
        """The objects held constant in this theorem."""

    @property
    def assumptions(self) -> Sequence[Definite]:
        """Its PD/PSD assumptions."""

    @property
    def dynamics_eqs(self) -> Sequence[tuple[MatrixExpr, MatrixExpr]]:
        """Its dynamics equations ``lhs = rhs``."""

    def range(self, s: sp.Symbol) -> ScalarRange:
        """The range of scalar ``s`` in this theorem."""

    def derivative_of(self, sym: sp.MatrixSymbol) -> MatrixExpr:
        """The time derivative of an object in this theorem (zero when constant)."""
