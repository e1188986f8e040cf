"""Rebuild a derivation from its document, with an allow-list only (trusted base).

The checking process never runs a derivation module: it reads the document the module's
child process produced (:mod:`vimcert.proof.document`), or a saved one, and rebuilds fresh
SymPy objects and a fresh :class:`~vimcert.proof.declarations.Derivation` from it. Nothing
in the document is evaluated as code: JSON is parsed with limits (size, nesting), every
record must have exactly its keys, every expression node one of the allowed tags, every
symbol a declared one, every number an exact decimal string. Whatever passes is then
re-checked as the declaring methods would (:func:`~vimcert.proof.revalidate.revalidate`).
Any failure is one :class:`~vimcert.errors.DerivationError` line.

Examples
--------
>>> from vimcert.proof import Derivation
>>> from vimcert.proof.document import encode_derivation
>>> P = Derivation("demo"); x = P.vector("x"); T = P.theorem("t")
>>> T.start("a", x.T * x); T.step("b", "=", 2 * x.T * x / 2)
>>> d = decode_document(encode_derivation(P), "demo")
>>> d.theorems[0].steps[1].expr == P.theorems[0].steps[1].expr
True
>>> decode_document({"format": "vimcert-derivation", "version": 2}, "demo")
Traceback (most recent call last):
...
vimcert.errors.DerivationError: derivation demo: unsupported document version 2 (this vimcert reads version 1)
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.errors import DerivationError
from vimcert.proof.declarations import Derivation, Step, Theorem
from vimcert.proof.facts import Definite, Square, SumOfSquares
from vimcert.proof.kernel.declared import MatrixInfo, ScalarRange
from vimcert.proof.kernel.symbols import n
from vimcert.proof.revalidate import revalidate
from vimcert.proof.wellformed import MAX_BITS, check_name

__all__ = ["MAX_BYTES", "MAX_DEPTH", "decode_document", "parse_document"]

#: Largest document, in bytes.
MAX_BYTES = 16 * 1024 * 1024

#: Deepest nesting of an expression tree.
MAX_DEPTH = 200

_FORMAT, _VERSION = "vimcert-derivation", 1
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_NORM = re.compile(r"^\|([A-Za-z][A-Za-z0-9_]*)\|\^2$")
_DIGITS = MAX_BITS * 31 // 100 + 2  # decimal digits of a MAX_BITS-bit number, rounded up
_NUMBER = re.compile(rf"^-?[0-9]{{1,{_DIGITS}}}(/[0-9]{{1,{_DIGITS}}})?$")

Json = Any


class _Bad(Exception):
    """A malformed part of the document (turned into one DerivationError line)."""


def parse_document(data: bytes, source: str) -> Json:
    """The JSON value of a document's bytes; :class:`DerivationError` when it is not one.

    >>> parse_document(b"[1, 2]", "x")
    [1, 2]
    >>> parse_document(b"[NaN]", "x")
    Traceback (most recent call last):
    ...
    vimcert.errors.DerivationError: derivation x: not a derivation document: NaN is not JSON
    """
    if len(data) > MAX_BYTES:
        raise DerivationError(source, f"document larger than {MAX_BYTES} bytes")

    def constant(name: str) -> None:
        raise ValueError(f"{name} is not JSON")

    try:
        return json.loads(data.decode("utf-8"), parse_constant=constant)
    except RecursionError as exc:
        raise DerivationError(source, "not a derivation document: nested too deeply") from exc
    except (UnicodeDecodeError, ValueError) as exc:
        raise DerivationError(source, f"not a derivation document: {exc}") from exc


def _record(value: Json, keys: tuple[str, ...], where: str) -> dict[str, Json]:
    if type(value) is not dict:
        raise _Bad(f"{where}: expected an object, got {type(value).__name__}")
    extra = set(value) - set(keys)
    if extra:
        raise _Bad(f"{where}: unknown key {sorted(extra)[0]!r}")
    missing = [k for k in keys if k not in value]
    if missing:
        raise _Bad(f"{where}: missing key {missing[0]!r}")
    return value


def _str(value: Json, where: str, optional: bool = False) -> Any:
    if value is None and optional:
        return None
    if type(value) is not str:
        raise _Bad(f"{where}: expected a string")
    return value


def _bool(value: Json, where: str) -> bool:
    if type(value) is not bool:
        raise _Bad(f"{where}: expected true or false")
    return value


def _list(value: Json, where: str) -> list[Json]:
    if type(value) is not list:
        raise _Bad(f"{where}: expected a list")
    return value


def _name(value: Json, where: str) -> str:
    name = _str(value, where)
    if not _NAME.match(name):
        raise _Bad(f"{where}: invalid name {name!r}")
    check_name(name, where)
    return str(name)


def _fraction(value: Json, where: str) -> Fraction | None:
    if value is None:
        return None
    text = _str(value, where)
    if not _NUMBER.match(text):
        raise _Bad(f"{where}: {text[:40]!r} is not an exact number")
    q = Fraction(text)
    if max(abs(q.numerator), q.denominator).bit_length() > MAX_BITS:
        raise _Bad(f"{where}: a number over {MAX_BITS} bits")
    return q


class _Expressions:
    """Expression trees over the declared symbols."""

    def __init__(self, matrices: dict[str, sp.MatrixSymbol], scalars: dict[str, sp.Symbol]):
        self.matrices = matrices
        self.scalars = scalars
        self.nodes = 0

    def __call__(self, tree: Json, where: str, depth: int = 0) -> sp.Basic:
        if depth > MAX_DEPTH:
            raise _Bad(f"{where}: expression nested deeper than {MAX_DEPTH}")
        self.nodes += 1
        if self.nodes > 2_000_000:
            raise _Bad(f"{where}: document has too many expression nodes")
        if type(tree) is not list or not tree or type(tree[0]) is not str:
            raise _Bad(f"{where}: an expression must be a list [tag, ...]")
        tag, args = tree[0], tree[1:]
        leaf = _LEAVES.get(tag)
        if leaf is not None:
            if len(args) != 1:
                raise _Bad(f"{where}: {tag} takes one value")
            return leaf(self, args[0], where)
        build = _BUILD.get(tag)
        if build is None:
            raise _Bad(f"{where}: unknown expression node {tag[:40]!r}")
        if tag == "BlockMatrix":
            if len(args) != 1:
                raise _Bad(f"{where}: BlockMatrix takes one list of rows")
            rows = [
                [self(b, where, depth + 1) for b in _list(r, where)] for r in _list(args[0], where)
            ]
            parts: list[Any] = [rows]
        else:
            parts = [self(a, where, depth + 1) for a in args]
        try:
            return build(parts)
        except _Bad:
            raise
        except Exception as exc:  # SymPy's shape and type errors: an ill-formed tree
            raise _Bad(f"{where}: ill-formed {tag}: {type(exc).__name__}: {exc}") from exc


def _rational(ex: _Expressions, value: Json, where: str) -> sp.Basic:
    q = _fraction(value, where)
    assert q is not None
    return sp.Rational(q.numerator, q.denominator)


def _symbol(ex: _Expressions, value: Json, where: str) -> sp.Basic:
    name = _str(value, where)
    if name not in ex.scalars:
        raise _Bad(f"{where}: unknown scalar {name[:40]!r}")
    return ex.scalars[name]


def _matrix_symbol(ex: _Expressions, value: Json, where: str) -> sp.Basic:
    name = _str(value, where)
    if name not in ex.matrices:
        raise _Bad(f"{where}: unknown object {name[:40]!r}")
    return ex.matrices[name]


_LEAVES: dict[str, Callable[[_Expressions, Json, str], sp.Basic]] = {
    "Rational": _rational,
    "Symbol": _symbol,
    "MatrixSymbol": _matrix_symbol,
}


def _scalars(parts: list[Any]) -> list[sp.Expr]:
    if not parts or any(not isinstance(p, sp.Expr) or isinstance(p, MatrixExpr) for p in parts):
        raise _Bad("a scalar operation needs scalar operands")
    return parts


def _matrices(parts: list[Any], at_least: int = 1) -> list[Any]:
    if len(parts) < at_least or not any(isinstance(p, MatrixExpr) for p in parts):
        raise _Bad("a matrix operation needs a matrix operand")
    return parts


def _one_matrix(parts: list[Any]) -> MatrixExpr:
    if len(parts) != 1 or not isinstance(parts[0], MatrixExpr):
        raise _Bad("expects one matrix")
    return parts[0]


def _power(parts: list[Any]) -> tuple[Any, sp.Integer]:
    if len(parts) != 2 or not isinstance(parts[1], sp.Integer):
        raise _Bad("a power needs an integer exponent")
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
        raise _Bad("a dimension is a positive integer expression in n")
    return parts


def _pow(parts: list[Any]) -> sp.Basic:
    if len(parts) != 2:
        raise _Bad("Pow takes a base and an exponent")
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
    raise _Bad("wrong number of operands")


def _range(value: Json, where: str) -> tuple[str, ScalarRange]:
    r = _record(value, ("name", "lo", "hi", "lo_closed", "hi_closed"), where)
    rng = ScalarRange(
        _fraction(r["lo"], where),
        _fraction(r["hi"], where),
        _bool(r["lo_closed"], where),
        _bool(r["hi_closed"], where),
    )
    return _str(r["name"], where), rng


_DOC_KEYS: tuple[str, ...] = ("format", "version", "name", "title", "objects", "scalars")
_DOC_KEYS += ("norms", "tex", "theorems", "report")
_OBJECT_KEYS: tuple[str, ...] = ("name", "kind", "symmetric", "definite", "derivative")
_OBJECT_KEYS += ("constant", "nonzero", "tex")
_THEOREM_KEYS: tuple[str, ...] = ("id", "title", "constant", "assumptions", "dynamics")
_THEOREM_KEYS += ("ranges", "steps", "conclusion")
_STEP_KEYS = ("id", "relation", "expr", "ref", "uses", "hint", "note", "label")


def decode_document(document: Json, source: str) -> Derivation:
    """A fresh :class:`Derivation` from a document; :class:`DerivationError` when it is not
    a well-formed one."""
    try:
        if type(document) is not dict or document.get("format") != _FORMAT:
            raise _Bad("not a vimcert derivation document (format 'vimcert-derivation')")
        if document.get("version") != _VERSION:
            raise DerivationError(
                source,
                f"unsupported document version {str(document.get('version'))[:20]} "
                f"(this vimcert reads version {_VERSION})",
            )
        derivation = _decode(_record(document, _DOC_KEYS, "document"))
    except _Bad as exc:
        raise DerivationError(source, f"bad derivation document: {exc}") from exc
    except RecursionError as exc:
        raise DerivationError(source, "bad derivation document: nested too deeply") from exc
    revalidate(derivation)
    _check_shapes(derivation)
    return derivation


def _decode(doc: dict[str, Json]) -> Derivation:
    d = Derivation(_str(doc["name"], "name"), _str(doc["title"], "title"))
    matrices: dict[str, sp.MatrixSymbol] = {}
    derivatives: dict[str, str] = {}
    for i, value in enumerate(_list(doc["objects"], "objects")):
        o = _record(value, _OBJECT_KEYS, f"object {i + 1}")
        name = _name(o["name"], f"object {i + 1}")
        kind = _str(o["kind"], f"object {name}")
        if kind not in ("vector", "matrix") or name in matrices:
            raise _Bad(f"object {name}: kind {kind!r} or a second declaration")
        sym = sp.MatrixSymbol(name, n, 1 if kind == "vector" else n)
        definite = _str(o["definite"], f"object {name}", optional=True)
        matrices[name] = sym
        d.objects[sym] = MatrixInfo(
            sym,
            kind,
            _bool(o["symmetric"], f"object {name}"),
            definite,
            None,
            _bool(o["constant"], f"object {name}"),
            _bool(o["nonzero"], f"object {name}"),
            _str(o["tex"], f"object {name}"),
        )
        derivative = _str(o["derivative"], f"object {name}", optional=True)
        if derivative is not None:
            derivatives[name] = derivative
    for name, der in derivatives.items():
        if der not in matrices:
            raise _Bad(f"object {name}: derivative {der[:40]!r} is not declared")
        d.objects[matrices[name]].derivative = matrices[der]
    scalars: dict[str, sp.Symbol] = {"n": n}
    for i, value in enumerate(_list(doc["scalars"], "scalars")):
        name, rng = _range(value, f"scalar {i + 1}")
        name = _name(name, f"scalar {i + 1}")
        if name in scalars or name in matrices:
            raise _Bad(f"scalar {name}: declared twice")
        s = sp.Symbol(name, real=True)
        scalars[name] = s
        d.scalars[s] = rng
    for i, value in enumerate(_list(doc["norms"], "norms")):
        nr = _record(value, ("name", "vector"), f"norm {i + 1}")
        vec = _str(nr["vector"], f"norm {i + 1}")
        name = _str(nr["name"], f"norm {i + 1}")
        m = _NORM.match(name)
        if m is None or m.group(1) != vec or vec not in matrices or name in scalars:
            raise _Bad(f"norm {name[:40]!r} of {vec[:40]!r}")
        s = sp.Symbol(name, positive=True)
        scalars[name] = s
        d.norms[s] = matrices[vec]
    tex = doc["tex"]
    if type(tex) is not dict:
        raise _Bad("tex: expected an object")
    d.tex = {_str(k, "tex"): _str(v, f"tex of {k}") for k, v in tex.items()}
    expr = _Expressions(matrices, scalars)
    theorem_ids: set[str] = set()
    for i, value in enumerate(_list(doc["theorems"], "theorems")):
        t = _theorem(d, _record(value, _THEOREM_KEYS, f"theorem {i + 1}"), expr, matrices)
        if t.id in theorem_ids:
            raise _Bad(f"duplicate theorem id {t.id[:40]!r}")
        theorem_ids.add(t.id)
        d.theorems.append(t)
    report = doc["report"]
    if type(report) is not dict:
        raise _Bad("report: expected an object")
    _plain(report, "report", 0)
    d.report_spec = dict(report)
    return d


def _theorem(
    d: Derivation,
    r: dict[str, Json],
    expr: _Expressions,
    matrices: dict[str, sp.MatrixSymbol],
) -> Theorem:
    tid = _str(r["id"], "theorem id")
    where = f"theorem {tid}"
    constant = []
    for c in _list(r["constant"], f"{where}: constant"):
        name = _str(c, f"{where}: constant")
        if name not in matrices:
            raise _Bad(f"{where}: constant {name[:40]!r} is not declared")
        constant.append(matrices[name])
    t = Theorem(d, tid, _str(r["title"], f"{where}: title"), constant)
    for a in _list(r["assumptions"], f"{where}: assumptions"):
        a = _record(a, ("expr", "strict", "label"), f"{where}: assumption")
        t.assumptions.append(
            Definite(
                expr(a["expr"], f"{where}: assumption"),
                _bool(a["strict"], f"{where}: assumption"),
                _str(a["label"], f"{where}: assumption"),
            )
        )
    for pair in _list(r["dynamics"], f"{where}: dynamics"):
        pair = _list(pair, f"{where}: dynamics")
        if len(pair) != 2:
            raise _Bad(f"{where}: dynamics: expected [lhs, rhs]")
        t.dynamics_eqs.append(
            (expr(pair[0], f"{where}: dynamics"), expr(pair[1], f"{where}: dynamics"))
        )
    for value in _list(r["ranges"], f"{where}: ranges"):
        name, rng = _range(value, f"{where}: range")
        sym = expr.scalars.get(name)
        if sym is None or sym not in d.scalars or sym in t.ranges:
            raise _Bad(f"{where}: range of {name[:40]!r}")
        t.ranges[sym] = rng
    for value in _list(r["steps"], f"{where}: steps"):
        t.steps.append(_step(_record(value, _STEP_KEYS, f"{where}: step"), expr))
    t.conclusion = _str(r["conclusion"], f"{where}: conclusion")
    return t


def _step(s: dict[str, Json], expr: _Expressions) -> Step:
    sid = _str(s["id"], "step id")
    where = f"step {sid}"
    hint = None
    if s["hint"] is not None:
        h = _record(s["hint"], ("terms", "note"), f"{where}: hint")
        terms = []
        for j, term in enumerate(_list(h["terms"], f"{where}: hint"), 1):
            w = f"{where}: certificate term {j}"
            tr = _record(term, ("coeff", "w", "M", "psd_by"), w)
            psd_by = []
            for pair in _list(tr["psd_by"], w):
                pair = _list(pair, w)
                if len(pair) != 2:
                    raise _Bad(f"{w}: psd_by: expected [coefficient, matrix]")
                psd_by.append((expr(pair[0], w), expr(pair[1], w)))
            M = None if tr["M"] is None else expr(tr["M"], w)
            terms.append(Square(expr(tr["coeff"], w), expr(tr["w"], w), M, tuple(psd_by)))
        hint = SumOfSquares(tuple(terms), _str(h["note"], f"{where}: hint"))
    return Step(
        sid,
        _str(s["relation"], f"{where}: relation", optional=True),
        expr(s["expr"], where),
        _str(s["ref"], f"{where}: ref", optional=True),
        tuple(_str(u, f"{where}: uses") for u in _list(s["uses"], f"{where}: uses")),
        hint,
        _str(s["note"], f"{where}: note"),
        _str(s["label"], f"{where}: label"),
    )


def _plain(value: Json, where: str, depth: int) -> None:
    if depth > 8:
        raise _Bad(f"{where}: nested too deeply")
    if value is None or type(value) in (bool, str, int):
        return
    if type(value) is float:
        if not math.isfinite(value):
            raise _Bad(f"{where}: not a finite number")
        return
    if type(value) is list:
        for item in value:
            _plain(item, where, depth + 1)
        return
    if type(value) is dict:
        for item in value.values():
            _plain(item, where, depth + 1)
        return
    raise _Bad(f"{where}: not plain data")


def _check_shapes(d: Derivation) -> None:
    """What the declaring methods check beyond :func:`revalidate`: square assumptions,
    dynamics of one shape, certificate terms of matching sizes, step sides defined."""
    for t in d.theorems:
        for a in t.assumptions:
            shape = getattr(a.expr, "shape", None)
            if not isinstance(a.expr, MatrixExpr) or shape is None or shape[0] != shape[1]:
                raise DerivationError(d.name, f"theorem {t.id}: assumption {a.text()} not square")
        for lhs, rhs in t.dynamics_eqs:
            if not isinstance(lhs, MatrixExpr) or not isinstance(rhs, MatrixExpr):
                raise DerivationError(d.name, f"theorem {t.id}: dynamics must be matrices")
            if lhs.shape != rhs.shape:
                raise DerivationError(d.name, f"theorem {t.id}: dynamics sides differ in shape")
        for s in t.steps:
            for term in s.hint.terms if s.hint is not None else ():
                w_shape = getattr(term.w, "shape", None)
                if not isinstance(term.w, MatrixExpr) or w_shape is None or w_shape[1] != 1:
                    raise DerivationError(d.name, f"step {s.id}: certificate w is not a vector")
                for part in (term.M, *(N for _, N in term.psd_by)):
                    if part is not None and (
                        not isinstance(part, MatrixExpr) or part.shape != (w_shape[0],) * 2
                    ):
                        raise DerivationError(
                            d.name, f"step {s.id}: certificate M has the wrong size"
                        )
                for c in (term.coeff, *(c for c, _ in term.psd_by)):
                    if isinstance(c, MatrixExpr):
                        raise DerivationError(
                            d.name, f"step {s.id}: certificate coefficient is a matrix"
                        )
