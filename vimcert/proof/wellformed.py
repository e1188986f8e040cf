"""Well-formedness of what a derivation writes: exact numbers, bounded sizes, free names.

These checks run when a derivation declares something (so a bad file fails at load, with
one line, exit 2); they reject, they never decide. The kernel does not rely on them for
soundness (it refuses inexact numbers itself, and bounds its own work), but they turn
what would be a confusing verdict or an endless expansion into a clear error:

- a floating-point number (``0.1`` is the binary fraction nearest 1/10, not 1/10, and
  SymPy's rational conversion would round it back to 1/10 or to 1/3);
- an integer power beyond :data:`MAX_POWER`, an expression beyond :data:`MAX_NODES`
  nodes or :data:`MAX_TERMS` expanded terms, a number beyond :data:`MAX_BITS` bits (an exact
  expansion of ``(s + 1)**100000`` or ``A**40`` never ends);
- a name the dimension ``n`` or a Python keyword uses.

Examples
--------
>>> import sympy as sp
>>> s = sp.Symbol("s")
>>> check_expression(s**2 + sp.Rational(1, 10), "demo", "step a")
>>> check_expression(s + 0.1, "demo", "step a")
Traceback (most recent call last):
...
vimcert.errors.DerivationError: derivation demo: step a: the floating-point number 0.1 is not exact; write sympy.Rational(1, 10)
"""

from __future__ import annotations

import itertools
import keyword
import math
from fractions import Fraction

import sympy as sp

from vimcert.errors import DerivationError
from vimcert.proof.kernel.symbols import n

__all__ = [
    "MAX_BITS",
    "MAX_NODES",
    "MAX_POWER",
    "MAX_TERMS",
    "check_expression",
    "check_name",
    "exact_bound",
]

#: Largest integer exponent (scalar or matrix power) a derivation may write.
MAX_POWER = 32

#: Largest expression (SymPy tree nodes) a derivation may write.
MAX_NODES = 20000

#: Largest numerator or denominator (bits) of a number a derivation may write.
MAX_BITS = 4096

#: Most terms an expression may have when expanded (an upper estimate).
MAX_TERMS = 100_000

#: Names a declaration may not take: the dimension, and Python's keywords (printed
#: evidence is read back as Python/SymPy).
RESERVED = frozenset({"n", *keyword.kwlist})


def _float_hint(f: sp.Float) -> str:
    text = str(float(f))
    q = Fraction(text)
    return f"the floating-point number {text} is not exact; write sympy.Rational({q.numerator}, {q.denominator})"


def _terms(expr: sp.Basic, memo: dict[sp.Basic, int]) -> int:
    """An upper bound on the terms of ``expr`` fully expanded (capped above MAX_TERMS)."""
    if expr in memo:
        return memo[expr]
    if isinstance(expr, sp.Add | sp.MatAdd):
        out = sum(_terms(a, memo) for a in expr.args)
    elif isinstance(expr, sp.Mul | sp.MatMul):
        out = 1
        for a in expr.args:
            out = min(out * _terms(a, memo), MAX_TERMS + 1)
    elif isinstance(expr, sp.Pow | sp.MatPow) and expr.exp.is_Integer:
        t, k = _terms(expr.args[0], memo), abs(int(expr.exp))
        out = math.comb(t + k - 1, k) if k <= MAX_POWER else MAX_TERMS + 1
    else:
        out = max([1, *(_terms(a, memo) for a in expr.args)])
    memo[expr] = min(out, MAX_TERMS + 1)
    return memo[expr]


def check_expression(expr: sp.Basic, source: str, where: str) -> None:
    """Raise :class:`DerivationError` on a float, a foreign class, a huge power, number or
    expression, or shapes that do not conform."""
    for count, node in enumerate(sp.preorder_traversal(expr), 1):
        if count > MAX_NODES:
            raise DerivationError(source, f"{where}: expression too large (over {MAX_NODES} nodes)")
        if not type(node).__module__.startswith("sympy."):
            raise DerivationError(
                source, f"{where}: {type(node).__name__} is not a SymPy class (defined elsewhere)"
            )
        if any(callable(getattr(type(node), k, None)) for k in getattr(node, "__dict__", ())):
            # an instance attribute shadows a SymPy method (A.doit = ...)
            raise DerivationError(source, f"{where}: {node} carries patched attributes")
        if isinstance(node, sp.Float):
            raise DerivationError(source, f"{where}: {_float_hint(node)}")
        if isinstance(node, sp.Rational) and max(abs(node.p), node.q).bit_length() > MAX_BITS:
            raise DerivationError(source, f"{where}: a number over {MAX_BITS} bits")
        if isinstance(node, sp.Pow | sp.MatPow):
            k = node.exp
            if k.is_Integer and abs(int(k)) > MAX_POWER:
                raise DerivationError(
                    source, f"{where}: power {k} too large for an exact check (at most {MAX_POWER})"
                )
        if isinstance(node, sp.MatrixExpr):
            _check_shape(node, source, where)
    if _n_as_scalar(expr):
        raise DerivationError(
            source,
            f"{where}: the dimension n is used as a scalar; n only sizes vectors and matrices "
            "(declare a scalar with scalar() for a number)",
        )
    if _terms(expr, {}) > MAX_TERMS:
        raise DerivationError(
            source, f"{where}: expression too large (over {MAX_TERMS} terms when expanded)"
        )


def _n_as_scalar(expr: sp.Basic) -> bool:
    """Whether ``n`` occurs other than as the size of a matrix symbol, identity or zero."""
    if isinstance(expr, sp.MatrixSymbol | sp.Identity | sp.ZeroMatrix):
        return False
    if expr == n:
        return True
    return any(_n_as_scalar(a) for a in expr.args)


def _check_shape(node: sp.MatrixExpr, source: str, where: str) -> None:
    """Shapes of an unevaluated sum or product (``evaluate=False`` skips SymPy's check)."""
    mats = [a for a in node.args if getattr(a, "is_Matrix", False)]
    bad = False
    if isinstance(node, sp.MatAdd):
        bad = any(a.shape != node.args[0].shape for a in node.args)
    elif isinstance(node, sp.MatMul):
        bad = any(a.shape[1] != b.shape[0] for a, b in itertools.pairwise(mats))
    elif isinstance(node, sp.MatPow | sp.Inverse):
        bad = not node.args[0].is_square
    if bad:
        raise DerivationError(source, f"{where}: shapes do not conform in {node}")


def check_name(name: str, where: str) -> None:
    """Raise :class:`DerivationError` when ``name`` is reserved."""
    if name in RESERVED:
        raise DerivationError(
            where, f"the name {name!r} is reserved (the dimension n or a Python keyword)"
        )


def exact_bound(value: object, where: str) -> Fraction:
    """A bound as an exact rational; a float only when it is exactly its decimal form.

    >>> exact_bound(0.5, "demo"), exact_bound("1/3", "demo")
    (Fraction(1, 2), Fraction(1, 3))
    """
    try:
        v = value if isinstance(value, float) else sp.sympify(value)
        if isinstance(v, float | sp.Float):
            exact = Fraction(float(v))
            if exact != Fraction(str(float(v))):
                raise DerivationError(where, f"bound: {_float_hint(sp.Float(v))}")
            return exact
        if not isinstance(v, sp.Rational):
            raise TypeError(f"{v} is not rational")
        if max(abs(v.p), v.q).bit_length() > MAX_BITS:
            raise DerivationError(where, f"a bound over {MAX_BITS} bits")
        return Fraction(int(v.p), int(v.q))
    except (TypeError, ValueError, sp.SympifyError, OverflowError) as exc:
        raise DerivationError(where, f"bound {value!r} is not a rational number") from exc
