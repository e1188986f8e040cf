"""SymPy expressions printed in the LaTeX subset of :mod:`vimcert.report.tex`, laid out in rows.

:func:`sympy_tex` prints a kernel expression with the report's conventions (one fraction
per scalar coefficient, named symbols, dotted time derivatives); :func:`equation_rows`
breaks a long relation into aligned rows of at most a given width, measured by
:func:`tex_width` in printed characters.
"""

from __future__ import annotations

import re
from typing import Any

import sympy as sp
from sympy.printing.latex import LatexPrinter

__all__ = [
    "RELATION_TEX",
    "equation_rows",
    "indent_rows",
    "sympy_tex",
    "sympy_tex_terms",
    "tex_width",
]


class _Printer(LatexPrinter):
    """SymPy's LaTeX printer with the report's conventions.

    Scalar coefficients are printed as one fraction (``(1 - alpha)/2``, not
    ``1/2 - alpha/2``), a coefficient ``1/2`` loses its parentheses, a zero matrix is the
    scalar 0, and ``A^{-1}`` of a transpose keeps its parentheses.
    """

    def _print_ZeroMatrix(self, expr: Any) -> str:
        return "0"

    def _print_Identity(self, expr: Any) -> str:
        return "I"

    def _numerator(self, num: Any) -> str:
        if not isinstance(num, sp.Add):
            return str(self._print(num))
        # Positive terms first: "1 - alpha", never "- alpha + 1".
        terms = sorted(num.as_ordered_terms(), key=lambda t: t.could_extract_minus_sign())
        out = ""
        for i, term in enumerate(terms):
            neg = term.could_extract_minus_sign()
            body = self._print(-term if neg else term)
            out += ("- " if neg else ("+ " if i else "")) + body + " "
        return out.strip()

    def _coeff(self, c: Any) -> str:
        c = sp.together(c)
        num, den = sp.fraction(c)
        num = sp.expand(num)
        if den == 1:
            return self._numerator(num)
        return r"\frac{" + self._numerator(num) + "}{" + str(self._print(den)) + "}"

    def _print_MatAdd(self, expr: Any) -> str:
        # Positive terms first, as a paper writes a matrix sum: (1 - alpha)/2 K + D - 1/2 Hdot.
        texts = [str(self._print(term)) for term in expr.args]
        texts.sort(key=lambda text: text.startswith("- "))
        out = ""
        for i, text in enumerate(texts):
            if text.startswith("- "):
                out += (" - " if i else "- ") + text[2:]
            else:
                out += (" + " if i else "") + text
        return out

    def _print_MatMul(self, expr: Any) -> str:
        scalars = [a for a in expr.args if not getattr(a, "is_Matrix", False)]
        mats = [a for a in expr.args if getattr(a, "is_Matrix", False)]
        coeff = sp.Mul(*scalars)
        sign = ""
        num = sp.expand(sp.fraction(sp.together(coeff))[0])
        negative = (
            all(t.could_extract_minus_sign() for t in num.args)
            if isinstance(num, sp.Add)
            else coeff.could_extract_minus_sign()
        )
        if negative:
            sign, coeff = "- ", -coeff
        parts = []
        if coeff != 1:
            text = self._coeff(coeff)
            if isinstance(sp.together(coeff), sp.Add):
                text = r"\left(" + text + r"\right)"
            parts.append(text)
        for m in mats:
            body = self._print(m)
            if isinstance(m, sp.MatAdd):
                body = r"\left(" + body + r"\right)"
            parts.append(body)
        return sign + " ".join(parts)

    def _print_Mul(self, expr: Any) -> str:
        if expr.could_extract_minus_sign():
            return "- " + self._print(-expr)
        if any(not a.is_number and not a.is_Symbol for a in expr.args) or expr.is_commutative:
            num, den = sp.fraction(sp.together(expr))
            if den != 1:
                return r"\frac{" + self._print(num) + "}{" + self._print(den) + "}"
        return super()._print_Mul(expr)

    def _print_Inverse(self, expr: Any) -> str:
        arg = expr.arg
        body = self._print(arg)
        if not isinstance(arg, sp.MatrixSymbol):
            body = r"\left(" + body + r"\right)"
        return body + "^{-1}"

    def _print_Transpose(self, expr: Any) -> str:
        arg = expr.arg
        body = self._print(arg)
        if not isinstance(arg, sp.MatrixSymbol):
            body = r"\left(" + body + r"\right)"
        return body + "^{T}"

    def _print_MatrixSymbol(self, expr: Any) -> str:
        names = self._settings.get("symbol_names") or {}
        for key, value in names.items():
            if getattr(key, "name", None) == expr.name:
                return str(value)
        return self._print_Symbol(sp.Symbol(expr.name))


_DOTTED = re.compile(r"([A-Za-z]+?)(\d*)(ddot|dot)")


def _default_name(name: str) -> str | None:
    """LaTeX for the kernel's naming conventions: ``eps``, ``Kdot``, ``x2dot``."""
    if name == "eps":
        return r"\epsilon"
    match = _DOTTED.fullmatch(name)
    if match:
        base, digits, accent = match.groups()
        return rf"\{accent}{{{base}}}" + (f"_{{{digits}}}" if digits else "")
    return None


def _names(expr: Any, tex_names: dict[str, str] | None) -> dict[Any, str]:
    out: dict[Any, str] = {}
    for s in expr.free_symbols | getattr(expr, "atoms", lambda *a: set())(sp.MatrixSymbol):
        name = getattr(s, "name", None)
        if not isinstance(name, str):
            continue
        if tex_names and name in tex_names:
            out[s] = tex_names[name]
        elif (default := _default_name(name)) is not None:
            out[s] = default
    return out


def sympy_tex(expr: Any, tex_names: dict[str, str] | None = None) -> str:
    """LaTeX of a SymPy expression in the report's conventions (see :class:`_Printer`).

    Parameters
    ----------
    expr
        A SymPy scalar or matrix expression.
    tex_names
        Display names by symbol name (``{"Kdot": "\\\\dot{K}"}``).

    Examples
    --------
    >>> a = sp.Symbol("alpha")
    >>> sympy_tex((1 - a) / 2 * sp.Symbol("k"))
    '\\\\frac{k \\\\left(1 - \\\\alpha\\\\right)}{2}'
    """
    value = expr if isinstance(expr, sp.Basic) else sp.sympify(expr)
    printer = _Printer({"symbol_names": _names(value, tex_names), "mat_symbol_style": "plain"})
    return str(printer.doprint(value))


def sympy_tex_terms(expr: Any, tex_names: dict[str, str] | None = None) -> list[str]:
    """The top-level summands of ``expr`` as LaTeX, each with its sign (``"- x^T A x"``)."""
    value = expr if isinstance(expr, sp.Basic) else sp.sympify(expr)
    if isinstance(value, sp.MatAdd):
        terms = list(value.args)
    elif isinstance(value, sp.Add):
        terms = list(value.as_ordered_terms())
    else:
        return [sympy_tex(value, tex_names)]
    out = []
    for i, term in enumerate(terms):
        text = sympy_tex(term, tex_names)
        if i and not text.startswith("-"):
            text = "+ " + text
        out.append(text)
    return out


#: LaTeX of each relation string the proof kernel uses.
RELATION_TEX = {"=": "=", "==": "=", "<=": r"\leq", "<": "<", ">=": r"\geq", ">": ">", "": ""}

_COMMAND = re.compile(r"\\(?:left|right|frac|dot|ddot)(?![A-Za-z])")


def tex_width(tex: str) -> int:
    """A rough width of LaTeX in characters (for line breaking).

    A fraction counts its wider part; a command counts as one glyph; scripts count.
    """
    text = re.sub(r"\\(?:left|right)(?![A-Za-z])", "", tex)
    text = re.sub(r"\\(?:dot|ddot)\{([^{}]*)\}", r"\1", text)
    for _ in range(3):
        text = re.sub(
            r"\\frac\{([^{}]*)\}\{([^{}]*)\}",
            lambda m: max(m.group(1), m.group(2), key=len),
            text,
        )
    text = re.sub(r"\\[A-Za-z]+", "a", text)
    return len(re.sub(r"[{}\s]", "", text))


def _pack(terms: list[str], width: int) -> list[str]:
    lines: list[str] = []
    for term in terms:
        if lines and tex_width(lines[-1]) + tex_width(term) <= width:
            lines[-1] += " " + term
        else:
            lines.append(term)
    return lines


def equation_rows(
    lhs: Any, relation: str, rhs: Any, names: dict[str, str] | None = None, width: int = 48
) -> tuple[tuple[str, str, str], ...]:
    """``lhs relation rhs`` of SymPy expressions as LaTeX lines of at most ``width`` characters.

    A line breaks only between top-level summands; the first line carries the relation.

    Returns
    -------
    tuple
        ``(left, relation, right)`` LaTeX per line.
    """
    rel = RELATION_TEX.get(relation, relation)
    right = _pack(sympy_tex_terms(rhs, names), width)
    if lhs is None:
        return tuple(("", "", r) for r in right)
    left = _pack(sympy_tex_terms(lhs, names), width)
    if len(left) == 1 and tex_width(left[0]) + tex_width(right[0]) <= width:
        rows = [(left[0], rel, right[0])]
    else:
        rows = [("", "", line) for line in left] + [("", rel, right[0])]
    rows.extend(("", "", line) for line in right[1:])
    return tuple(rows)


def indent_rows(rows: tuple[tuple[str, str, str], ...]) -> tuple[tuple[str, str, str], ...]:
    """Indent continuation lines (no relation, after the first relation) past the relation."""
    out = []
    seen_relation = False
    for left, rel, right in rows:
        if rel:
            seen_relation = True
        elif seen_relation and not left and right:
            right = r"\quad " + right
        out.append((left, rel, right))
    return tuple(out)
