"""Declared matrix expressions evaluated exactly at a step's counterexample.

A derivation can ask its report to evaluate a matrix (a hypothesis, a rule) at the exact
values of a refuted step's counterexample (``declare_report(witness_checks=[...])``): e.g.
whether the counterexample of one theorem's step violates a hypothesis of another, or
whether the values are the ones a declared rule produces. Expressions are data, parsed by
Python's parser into a small exact language (numbers, declared names, ``+ - * /``,
``.T`` and ``nsq(v)`` = v^T v); nothing is executed. Values are exact rationals (SymPy).
"""

from __future__ import annotations

import ast
from collections.abc import Mapping
from typing import Any

import sympy as sp

from vimcert.errors import ReportInputError

__all__ = ["evaluate", "least_eigenvalue", "witness_facts"]


def _value(raw: Any) -> sp.Matrix:
    if isinstance(raw, list):
        rows = raw if raw and isinstance(raw[0], list) else [[v] for v in raw]
        return sp.Matrix([[sp.Rational(str(v)) for v in row] for row in rows])
    return sp.Matrix([[sp.Rational(str(raw))]])


def evaluate(text: str, values: Mapping[str, Any]) -> sp.Matrix:
    """The exact value of ``text`` with ``values`` (a counterexample's) for its names.

    Raises
    ------
    ReportInputError
        On anything outside the language, or a name the counterexample does not give.
    """
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ReportInputError(f"report entry 'witness_checks': cannot read {text!r}") from exc
    env = {k: _value(v) for k, v in values.items()}

    def scalar(m: sp.Matrix) -> sp.Expr | sp.Matrix:
        return m[0, 0] if m.shape == (1, 1) else m

    def go(node: ast.AST) -> Any:
        if isinstance(node, ast.Expression):
            return go(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            return sp.Rational(str(node.value))
        if isinstance(node, ast.Name):
            if node.id not in env:
                raise ReportInputError(
                    f"report entry 'witness_checks': {node.id!r} not in the values"
                )
            return scalar(env[node.id])
        if isinstance(node, ast.Attribute) and node.attr == "T":
            inner = go(node.value)
            return inner.T if isinstance(inner, sp.MatrixBase) else inner
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id == "nsq"
            and len(node.args) == 1
        ):
            v = go(node.args[0])
            v = v if isinstance(v, sp.MatrixBase) else sp.Matrix([[v]])
            return (v.T * v)[0, 0]
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -go(node.operand)
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub | ast.Mult):
            left, right = go(node.left), go(node.right)
            if isinstance(node.op, ast.Add):
                return left + right
            if isinstance(node.op, ast.Sub):
                return left - right
            return left * right
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
            left, right = go(node.left), go(node.right)
            if isinstance(right, sp.MatrixBase) or right == 0:
                raise ReportInputError(f"report entry 'witness_checks': bad division in {text!r}")
            return left / right
        raise ReportInputError(
            f"report entry 'witness_checks': {text!r} is not a matrix expression"
        )

    out = go(tree)
    return out if isinstance(out, sp.MatrixBase) else sp.Matrix([[out]])


def least_eigenvalue(m: sp.Matrix) -> sp.Expr:
    """The least eigenvalue of the symmetric part of ``m`` (exact)."""
    sym = (m + m.T) / 2
    return min(sym.eigenvals(), key=lambda e: float(e))


def witness_facts(entry: Mapping[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """The declared check at a counterexample: the hypothesis matrix's least eigenvalue, and
    whether the declared rule gives the counterexample's own values.

    Returns
    -------
    dict
        ``{"label", "matrix", "least_eigenvalue", "holds", "rule": {name: bool}}``; exact
        values as strings.
    """
    matrix = evaluate(str(entry["matrix"]), values)
    least = least_eigenvalue(matrix)
    rule = {
        str(name): bool(evaluate(str(expr), values) == _value(values[name]))
        for name, expr in (entry.get("rule") or {}).items()
        if name in values
    }
    return {
        "label": str(entry.get("label", entry["matrix"])),
        "matrix": str(entry["matrix"]),
        "least_eigenvalue": str(least),
        "holds": bool(least >= 0),
        "rule": rule,
    }
