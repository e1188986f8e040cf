"""A derivation as plain data: the versioned JSON document the kernel checks.

A derivation module runs in a child process (:mod:`vimcert.proof.isolation`) whose only
output is this document; the checking process rebuilds the derivation from it with
:mod:`vimcert.proof.decode` and never runs the module. Expressions are trees of lists
``[tag, child, ...]`` over a fixed set of SymPy classes, each recognised by its *exact*
type (a subclass of ``MatMul`` with SymPy's ``__module__`` is refused, not encoded as a
``MatMul``); numbers are exact strings. The encoder is not part of the trusted base: a
forged document is only another derivation, which the kernel checks like any other.

Examples
--------
>>> import sympy as sp
>>> from vimcert.proof import Derivation
>>> P = Derivation("demo"); x = P.vector("x"); K = P.matrix("K", pd=True)
>>> encode_expr(x.T * K * x / 2)
['MatMul', ['Rational', '1/2'], ['Transpose', ['MatrixSymbol', 'x']], ['MatrixSymbol', 'K'], ['MatrixSymbol', 'x']]
"""

from __future__ import annotations

import hashlib
import json
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import sympy as sp
from sympy.core import numbers

from vimcert.errors import DerivationError

if TYPE_CHECKING:
    from vimcert.proof.declarations import Derivation, Step, Theorem
    from vimcert.proof.kernel.declared import ScalarRange

__all__ = [
    "FORMAT",
    "VERSION",
    "Json",
    "canonical",
    "encode_derivation",
    "encode_expr",
    "sha256",
    "statement",
]

#: The document's ``format`` field and its version.
FORMAT = "vimcert-derivation"
VERSION = 1

Json = Any

#: Exact SymPy class -> tag of its node; a node of any other class is refused.
_NODES: dict[type, str] = {
    sp.Add: "Add",
    sp.Mul: "Mul",
    sp.Pow: "Pow",
    sp.MatAdd: "MatAdd",
    sp.MatMul: "MatMul",
    sp.MatPow: "MatPow",
    sp.Transpose: "Transpose",
    sp.Inverse: "Inverse",
    sp.Identity: "Identity",
    sp.ZeroMatrix: "ZeroMatrix",
    sp.BlockMatrix: "BlockMatrix",
}

_NUMBERS = (
    numbers.Integer,
    numbers.Rational,
    numbers.One,
    numbers.Zero,
    numbers.NegativeOne,
    numbers.Half,
)


def encode_expr(expr: object, where: str = "expression", source: str = "derivation") -> Json:
    """The tree of ``expr``; :class:`DerivationError` on a class outside the format."""
    kind = type(expr)
    if kind in _NUMBERS:
        assert isinstance(expr, sp.Rational)
        return ["Rational", str(Fraction(int(expr.p), int(expr.q)))]
    if isinstance(expr, sp.Symbol) and kind is sp.Symbol:
        return ["Symbol", expr.name]
    if isinstance(expr, sp.MatrixSymbol) and kind is sp.MatrixSymbol:
        return ["MatrixSymbol", expr.name]
    tag = _NODES.get(kind)
    if tag is None:
        if isinstance(expr, sp.Float):
            raise DerivationError(
                source, f"{where}: the floating-point number {expr} is not exact; use Rational"
            )
        base = next((c for c in (*_NODES, sp.Symbol, sp.MatrixSymbol) if isinstance(expr, c)), None)
        if base is not None:
            name = f"{kind.__qualname__}, a subclass of SymPy's {base.__name__},"
        elif isinstance(expr, sp.Basic):
            name = kind.__name__
        else:
            name = f"a Python {kind.__name__}"
        raise DerivationError(
            source, f"{where}: {name} is not a construct a derivation may use ({_allowed()})"
        )
    assert isinstance(expr, sp.Basic)
    if tag == "BlockMatrix":
        assert isinstance(expr, sp.BlockMatrix)
        rows = expr.blocks.tolist()
        return [tag, [[encode_expr(b, where, source) for b in row] for row in rows]]
    if tag == "Inverse":
        if expr.args[1] != -1:
            raise DerivationError(source, f"{where}: an Inverse with exponent {expr.args[1]}")
        return [tag, encode_expr(expr.args[0], where, source)]
    return [tag, *(encode_expr(a, where, source) for a in expr.args)]


def _allowed() -> str:
    return "allowed: " + ", ".join(["numbers", "Symbol", "MatrixSymbol", *_NODES.values()])


def _range(name: str, r: ScalarRange) -> Json:
    return {
        "name": name,
        "lo": None if r.lo is None else str(r.lo),
        "hi": None if r.hi is None else str(r.hi),
        "lo_closed": bool(r.lo_closed),
        "hi_closed": bool(r.hi_closed),
    }


def _name(sym: object, source: str, where: str) -> str:
    name = getattr(sym, "name", None)
    if not isinstance(name, str):
        raise DerivationError(source, f"{where}: {sym!r} is not a declared symbol")
    return name


def _step(step: Step, source: str) -> Json:
    where = f"step {step.id}"
    hint = None
    if step.hint is not None:
        terms = []
        for i, t in enumerate(getattr(step.hint, "terms", ()), 1):
            w = f"{where}: certificate term {i}"
            terms.append(
                {
                    "coeff": encode_expr(t.coeff, w, source),
                    "w": encode_expr(t.w, w, source),
                    "M": None if t.M is None else encode_expr(t.M, w, source),
                    "psd_by": [
                        [encode_expr(c, w, source), encode_expr(N, w, source)] for c, N in t.psd_by
                    ],
                }
            )
        hint = {"terms": terms, "note": step.hint.note}
    return {
        "id": step.id,
        "relation": step.relation,
        "expr": encode_expr(step.expr, where, source),
        "ref": step.ref,
        "uses": list(step.uses),
        "hint": hint,
        "note": step.note,
        "label": step.label,
    }


def _theorem(t: Theorem, source: str) -> Json:
    where = f"theorem {t.id}"
    return {
        "id": t.id,
        "title": t.title,
        "constant": [_name(s, source, where) for s in t.derivation.objects if s in t.constant],
        "assumptions": [
            {
                "expr": encode_expr(a.expr, f"{where}: assumption", source),
                "strict": a.strict,
                "label": a.label,
            }
            for a in t.assumptions
        ],
        "dynamics": [
            [
                encode_expr(lhs, f"{where}: dynamics", source),
                encode_expr(rhs, f"{where}: dynamics", source),
            ]
            for lhs, rhs in t.dynamics_eqs
        ],
        "ranges": [_range(_name(s, source, where), r) for s, r in t.ranges.items()],
        "steps": [_step(s, source) for s in t.steps],
        "conclusion": t.conclusion,
    }


def encode_derivation(derivation: Derivation) -> Json:
    """The document of ``derivation`` (plain JSON data, :data:`FORMAT` version 1).

    Examples
    --------
    >>> from vimcert.proof import Derivation
    >>> P = Derivation("demo"); x = P.vector("x")
    >>> T = P.theorem("t"); T.start("a", x.T * x)
    >>> doc = encode_derivation(P)
    >>> doc["format"], doc["version"], doc["theorems"][0]["steps"][0]["expr"][0]
    ('vimcert-derivation', 1, 'MatMul')
    """
    source = derivation.name
    objects = []
    for sym, info in derivation.objects.items():
        objects.append(
            {
                "name": _name(sym, source, "object"),
                "kind": info.kind,
                "symmetric": info.symmetric,
                "definite": info.definite,
                "derivative": None
                if info.derivative is None
                else _name(info.derivative, source, "object"),
                "constant": info.constant,
                "nonzero": info.nonzero,
                "tex": info.tex,
            }
        )
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": derivation.name,
        "title": derivation.title,
        "objects": objects,
        "scalars": [_range(_name(s, source, "scalar"), r) for s, r in derivation.scalars.items()],
        "norms": [
            {"name": _name(s, source, "norm"), "vector": _name(v, source, "norm")}
            for s, v in derivation.norms.items()
        ],
        "tex": dict(derivation.tex),
        "theorems": [_theorem(t, source) for t in derivation.theorems],
        "report": derivation.report_spec,
    }


def canonical(value: Json) -> bytes:
    """The canonical bytes of a JSON value (sorted keys, no spaces, UTF-8): what is hashed."""
    return json.dumps(
        value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False
    ).encode("utf-8")


def sha256(value: Json) -> str:
    """The hex SHA-256 of :func:`canonical` ``value``."""
    return hashlib.sha256(canonical(value)).hexdigest()


def statement(document: Json, step_id: str) -> Json:
    """What a step claims, from a document: its sides, relation and the theorem's scope
    (assumptions, scalar ranges, dynamics, objects held constant) and the declarations.

    The reference side is the expression of the step it relates to (``ref``, else the
    previous step of its theorem). :class:`KeyError` when there is no such step.
    """
    steps = {s["id"]: s for t in document["theorems"] for s in t["steps"]}
    for t in document["theorems"]:
        for i, s in enumerate(t["steps"]):
            if s["id"] != step_id or s["relation"] is None:
                continue
            ref = s["ref"] if s["ref"] is not None else t["steps"][i - 1]["id"]
            return {
                "step": step_id,
                "theorem": t["id"],
                "lhs": steps[ref]["expr"],
                "relation": s["relation"],
                "rhs": s["expr"],
                "uses": s["uses"],
                "assumptions": t["assumptions"],
                "ranges": t["ranges"],
                "dynamics": t["dynamics"],
                "constant": t["constant"],
                "objects": document["objects"],
                "scalars": document["scalars"],
                "norms": document["norms"],
            }
    raise KeyError(step_id)
