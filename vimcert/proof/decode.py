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
from typing import Any

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.errors import DerivationError
from vimcert.proof.declarations import Derivation, Step, Theorem
from vimcert.proof.decode_values import (
    Expressions,
    Malformed,
    array,
    boolean,
    declared_name,
    exact_fraction,
    record,
    string,
)
from vimcert.proof.facts import Definite, Square, SumOfSquares
from vimcert.proof.kernel.declared import MatrixInfo, ScalarRange
from vimcert.proof.kernel.symbols import n
from vimcert.proof.revalidate import revalidate

__all__ = ["MAX_BYTES", "decode_document", "parse_document"]

#: Largest document, in bytes.
MAX_BYTES = 16 * 1024 * 1024


_FORMAT, _VERSION = "vimcert-derivation", 1
_NORM = re.compile(r"^\|([A-Za-z][A-Za-z0-9_]*)\|\^2$")

Json = Any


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


def _range(value: Json, where: str) -> tuple[str, ScalarRange]:
    r = record(value, ("name", "lo", "hi", "lo_closed", "hi_closed"), where)
    rng = ScalarRange(
        exact_fraction(r["lo"], where),
        exact_fraction(r["hi"], where),
        boolean(r["lo_closed"], where),
        boolean(r["hi_closed"], where),
    )
    return string(r["name"], where), rng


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
            raise Malformed("not a vimcert derivation document (format 'vimcert-derivation')")
        if document.get("version") != _VERSION:
            raise DerivationError(
                source,
                f"unsupported document version {str(document.get('version'))[:20]} "
                f"(this vimcert reads version {_VERSION})",
            )
        derivation = _decode(record(document, _DOC_KEYS, "document"))
    except Malformed as exc:
        raise DerivationError(source, f"bad derivation document: {exc}") from exc
    except RecursionError as exc:
        raise DerivationError(source, "bad derivation document: nested too deeply") from exc
    revalidate(derivation)
    _check_shapes(derivation)
    return derivation


def _decode(doc: dict[str, Json]) -> Derivation:
    d = Derivation(string(doc["name"], "name"), string(doc["title"], "title"))
    matrices: dict[str, sp.MatrixSymbol] = {}
    derivatives: dict[str, str] = {}
    for i, value in enumerate(array(doc["objects"], "objects")):
        o = record(value, _OBJECT_KEYS, f"object {i + 1}")
        name = declared_name(o["name"], f"object {i + 1}")
        kind = string(o["kind"], f"object {name}")
        if kind not in ("vector", "matrix") or name in matrices:
            raise Malformed(f"object {name}: kind {kind!r} or a second declaration")
        sym = sp.MatrixSymbol(name, n, 1 if kind == "vector" else n)
        definite = string(o["definite"], f"object {name}", optional=True)
        matrices[name] = sym
        d.objects[sym] = MatrixInfo(
            sym,
            kind,
            boolean(o["symmetric"], f"object {name}"),
            definite,
            None,
            boolean(o["constant"], f"object {name}"),
            boolean(o["nonzero"], f"object {name}"),
            string(o["tex"], f"object {name}"),
        )
        derivative = string(o["derivative"], f"object {name}", optional=True)
        if derivative is not None:
            derivatives[name] = derivative
    for name, der in derivatives.items():
        if der not in matrices:
            raise Malformed(f"object {name}: derivative {der[:40]!r} is not declared")
        d.objects[matrices[name]].derivative = matrices[der]
    scalars: dict[str, sp.Symbol] = {"n": n}
    for i, value in enumerate(array(doc["scalars"], "scalars")):
        name, rng = _range(value, f"scalar {i + 1}")
        name = declared_name(name, f"scalar {i + 1}")
        if name in scalars or name in matrices:
            raise Malformed(f"scalar {name}: declared twice")
        s = sp.Symbol(name, real=True)
        scalars[name] = s
        d.scalars[s] = rng
    for i, value in enumerate(array(doc["norms"], "norms")):
        nr = record(value, ("name", "vector"), f"norm {i + 1}")
        vec = string(nr["vector"], f"norm {i + 1}")
        name = string(nr["name"], f"norm {i + 1}")
        m = _NORM.match(name)
        if m is None or m.group(1) != vec or vec not in matrices or name in scalars:
            raise Malformed(f"norm {name[:40]!r} of {vec[:40]!r}")
        s = sp.Symbol(name, positive=True)
        scalars[name] = s
        d.norms[s] = matrices[vec]
    tex = doc["tex"]
    if type(tex) is not dict:
        raise Malformed("tex: expected an object")
    d.tex = {string(k, "tex"): string(v, f"tex of {k}") for k, v in tex.items()}
    expr = Expressions(matrices, scalars)
    theorem_ids: set[str] = set()
    for i, value in enumerate(array(doc["theorems"], "theorems")):
        t = _theorem(d, record(value, _THEOREM_KEYS, f"theorem {i + 1}"), expr, matrices)
        if t.id in theorem_ids:
            raise Malformed(f"duplicate theorem id {t.id[:40]!r}")
        theorem_ids.add(t.id)
        d.theorems.append(t)
    report = doc["report"]
    if type(report) is not dict:
        raise Malformed("report: expected an object")
    _plain(report, "report", 0)
    d.report_spec = dict(report)
    return d


def _theorem(
    d: Derivation,
    r: dict[str, Json],
    expr: Expressions,
    matrices: dict[str, sp.MatrixSymbol],
) -> Theorem:
    tid = string(r["id"], "theorem id")
    where = f"theorem {tid}"
    constant = []
    for c in array(r["constant"], f"{where}: constant"):
        name = string(c, f"{where}: constant")
        if name not in matrices:
            raise Malformed(f"{where}: constant {name[:40]!r} is not declared")
        constant.append(matrices[name])
    t = Theorem(d, tid, string(r["title"], f"{where}: title"), constant)
    for a in array(r["assumptions"], f"{where}: assumptions"):
        a = record(a, ("expr", "strict", "label"), f"{where}: assumption")
        t.assumptions.append(
            Definite(
                expr(a["expr"], f"{where}: assumption"),
                boolean(a["strict"], f"{where}: assumption"),
                string(a["label"], f"{where}: assumption"),
            )
        )
    for pair in array(r["dynamics"], f"{where}: dynamics"):
        pair = array(pair, f"{where}: dynamics")
        if len(pair) != 2:
            raise Malformed(f"{where}: dynamics: expected [lhs, rhs]")
        t.dynamics_eqs.append(
            (expr(pair[0], f"{where}: dynamics"), expr(pair[1], f"{where}: dynamics"))
        )
    for value in array(r["ranges"], f"{where}: ranges"):
        name, rng = _range(value, f"{where}: range")
        sym = expr.scalars.get(name)
        if sym is None or sym not in d.scalars or sym in t.ranges:
            raise Malformed(f"{where}: range of {name[:40]!r}")
        t.ranges[sym] = rng
    for value in array(r["steps"], f"{where}: steps"):
        t.steps.append(_step(record(value, _STEP_KEYS, f"{where}: step"), expr))
    t.conclusion = string(r["conclusion"], f"{where}: conclusion")
    return t


def _step(s: dict[str, Json], expr: Expressions) -> Step:
    sid = string(s["id"], "step id")
    where = f"step {sid}"
    hint = None
    if s["hint"] is not None:
        h = record(s["hint"], ("terms", "note"), f"{where}: hint")
        terms = []
        for j, term in enumerate(array(h["terms"], f"{where}: hint"), 1):
            w = f"{where}: certificate term {j}"
            tr = record(term, ("coeff", "w", "M", "psd_by"), w)
            psd_by = []
            for pair in array(tr["psd_by"], w):
                pair = array(pair, w)
                if len(pair) != 2:
                    raise Malformed(f"{w}: psd_by: expected [coefficient, matrix]")
                psd_by.append((expr(pair[0], w), expr(pair[1], w)))
            M = None if tr["M"] is None else expr(tr["M"], w)
            terms.append(Square(expr(tr["coeff"], w), expr(tr["w"], w), M, tuple(psd_by)))
        hint = SumOfSquares(tuple(terms), string(h["note"], f"{where}: hint"))
    return Step(
        sid,
        string(s["relation"], f"{where}: relation", optional=True),
        expr(s["expr"], where),
        string(s["ref"], f"{where}: ref", optional=True),
        tuple(string(u, f"{where}: uses") for u in array(s["uses"], f"{where}: uses")),
        hint,
        string(s["note"], f"{where}: note"),
        string(s["label"], f"{where}: label"),
    )


def _plain(value: Json, where: str, depth: int) -> None:
    if depth > 8:
        raise Malformed(f"{where}: nested too deeply")
    if value is None or type(value) in (bool, str, int):
        return
    if type(value) is float:
        if not math.isfinite(value):
            raise Malformed(f"{where}: not a finite number")
        return
    if type(value) is list:
        for item in value:
            _plain(item, where, depth + 1)
        return
    if type(value) is dict:
        for item in value.values():
            _plain(item, where, depth + 1)
        return
    raise Malformed(f"{where}: not plain data")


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
