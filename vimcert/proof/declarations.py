"""Declarations of a derivation: objects, scalar ranges, theorems and chains of steps.

A derivation module builds one :class:`Derivation`. Objects are SymPy matrix symbols of a
symbolic dimension ``n`` (vectors are ``n x 1``), so expressions are written as the paper
prints them (``x2.T*H*x2/2``) and typeset with SymPy's printers. Nothing here decides
anything; the kernel modules read these declarations.

Examples
--------
>>> from vimcert.proof import Derivation, pd
>>> P = Derivation("demo")
>>> a = P.scalar("a", gt=0)
>>> x = P.vector("x")
>>> K = P.matrix("K", symmetric=True, pd=True)
>>> T = P.theorem("t")
>>> T.start("s0", a * x.T * K * x)
>>> T.step("s1", "=", x.T * (a * K) * x)
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.errors import DerivationError
from vimcert.proof.algebra import time_derivative
from vimcert.proof.display import latex, tex_name
from vimcert.proof.facts import Definite, SumOfSquares
from vimcert.proof.kernel.declared import MatrixInfo, ScalarRange
from vimcert.proof.kernel.symbols import n
from vimcert.proof.wellformed import check_expression, check_name, exact_bound

__all__ = [
    "RELATIONS",
    "Derivation",
    "Step",
    "Theorem",
    "iter_steps",
]

#: The relations a step may state to its reference step.
RELATIONS: tuple[str, ...] = ("=", "<=", "<")

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


@dataclass
class Step:
    """One line of a chain: ``reference RELATION expr`` (a start has no relation)."""

    id: str
    relation: str | None
    expr: MatrixExpr
    ref: str | None = None
    uses: tuple[str, ...] = ()
    hint: SumOfSquares | None = None
    note: str = ""
    label: str = ""


def _as_fraction(value: object, what: str) -> Fraction:
    return exact_bound(value, what)


class Theorem:
    """A chain (or several sub-chains) of steps under a set of assumptions.

    Create with :meth:`Derivation.theorem`.
    """

    def __init__(
        self, derivation: Derivation, id: str, title: str, constant: Iterable[sp.MatrixSymbol]
    ):
        self.derivation = derivation
        self.id = id
        self.title = title
        self.constant: set[sp.MatrixSymbol] = set(constant)
        self.assumptions: list[Definite] = []
        self.dynamics_eqs: list[tuple[MatrixExpr, MatrixExpr]] = []
        self.ranges: dict[sp.Symbol, ScalarRange] = {}
        self.steps: list[Step] = []
        self.conclusion: str = ""

    # -- assumptions -------------------------------------------------------------------
    def assume(self, *facts: Definite | sp.Basic) -> None:
        """Add assumptions: :func:`pd`/:func:`psd` facts or scalar bounds like ``alpha < 1``."""
        for fact in facts:
            if isinstance(fact, Definite):
                shape = getattr(fact.expr, "shape", None)
                if not isinstance(fact.expr, MatrixExpr) or shape is None or shape[0] != shape[1]:
                    raise DerivationError(
                        self.derivation.name,
                        f"theorem {self.id}: assumption {fact.text()} needs a square matrix, "
                        f"got shape {shape}",
                    )
                self.derivation.check_symbols(fact.expr, f"theorem {self.id}: assumption")
                self.assumptions.append(fact)
            elif isinstance(fact, sp.core.relational.Relational):
                self._assume_bound(fact)
            else:
                raise DerivationError(
                    self.derivation.name, f"theorem {self.id}: cannot assume {fact!r}"
                )

    def _assume_bound(self, rel: sp.core.relational.Relational) -> None:
        lhs, rhs = rel.lhs, rel.rhs
        op = rel.rel_op
        if isinstance(rhs, sp.Symbol) and not isinstance(lhs, sp.Symbol):
            lhs, rhs = rhs, lhs
            op = {"<": ">", "<=": ">=", ">": "<", ">=": "<="}.get(op, op)
        if not isinstance(lhs, sp.Symbol) or lhs not in self.derivation.scalars:
            raise DerivationError(
                self.derivation.name,
                f"theorem {self.id}: bound {rel} must compare a declared scalar with a number",
            )
        bound = _as_fraction(rhs, self.derivation.name)
        new = {
            "<": ScalarRange(hi=bound),
            "<=": ScalarRange(hi=bound, hi_closed=True),
            ">": ScalarRange(lo=bound),
            ">=": ScalarRange(lo=bound, lo_closed=True),
        }.get(op)
        if new is None:
            raise DerivationError(
                self.derivation.name, f"theorem {self.id}: unsupported bound {rel}"
            )
        merged = self.range(lhs).meet(new)
        if merged.is_empty():
            raise DerivationError(
                self.derivation.name,
                f"theorem {self.id}: contradictory assumptions on {lhs}: {self.range(lhs).text(str(lhs))} and {rel}",
            )
        self.ranges[lhs] = merged

    def range(self, s: sp.Symbol) -> ScalarRange:
        """The range of scalar ``s`` in this theorem."""
        return self.ranges.get(s, self.derivation.scalars.get(s, ScalarRange()))

    def dynamics(self, lhs: MatrixExpr, rhs: MatrixExpr) -> None:
        """Declare the closed-loop dynamics ``lhs = rhs`` used in time derivatives."""
        if lhs.shape != rhs.shape:
            raise DerivationError(
                self.derivation.name,
                f"theorem {self.id}: dynamics sides have shapes {lhs.shape} and {rhs.shape}",
            )
        self.derivation.check_symbols(lhs, f"theorem {self.id}: dynamics")
        self.derivation.check_symbols(rhs, f"theorem {self.id}: dynamics")
        self.dynamics_eqs.append((lhs, rhs))

    # -- chain -------------------------------------------------------------------------
    def start(self, id: str, expr: MatrixExpr, label: str = "", note: str = "") -> None:
        """Open a (sub-)chain at ``expr``; later steps relate to it."""
        self._add(Step(id, None, self._scalar(id, expr), note=note, label=label))

    def step(
        self,
        id: str,
        relation: str | MatrixExpr | None = None,
        expr: MatrixExpr | None = None,
        *,
        ref: str | None = None,
        uses: Sequence[str] = (),
        hint: SumOfSquares | None = None,
        note: str = "",
    ) -> None:
        """Add ``reference RELATION expr``; the reference is the previous step unless ``ref``."""
        if not isinstance(relation, str) or expr is None:
            raise DerivationError(
                self.derivation.name,
                f"step {id} has no relation; write step({id!r}, '=', expr) with one of {', '.join(RELATIONS)}",
            )
        if relation not in RELATIONS:
            raise DerivationError(
                self.derivation.name,
                f"step {id}: unknown relation {relation!r}; use one of {', '.join(RELATIONS)}",
            )
        if not self.steps and ref is None:
            raise DerivationError(
                self.derivation.name, f"step {id}: the chain has no start; call start() first"
            )
        known = {s.id for t in self.derivation.theorems for s in t.steps}
        for r in ([ref] if ref else []) + list(uses):
            if r not in known:
                raise DerivationError(
                    self.derivation.name, f"step {id} refers to unknown step {r!r}"
                )
        if hint is not None and not isinstance(hint, SumOfSquares):
            raise DerivationError(
                self.derivation.name, f"step {id}: hint must be a certificate(...)"
            )
        for i, term in enumerate(hint.terms if hint is not None else (), 1):
            where = f"step {id}: certificate term {i}"
            for part in (term.coeff, term.w, term.M, *(x for pair in term.psd_by for x in pair)):
                if part is not None:
                    self.derivation.check_symbols(part, where)
        self._add(Step(id, relation, self._scalar(id, expr), ref, tuple(uses), hint, note))

    def conclude(self, text: str) -> None:
        """State the theorem's conclusion (shown in reports)."""
        self.conclusion = text

    def _scalar(self, id: str, expr: object) -> MatrixExpr:
        if not isinstance(expr, MatrixExpr) or expr.shape != (1, 1):
            shape = getattr(expr, "shape", type(expr).__name__)
            raise DerivationError(
                self.derivation.name,
                f"step {id}: expression must be a scalar form like x.T*M*x, got {shape}",
            )
        return expr

    def _add(self, step: Step) -> None:
        if any(s.id == step.id for t in self.derivation.theorems for s in t.steps):
            raise DerivationError(self.derivation.name, f"duplicate step id {step.id!r}")
        self.derivation.check_symbols(step.expr, f"step {step.id}")
        self.steps.append(step)

    def reference(self, step: Step) -> Step:
        """The step that ``step`` relates to."""
        if step.ref is not None:
            return next(s for t in self.derivation.theorems for s in t.steps if s.id == step.ref)
        i = self.steps.index(step)
        return self.steps[i - 1]

    # -- time derivative ---------------------------------------------------------------
    def derivative_of(self, sym: sp.MatrixSymbol) -> MatrixExpr:
        """The time derivative of an object in this theorem (zero when constant)."""
        info = self.derivation.objects[sym]
        if sym in self.constant or info.constant:
            return sp.ZeroMatrix(*sym.shape)
        if info.derivative is None:
            raise DerivationError(
                self.derivation.name,
                f"theorem {self.id}: {sym} has no declared time derivative (pass derivative=... or constant=True)",
            )
        return info.derivative

    def ddt(self, expr: MatrixExpr) -> MatrixExpr:
        """Time derivative of ``expr`` by the product rule with the declared derivatives."""
        return time_derivative(expr, self)


class Derivation:
    """A derivation: declared objects and theorems (chains of steps).

    Parameters
    ----------
    name
        Short name (``park-choi-2020``).
    title
        Human title.
    """

    def __init__(self, name: str, title: str = "") -> None:
        self.name = name
        self.title = title
        self.objects: dict[sp.MatrixSymbol, MatrixInfo] = {}
        self.scalars: dict[sp.Symbol, ScalarRange] = {}
        self.norms: dict[sp.Symbol, sp.MatrixSymbol] = {}
        self.tex: dict[str, str] = {}
        self.theorems: list[Theorem] = []
        self.report_spec: dict[str, object] = {}

    def _check_name(self, name: str) -> None:
        if not _NAME.match(name):
            raise DerivationError(self.name, f"invalid object name {name!r}")
        check_name(name, self.name)
        if name in self.tex:
            raise DerivationError(self.name, f"object {name!r} declared twice")

    def scalar(
        self,
        name: str,
        *,
        gt: object = None,
        ge: object = None,
        lt: object = None,
        le: object = None,
        tex: str = "",
    ) -> sp.Symbol:
        """Declare a constant scalar with optional bounds (``gt=0, lt=1`` for ``0 < s < 1``)."""
        self._check_name(name)
        rng = ScalarRange()
        for value, part in ((gt, "gt"), (ge, "ge"), (lt, "lt"), (le, "le")):
            if value is None:
                continue
            b = _as_fraction(value, self.name)
            rng = rng.meet(
                {
                    "gt": ScalarRange(lo=b),
                    "ge": ScalarRange(lo=b, lo_closed=True),
                    "lt": ScalarRange(hi=b),
                    "le": ScalarRange(hi=b, hi_closed=True),
                }[part]
            )
        if rng.is_empty():
            raise DerivationError(self.name, f"contradictory assumptions on scalar {name}")
        s = sp.Symbol(name, real=True)
        self.scalars[s] = rng
        self.tex[name] = tex or tex_name(name)
        return s

    def vector(
        self, name: str, *, derivative: str | None = None, nonzero: bool = False, tex: str = ""
    ) -> sp.MatrixSymbol:
        """Declare an ``n``-vector; ``derivative`` names its time derivative (created if new)."""
        return self._declare(name, "vector", False, None, derivative, False, nonzero, tex)

    def vectors(self, names: str) -> list[sp.MatrixSymbol]:
        """Declare several vectors at once: ``vectors("x1 x2 d")``."""
        return [self.vector(nm) for nm in names.split()]

    def matrix(
        self,
        name: str,
        *,
        symmetric: bool = False,
        pd: bool = False,
        psd: bool = False,
        derivative: str | None = None,
        constant: bool = False,
        tex: str = "",
    ) -> sp.MatrixSymbol:
        """Declare an ``n x n`` matrix; ``pd``/``psd`` imply symmetric.

        ``derivative`` names its time derivative (a new symbol, symmetric when this one is);
        ``constant=True`` makes the derivative zero.
        """
        definite = "pd" if pd else ("psd" if psd else None)
        return self._declare(
            name,
            "matrix",
            symmetric or definite is not None,
            definite,
            derivative,
            constant,
            False,
            tex,
        )

    def _declare(
        self,
        name: str,
        kind: str,
        symmetric: bool,
        definite: str | None,
        derivative: str | None,
        constant: bool,
        nonzero: bool,
        tex: str,
    ) -> sp.MatrixSymbol:
        self._check_name(name)
        shape = (n, 1) if kind == "vector" else (n, n)
        sym = sp.MatrixSymbol(name, *shape)
        info = MatrixInfo(
            sym, kind, symmetric, definite, None, constant, nonzero, tex or tex_name(name)
        )
        self.objects[sym] = info
        self.tex[name] = info.tex
        if derivative is not None:
            existing = self.get(derivative)
            if existing is None:
                existing = self._declare(derivative, kind, symmetric, None, None, False, False, "")
            if not isinstance(existing, sp.MatrixSymbol) or existing.shape != shape:
                raise DerivationError(
                    self.name, f"derivative {derivative} of {name} has the wrong kind"
                )
            info.derivative = existing
        return sym

    def norm_sq(self, v: sp.MatrixSymbol) -> sp.Symbol:
        """The scalar ``|v|^2 = v^T v``, usable in denominators (``v`` is then assumed nonzero)."""
        if v not in self.objects or self.objects[v].kind != "vector":
            raise DerivationError(self.name, f"norm_sq needs a declared vector, got {v}")
        for s, w in self.norms.items():
            if w == v:
                return s
        s = sp.Symbol(f"|{v.name}|^2", positive=True)
        self.norms[s] = v
        self.objects[v].nonzero = True
        self.tex[s.name] = f"\\|{self.objects[v].tex}\\|^{{2}}"
        return s

    def get(self, name: str) -> sp.Basic | None:
        """The declared object called ``name``, or None."""
        for sym in self.objects:
            if sym.name == name:
                return sym
        for s in self.scalars:
            if s.name == name:
                return s
        return None

    def __getitem__(self, name: str) -> sp.Basic:
        found = self.get(name)
        if found is None:
            raise DerivationError(self.name, f"unknown symbol {name!r}")
        return found

    def theorem(
        self, id: str, title: str = "", *, constant: Iterable[sp.MatrixSymbol] = ()
    ) -> Theorem:
        """Start a theorem; ``constant`` lists time-varying objects held constant in it."""
        if any(t.id == id for t in self.theorems):
            raise DerivationError(self.name, f"duplicate theorem id {id!r}")
        t = Theorem(self, id, title, constant)
        self.theorems.append(t)
        return t

    def declare_report(self, **entries: object) -> None:
        """Declare what this derivation's report contains beyond its own theorems.

        The values are plain data (strings, numbers, booleans, and lists or string-keyed
        dicts of them), so the declaration survives serialisation unchanged; which keys the
        report reads is documented by the report stage. Declaring a key twice is an error.
        """
        for key, value in entries.items():
            if key in self.report_spec:
                raise DerivationError(self.name, f"report entry {key!r} declared twice")
            _check_plain(value, self.name, f"report entry {key!r}")
            self.report_spec[key] = value

    def check_symbols(self, expr: sp.Basic, where: str) -> None:
        """Raise :class:`DerivationError` on a symbol this derivation did not declare, an
        inexact number, or an expression too large for an exact check."""
        check_expression(expr, self.name, where)
        for s in expr.free_symbols:
            if s == n:
                continue
            if isinstance(s, sp.MatrixSymbol):
                if s not in self.objects:
                    raise DerivationError(
                        self.name,
                        f"{where}: unknown symbol {s.name!r} (declare it with vector()/matrix())",
                    )
            elif s not in self.scalars and s not in self.norms:
                raise DerivationError(
                    self.name, f"{where}: unknown symbol {s!s} (declare it with scalar())"
                )

    def latex(self, expr: sp.Basic) -> str:
        """LaTeX of an expression with the declared display names (``\\dot{H}``, ``x_{2}``)."""
        return latex(expr, self.tex)


def _check_plain(value: object, name: str, where: str, depth: int = 0) -> None:
    """Refuse anything but JSON-plain data (no objects, no NaN or infinities)."""
    if depth > 8:
        raise DerivationError(name, f"{where}: nested too deeply")
    if value is None or isinstance(value, bool | str):
        return
    if isinstance(value, int | float):
        if not math.isfinite(value):
            raise DerivationError(name, f"{where}: not a finite number")
        return
    if isinstance(value, list | tuple):
        for item in value:
            _check_plain(item, name, where, depth + 1)
        return
    if isinstance(value, dict):
        for key, item in value.items():
            if not isinstance(key, str):
                raise DerivationError(name, f"{where}: dict keys must be strings")
            _check_plain(item, name, where, depth + 1)
        return
    raise DerivationError(name, f"{where}: {type(value).__name__} is not plain data")


def iter_steps(derivation: Derivation) -> Iterable[tuple[Theorem, Step]]:
    """Every (theorem, step) pair in declaration order."""
    for t in derivation.theorems:
        for s in t.steps:
            yield t, s
