"""Read SymPy ``srepr`` text (and plain ``a/(a + 1)`` arithmetic) without evaluating code.

Evidence records print SymPy objects with ``srepr``; a replaying checker reads them back.
``eval`` or ``sympify`` of such text would run whatever a forged record contains, so
:func:`parse` reads it with Python's parser (:mod:`ast`) and builds only calls of an
allow-list of SymPy classes, with literal integers, strings, lists, the keywords
``integer``, ``positive``, ``real``, ``nonnegative`` set to ``True``/``False``, and the
operators ``+ - * / **`` on names (plain symbols) and integers.

Examples
--------
>>> parse("Add(Symbol('a', real=True), Integer(1))")
a + 1
>>> parse("_p0/(_p0 + 1)")
_p0/(_p0 + 1)
>>> parse("__import__('os').system('true')")
Traceback (most recent call last):
...
vimcert.proof.srepr.ReprError: not allowed in a record: a call of something other than a SymPy class
"""

from __future__ import annotations

import ast
import re
from collections.abc import Callable
from typing import Any

import sympy as sp
from sympy.core.symbol import Str

__all__ = ["MAX_TEXT", "ReprError", "parse"]

#: Longest text read, in characters.
MAX_TEXT = 2_000_000

_CALLS: dict[str, Callable[..., Any]] = {
    "Symbol": sp.Symbol,
    "MatrixSymbol": sp.MatrixSymbol,
    "Str": Str,
    "Integer": sp.Integer,
    "Rational": sp.Rational,
    "Add": sp.Add,
    "Mul": sp.Mul,
    "Pow": sp.Pow,
    "MatAdd": sp.MatAdd,
    "MatMul": sp.MatMul,
    "MatPow": sp.MatPow,
    "Transpose": sp.Transpose,
    "Inverse": sp.Inverse,
    "Identity": sp.Identity,
    "ZeroMatrix": sp.ZeroMatrix,
    "BlockMatrix": sp.BlockMatrix,
    "ImmutableDenseMatrix": sp.ImmutableDenseMatrix,
}
_KEYWORDS = frozenset({"integer", "positive", "real", "nonnegative", "commutative"})
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


class ReprError(ValueError):
    """Text that is not an allowed SymPy printout."""


def parse(text: str) -> Any:
    """The SymPy object printed as ``text``; :class:`ReprError` on anything else."""
    if not isinstance(text, str) or len(text) > MAX_TEXT:
        raise ReprError("a record entry must be a string of at most 2e6 characters")
    try:
        tree = ast.parse(text, mode="eval")
        return _build(tree.body)
    except ReprError:
        raise
    except (SyntaxError, RecursionError, MemoryError) as exc:
        raise ReprError(f"unreadable record entry: {type(exc).__name__}") from exc
    except (TypeError, ValueError, ArithmeticError, AttributeError) as exc:
        raise ReprError(f"ill-formed record entry: {type(exc).__name__}: {exc}") from exc


def _build(node: ast.AST) -> Any:
    if isinstance(node, ast.Constant):
        value = node.value
        if type(value) is int and abs(value).bit_length() <= 16384:
            return value
        if type(value) is str and len(value) <= 200:
            return value
        if type(value) is bool:
            return value
        raise ReprError(f"not allowed in a record: the constant {str(value)[:20]}")
    if isinstance(node, ast.List):
        return [_build(e) for e in node.elts]
    if isinstance(node, ast.Name):
        if not _NAME.match(node.id) or node.id in _CALLS:
            raise ReprError(f"not allowed in a record: the name {node.id}")
        return sp.Symbol(node.id)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        value = _number_or_expr(_build(node.operand))
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        a, b = _number_or_expr(_build(node.left)), _number_or_expr(_build(node.right))
        if isinstance(node.op, ast.Pow) and not (isinstance(b, int) and abs(b) <= 64):
            raise ReprError("not allowed in a record: a power other than a small integer")
        return _BINARY[type(node.op)](a, b)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        make = _CALLS.get(node.func.id)
        if make is None:
            raise ReprError(f"not allowed in a record: a call of {node.func.id}")
        args = [_build(a) for a in node.args]
        kwargs = {}
        for kw in node.keywords:
            if kw.arg not in _KEYWORDS or node.func.id != "Symbol":
                raise ReprError(f"not allowed in a record: the keyword {kw.arg}")
            value = _build(kw.value)
            if type(value) is not bool:
                raise ReprError(f"not allowed in a record: {kw.arg}={value!r}")
            kwargs[kw.arg] = value
        return make(*args, **kwargs)
    if isinstance(node, ast.Call):
        raise ReprError("not allowed in a record: a call of something other than a SymPy class")
    raise ReprError(f"not allowed in a record: {type(node).__name__}")


def _number_or_expr(value: Any) -> Any:
    if isinstance(value, int) and not isinstance(value, bool):
        return sp.Integer(value)
    if isinstance(value, sp.Expr):
        return value
    raise ReprError("not allowed in a record: arithmetic on a non-number")
