"""The kernel's evidence lines and counterexamples, typeset as mathematics.

The proof kernel writes its evidence in one line of plain text, with the expressions it
used in Python syntax (``x2dot = -H**(-1)*(D*x2 + K*x1)``, ``x2*d.T``). The report shows
those expressions typeset: :func:`evidence_parts` splits an evidence line into text and
:class:`~vimcert.report.model.Tex` parts, converting each expression through Python's own
parser (never by guessing at characters), and :func:`value_tex` typesets the exact values
of a counterexample.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

from vimcert.report.model import Inline, Tex

__all__ = ["evidence_parts", "expression_tex", "value_tex"]

_NORM_SQ = re.compile(r"\|(\w+)\|\^2")
#: Expressions inside the kernel's evidence lines, and how the line names them.
_EXPRESSIONS = re.compile(
    r"(dynamics used as |coefficient |substitution |identity: |the dynamics )"
    r"([^;]*?)(?=;| is | \(bij| \(valid| contradict|$)"
)
_FIXED = (
    ("|x2|^2", r"\|x_2\|^2"),
    ("x2^T x2", r"x_2^T x_2"),
    ("c w^T M w", r"c\, w^T M w"),
    ("c >= 0", r"c \geq 0"),
    ("M >= 0", r"M \succeq 0"),
    ("A^-1", r"A^{-1}"),
    ("x2 != 0", r"x_2 \neq 0"),
    ("A > 0", r"A \succ 0"),
)


def _name(name: str, names: Mapping[str, str]) -> str:
    if name in names:
        return names[name]
    match = re.fullmatch(r"([A-Za-z]+?)(\d+)(dot)?", name)
    if match:
        base, digits, dot = match.groups()
        core = rf"\dot{{{base}}}" if dot else base
        return f"{core}_{{{digits}}}"
    if name.endswith("dot") and len(name) > 3:
        return rf"\dot{{{name[:-3]}}}"
    if name in {"eps", "epsilon"}:
        return r"\varepsilon"
    if name in {"alpha", "mu", "zeta", "lambda", "kappa", "theta", "gamma", "delta"}:
        return "\\" + name
    return name


class _ToTex(ast.NodeVisitor):
    def __init__(self, names: Mapping[str, str]) -> None:
        self.names = names

    def tex(self, node: ast.AST) -> str:
        out = self.visit(node)
        return str(out)

    def _wrapped(self, node: ast.AST) -> str:
        body = self.tex(node)
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub):
            return rf"\left({body}\right)"
        return body

    def visit_Expression(self, node: ast.Expression) -> str:
        return self.tex(node.body)

    def visit_Name(self, node: ast.Name) -> str:
        return _name(node.id, self.names)

    def visit_Constant(self, node: ast.Constant) -> str:
        return str(node.value)

    def visit_Attribute(self, node: ast.Attribute) -> str:
        if node.attr == "T":
            return self._wrapped(node.value) + "^{T}"
        raise ValueError(node.attr)

    def visit_Call(self, node: ast.Call) -> str:
        if isinstance(node.func, ast.Name) and node.func.id == "_nsq" and len(node.args) == 1:
            return r"\|" + self.tex(node.args[0]) + r"\|^2"
        raise ValueError("call")

    def visit_UnaryOp(self, node: ast.UnaryOp) -> str:
        if isinstance(node.op, ast.USub):
            return "-" + self._wrapped(node.operand)
        raise ValueError("unary")

    def visit_BinOp(self, node: ast.BinOp) -> str:
        if isinstance(node.op, ast.Add):
            return f"{self.tex(node.left)} + {self.tex(node.right)}"
        if isinstance(node.op, ast.Sub):
            return f"{self.tex(node.left)} - {self._wrapped(node.right)}"
        if isinstance(node.op, ast.Mult):
            left, right = node.left, node.right
            if (
                isinstance(left, ast.BinOp)
                and isinstance(left.op, ast.Div)
                and isinstance(left.left, ast.Constant)
                and left.left.value == 1
            ):
                # 1/alpha*Hdot: the kernel's "(1/c) * M" reads best as M / c.
                return rf"\frac{{{self.tex(right)}}}{{{self.tex(left.right)}}}"
            return f"{self._wrapped(left)} {self._wrapped(right)}"
        if isinstance(node.op, ast.Div):
            return rf"\frac{{{self.tex(node.left)}}}{{{self.tex(node.right)}}}"
        if isinstance(node.op, ast.Pow):
            base = self.tex(node.left)
            if not isinstance(node.left, ast.Name):
                base = rf"\left({base}\right)"
            exponent = self.tex(node.right)
            return f"{base}^{{{exponent}}}"
        raise ValueError("operator")

    def generic_visit(self, node: ast.AST) -> str:
        raise ValueError(type(node).__name__)


def expression_tex(text: str, names: Mapping[str, str] | None = None) -> str | None:
    """LaTeX of one kernel expression in Python syntax, or None when it does not parse.

    ``|x|^2`` is the kernel's squared norm.

    Examples
    --------
    >>> expression_tex("-H**(-1)*(D*x2 + K*x1)")
    '-H^{-1} \\\\left(D x_{2} + K x_{1}\\\\right)'
    """
    source = _NORM_SQ.sub(r"_nsq(\1)", text.strip())
    source = re.sub(r"\^T\b", ".T", source)
    try:
        tree = ast.parse(source, mode="eval")
        return _ToTex(names or {}).tex(tree)
    except (SyntaxError, ValueError, RecursionError):
        return None


def _relation_tex(text: str, names: Mapping[str, str]) -> str | None:
    for op, tex in ((" >= ", r" \geq "), (" <= ", r" \leq "), (" = ", " = ")):
        if op in text:
            sides = [expression_tex(s, names) for s in text.split(op)]
            if any(s is None for s in sides):
                return None
            return tex.join(s for s in sides if s is not None)
    return expression_tex(text, names)


def _fixed_parts(text: str) -> list[Inline]:
    """Plain text with the kernel's fixed notations (``|x2|^2``, ``c w^T M w``) typeset."""
    pattern = "|".join(re.escape(a) for a, _ in _FIXED)
    parts: list[Inline] = []
    last = 0
    for match in re.finditer(pattern, text):
        if match.start() > last:
            parts.append(text[last : match.start()])
        parts.append(Tex(dict(_FIXED)[match.group(0)]))
        last = match.end()
    if last < len(text):
        parts.append(text[last:])
    return parts


#: The kernel's note on clearing an inverse: "X^-1 removed by the substitution d = (X) _w_d
#: (bijective since X > 0)", with X an expression (the inverse is of all of X, and _w_d is
#: the new variable w_d).
_INVERSE = re.compile(
    r"(?P<m>[^;]+?)\^-1 removed by the substitution (?P<v>\w+) = \((?P=m)\) w_(?P=v) "
    r"\(bijective since (?P=m) > 0\)"
)


def _inverse_parts(text: str, names: Mapping[str, str]) -> list[Inline] | None:
    match = _INVERSE.search(text)
    if match is None:
        return None
    m = expression_tex(match.group("m").strip(), names)
    if m is None:
        return None
    v = match.group("v")
    wrapped = m if re.fullmatch(r"\\?[A-Za-z]+", m) else rf"\left({m}\right)"
    return [
        *_plain_parts(text[: match.start()], names),
        Tex(rf"{wrapped}^{{-1}}"),
        " removed by the substitution ",
        Tex(rf"{v} = {wrapped} w_{{{v}}}"),
        " (bijective since the matrix is positive definite)",
        *_plain_parts(text[match.end() :], names),
    ]


def evidence_parts(text: str, names: Mapping[str, str] | None = None) -> tuple[Inline, ...]:
    """An evidence line as text and typeset expressions.

    Examples
    --------
    >>> parts = evidence_parts("dynamics used as d = D*x2 + H*x2dot")
    >>> parts[0], parts[1].tex
    ('dynamics used as ', 'd = D x_{2} + H \\\\dot{x}_{2}')
    """
    table = dict(names or {})
    # the kernel's name of a substituted variable (_w_d) and an empty "since" clause
    text = re.sub(r" _w_(\w+)", r" w_\1", text).replace(" (bijective since )", " (bijective)")
    parts = _inverse_parts(text, table)
    if parts is None:
        parts = _plain_parts(text, table)
    return tuple(p for p in parts if p != "")


#: A certificate term's coefficient as the kernel lists it: "; c/(2*eps**2 + 2) >= 0, M: ...".
_COEFFICIENT = re.compile(r"(?:(?<=; )|(?<=^))([^;]+? >= 0)(?=, M: )")


def _plain_parts(text: str, table: Mapping[str, str]) -> list[Inline]:
    parts: list[Inline] = []
    last = 0
    matches = sorted(
        [*_EXPRESSIONS.finditer(text), *_COEFFICIENT.finditer(text)], key=lambda m: m.start()
    )
    for match in matches:
        if match.start() < last:
            continue
        group = match.lastindex or 0
        expr = match.group(group)
        tex = _relation_tex(expr, dict(table))
        if tex is None:
            continue
        parts.extend(_fixed_parts(text[last : match.start(group)]))
        parts.append(Tex(tex))
        last = match.end(group)
    parts.extend(_fixed_parts(text[last:]))
    return parts


def _number_tex(value: Any) -> str:
    try:
        q = Fraction(str(value))
    except (ValueError, ZeroDivisionError):
        return str(value)
    if q.denominator == 1:
        return str(q.numerator)
    sign = "-" if q < 0 else ""
    return rf"{sign}\frac{{{abs(q.numerator)}}}{{{q.denominator}}}"


def value_tex(value: Any) -> str:
    """LaTeX of an exact value of a counterexample: a number, a vector or a matrix.

    Examples
    --------
    >>> value_tex([["1", "-1/2"], ["0", "2"]])
    '\\\\begin{bmatrix} 1 & -\\\\frac{1}{2} \\\\\\\\ 0 & 2 \\\\end{bmatrix}'
    """
    if isinstance(value, list):
        rows = value if value and isinstance(value[0], list) else [[v] for v in value]
        body = r" \\ ".join(" & ".join(_number_tex(v) for v in row) for row in rows)
        return r"\begin{bmatrix} " + body + r" \end{bmatrix}"
    return _number_tex(value)
