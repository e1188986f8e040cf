"""The values of a derivation document, read by an allow-list: fields, numbers, expression trees.

Every reader takes a JSON value and where it is in the document, and returns the value only
when it has exactly the expected type and form (a record exactly its keys, a name the
declared-name pattern, a number an exact decimal string of at most
:data:`~vimcert.proof.wellformed.MAX_BITS` bits); otherwise it raises :class:`Malformed`,
which :func:`vimcert.proof.decode.decode_document` turns into one
:class:`~vimcert.errors.DerivationError` line. :class:`Expressions` rebuilds an expression
tree over the declared symbols, node by node from an allow-list of SymPy constructors,
never evaluating anything the document contains (trusted base).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.proof.kernel.symbols import n
from vimcert.proof.wellformed import MAX_BITS, check_name

__all__ = [
    "MAX_DEPTH",
    "Expressions",
    "Malformed",
    "array",
    "boolean",
    "declared_name",
    "exact_fraction",
    "record",
    "string",
]

#: Deepest nesting of an expression tree.
MAX_DEPTH = 200

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_DIGITS = MAX_BITS * 31 // 100 + 2  # decimal digits of a MAX_BITS-bit number, rounded up
_NUMBER = re.compile(rf"^-?[0-9]{{1,{_DIGITS}}}(/[0-9]{{1,{_DIGITS}}})?$")

Json = Any


class Malformed(Exception):
    """A malformed part of the document (turned into one DerivationError line)."""


def record(value: Json, keys: tuple[str, ...], where: str) -> dict[str, Json]:
    if type(value) is not dict:
        raise Malformed(f"{where}: expected an object, got {type(value).__name__}")
    extra = set(value) - set(keys)
    if extra:
        raise Malformed(f"{where}: unknown key {sorted(extra)[0]!r}")
    missing = [k for k in keys if k not in value]
    if missing:
        raise Malformed(f"{where}: missing key {missing[0]!r}")
    return value


def string(value: Json, where: str, optional: bool = False) -> Any:
    if value is None and optional:
        return None
    if type(value) is not str:
        raise Malformed(f"{where}: expected a string")
    return value


def boolean(value: Json, where: str) -> bool:
    if type(value) is not bool:
        raise Malformed(f"{where}: expected true or false")
    return value


def array(value: Json, where: str) -> list[Json]:
    if type(value) is not list:
        raise Malformed(f"{where}: expected a list")
    return value


def declared_name(value: Json, where: str) -> str:
    name = string(value, where)
    if not _NAME.match(name):
        raise Malformed(f"{where}: invalid name {name!r}")
    check_name(name, where)
    return str(name)


def exact_fraction(value: Json, where: str) -> Fraction | None:
    if value is None:
        return None
    text = string(value, where)
    if not _NUMBER.match(text):
        raise Malformed(f"{where}: {text[:40]!r} is not an exact number")
    q = Fraction(text)
    if max(abs(q.numerator), q.denominator).bit_length() > MAX_BITS:
        raise Malformed(f"{where}: a number over {MAX_BITS} bits")
    return q


class Expressions:
    """Expression trees over the declared symbols."""

    def __init__(self, matrices: dict[str, sp.MatrixSymbol], scalars: dict[str, sp.Symbol]):
        self.matrices = matrices
        self.scalars = scalars
        self.nodes = 0

    def __call__(self, tree: Json, where: str, depth: int = 0) -> sp.Basic:
        if depth > MAX_DEPTH:
            raise Malformed(f"{where}: expression nested deeper than {MAX_DEPTH}")
        self.nodes += 1
        if self.nodes > 2_000_000:
            raise Malformed(f"{where}: document has too many expression nodes")
        if type(tree) is not list or not tree or type(tree[0]) is not str:
            raise Malformed(f"{where}: an expression must be a list [tag, ...]")
        tag, args = tree[0], tree[1:]
        leaf = _LEAVES.get(tag)
        if leaf is not None:
            if len(args) != 1:
                raise Malformed(f"{where}: {tag} takes one value")
            return leaf(self, args[0], where)
        build = _BUILD.get(tag)
        if build is None:
            raise Malformed(f"{where}: unknown expression node {tag[:40]!r}")
        if tag == "BlockMatrix":
            if len(args) != 1:
                raise Malformed(f"{where}: BlockMatrix takes one list of rows")
            rows = [
                [self(b, where, depth + 1) for b in array(r, where)] for r in array(args[0], where)
            ]
            parts: list[Any] = [rows]
        else:
            parts = [self(a, where, depth + 1) for a in args]
        try:
            return build(parts)
        except Malformed:
            raise
        except Exception as exc:  # SymPy's shape and type errors: an ill-formed tree
            raise Malformed(f"{where}: ill-formed {tag}: {type(exc).__name__}: {exc}") from exc


def _rational(ex: Expressions, value: Json, where: str) -> sp.Basic:
    q = exact_fraction(value, where)
    assert q is not None
    return sp.Rational(q.numerator, q.denominator)


def _symbol(ex: Expressions, value: Json, where: str) -> sp.Basic:
    name = string(value, where)
    if name not in ex.scalars:
        raise Malformed(f"{where}: unknown scalar {name[:40]!r}")
    return ex.scalars[name]


def _matrix_symbol(ex: Expressions, value: Json, where: str) -> sp.Basic:
    name = string(value, where)
    if name not in ex.matrices:
        raise Malformed(f"{where}: unknown object {name[:40]!r}")
    return ex.matrices[name]


_LEAVES: dict[str, Callable[[Expressions, Json, str], sp.Basic]] = {
    "Rational": _rational,
    "Symbol": _symbol,
    "MatrixSymbol": _matrix_symbol,
}


def _scalars(parts: list[Any]) -> list[sp.Expr]:
    if not parts or any(not isinstance(p, sp.Expr) or isinstance(p, MatrixExpr) for p in parts):
        raise Malformed("a scalar operation needs scalar operands")
    return parts


def _matrices(parts: list[Any], at_least: int = 1) -> list[Any]:
    if len(parts) < at_least or not any(isinstance(p, MatrixExpr) for p in parts):
        raise Malformed("a matrix operation needs a matrix operand")
    return parts


def _one_matrix(parts: list[Any]) -> MatrixExpr:
    if len(parts) != 1 or not isinstance(parts[0], MatrixExpr):
        raise Malformed("expects one matrix")
    return parts[0]


def _power(parts: list[Any]) -> tuple[Any, sp.Integer]:
    if len(parts) != 2 or not isinstance(parts[1], sp.Integer):
        raise Malformed("a power needs an integer exponent")
    return parts[0], parts[1]


def _dimension(parts: list[Any]) -> list[Any]:
    ok = all(
        isinstance(p, sp.Expr)
        and not isinstance(p, MatrixExpr)
        and p.free_symbols <= {n}
        and p.is_integer
        and p.is_positive
        for p in parts
    )
    if not parts or not ok:
        raise Malformed("a dimension is a positive integer expression in n")
    return parts


def _pow(parts: list[Any]) -> sp.Basic:
    if len(parts) != 2:
        raise Malformed("Pow takes a base and an exponent")
    base, exp = _scalars(parts)
    return sp.Pow(base, exp)


def _matpow(parts: list[Any]) -> sp.Basic:
    base, exp = _power(parts)
    return sp.MatPow(_one_matrix([base]), exp)


_BUILD: dict[str, Callable[[list[Any]], sp.Basic]] = {
    "Add": lambda p: sp.Add(*_scalars(p)),
    "Mul": lambda p: sp.Mul(*_scalars(p)),
    "Pow": _pow,
    "MatAdd": lambda p: sp.MatAdd(*_matrices(p)),
    "MatMul": lambda p: sp.MatMul(*_matrices(p)),
    "MatPow": _matpow,
    "Transpose": lambda p: sp.Transpose(_one_matrix(p)),
    "Inverse": lambda p: sp.Inverse(_one_matrix(p)),
    "Identity": lambda p: sp.Identity(*_dimension(p)[:1]) if len(p) == 1 else _no(),
    "ZeroMatrix": lambda p: sp.ZeroMatrix(*_dimension(p)) if len(p) == 2 else _no(),
    "BlockMatrix": lambda p: sp.BlockMatrix(
        [[_one_matrix([b]) for b in row] for row in p[0]] if p[0] and all(p[0]) else _no()
    ),
}


def _no() -> Any:
    raise Malformed("wrong number of operands")
