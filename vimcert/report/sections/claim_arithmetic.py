"""The exact arithmetic of a printed claim: ``[tex, expression, value]`` in exact fractions.

A paper equation declared with ``"arithmetic"`` claims that numbers combine to a value; the
expression is read as data (numbers, + - * / and parentheses only, never code) and both
sides are compared as :class:`fractions.Fraction`.
"""

from __future__ import annotations

import ast
from fractions import Fraction
from typing import Any

from vimcert.report.model import (
    Block,
    Inline,
    Paragraph,
    Strong,
    Tex,
    Verdict,
)
from vimcert.report.paper import PaperEquation

__all__ = [
    "arithmetic_block",
    "arithmetic_verdict",
    "exact_value",
]


_ARITH_NODES = (
    ast.Expression,
    ast.BinOp,
    ast.UnaryOp,
    ast.Constant,
    ast.Add,
    ast.Sub,
    ast.Mult,
    ast.Div,
    ast.USub,
    ast.UAdd,
)


def exact_value(text: str) -> Fraction:
    """The exact value of an arithmetic expression of numbers, + - * / and parentheses.

    Raises
    ------
    ReportInputError
        On anything else (names, calls, powers): a declared claim is data, never code.
    """
    from vimcert.errors import ReportInputError

    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ReportInputError(f"report entry 'paper': not arithmetic: {text!r}") from exc
    for node in ast.walk(tree):
        if not isinstance(node, _ARITH_NODES) or (
            isinstance(node, ast.Constant) and not isinstance(node.value, int | float)
        ):
            raise ReportInputError(f"report entry 'paper': not arithmetic: {text!r}")

    def value(node: ast.AST) -> Fraction:
        if isinstance(node, ast.Expression):
            return value(node.body)
        if isinstance(node, ast.Constant):
            return Fraction(str(node.value))
        if isinstance(node, ast.UnaryOp):
            return -value(node.operand) if isinstance(node.op, ast.USub) else value(node.operand)
        assert isinstance(node, ast.BinOp)
        left, right = value(node.left), value(node.right)
        if isinstance(node.op, ast.Add):
            return left + right
        if isinstance(node.op, ast.Sub):
            return left - right
        if isinstance(node.op, ast.Mult):
            return left * right
        if right == 0:
            raise ReportInputError(f"report entry 'paper': division by zero in {text!r}")
        return left / right

    return value(tree)


def arithmetic_verdict(claims: Any) -> tuple[str, list[tuple[str, str, str]]]:
    """``verified`` when every ``[tex, expression, value]`` claim holds exactly, else ``refuted``."""
    rows = [(str(t), str(e), str(v)) for t, e, v in claims]
    ok = bool(rows) and all(exact_value(e) == exact_value(v) for _, e, v in rows)
    return ("verified" if ok else "refuted"), rows


def arithmetic_block(eq: PaperEquation) -> Block:
    """An equation's arithmetic claims and their exact verdict, as one paragraph."""
    verdict, rows = arithmetic_verdict(eq.arithmetic)
    parts: list[Inline] = [Strong("Arithmetic"), ": "]
    for i, (tex, _, _) in enumerate(rows):
        parts.extend(([" and "] if i else []) + [Tex(tex)])
    parts.extend([": ", Verdict(verdict), " (exact fractions)."])
    return Paragraph(tuple(parts))
