"""One math notation for both formats: a small LaTeX subset, rendered to MathML and to typst.

The paper's equations are transcribed in LaTeX (as the paper prints them), the kernel's
SymPy expressions are printed to the same LaTeX subset by :func:`sympy_tex`, and each
writer converts that LaTeX: :func:`tex_mathml` through ``latex2mathml`` (with stretchy
fences and a visible time-derivative dot), :func:`tex_typst` by the small converter
below. So the HTML and the PDF typeset the very same expression.

The subset: letters, digits, ``+ - = < > ( ) [ ] , .``, ``^`` and ``_`` with groups,
``\\frac``, ``\\dot``, ``\\ddot``, ``\\left``/``\\right`` fences, ``\\|``, Greek letters,
``\\leq \\geq \\triangleq \\in \\to \\cdot \\quad \\partial \\sum \\sup``, ``\\mathbb``,
``\\text``, ``\\operatorname`` and the environments ``cases`` and ``bmatrix``.
"""

from __future__ import annotations

import re

# the SymPy printer and the equation layout live there; the writers import them from here
from vimcert.report.sympy_tex import (
    RELATION_TEX,
    equation_rows,
    indent_rows,
    sympy_tex,
    sympy_tex_terms,
    tex_width,
)

__all__ = [
    "RELATION_TEX",
    "TexError",
    "equation_rows",
    "indent_rows",
    "sympy_tex",
    "sympy_tex_terms",
    "tex_inner_mathml",
    "tex_mathml",
    "tex_typst",
    "tex_width",
]


class TexError(ValueError):
    """The LaTeX is outside the subset this module converts (a report bug)."""


_TOKEN = re.compile(r"\\[A-Za-z]+|\\.|\d+(?:\.\d+)?|[{}^_&]|\s+|.", re.S)

_SYMBOLS = {
    # Greek and operators: typst spelling.
    **{
        g: g
        for g in [
            "alpha",
            "beta",
            "gamma",
            "delta",
            "zeta",
            "eta",
            "theta",
            "iota",
            "kappa",
            "lambda",
            "mu",
            "nu",
            "xi",
            "pi",
            "rho",
            "sigma",
            "tau",
            "upsilon",
            "phi",
            "chi",
            "psi",
            "omega",
            "Gamma",
            "Delta",
            "Theta",
            "Lambda",
            "Xi",
            "Pi",
            "Sigma",
            "Phi",
            "Psi",
            "Omega",
        ]
    },
    "epsilon": "epsilon",
    "varepsilon": "epsilon.alt",
    "leq": "≤",
    "le": "≤",
    "geq": "≥",
    "ge": "≥",
    "neq": "≠",
    "triangleq": "≜",
    "in": "∈",
    "to": "→",
    "rightarrow": "→",
    "cdot": "⋅",
    "quad": "quad",
    "qquad": "wide",
    "partial": "partial",
    "sum": "sum",
    "sup": "sup",
    "inf": "inf",
    "max": "max",
    "min": "min",
    "infty": "infinity",
    "succeq": "⪰",
    "succ": "≻",
    "preceq": "⪯",
    "|": "‖",
    "Vert": "‖",
    ",": "thin",
    ";": "med",
    " ": "space",
    "{": "{",
    "}": "}",
    "lambda_M": "lambda_M",
    "square": "square.stroked",
}
_FENCES = {
    "(": "(",
    ")": ")",
    "[": "[",
    "]": "]",
    "\\{": "{",
    "\\}": "}",
    "\\|": "‖",
    "|": "|",
    ".": "",
}


#: A subscript of several letters written without braces (``K_lo``, a plain name): in LaTeX
#: only its first character would be subscripted (K_l followed by o).
_BARE_SUBSCRIPT = re.compile(r"(?<![\\A-Za-z])([A-Za-z])_([A-Za-z0-9]{2,})\b")


def _braced(tex: str) -> str:
    """``K_lo`` -> ``K_{lo}``: a bare multi-letter subscript kept whole."""
    return _BARE_SUBSCRIPT.sub(r"\1_{\2}", tex)


def _tokens(tex: str) -> list[str]:
    return list(_TOKEN.findall(_braced(tex)))


class _Typst:
    """Recursive-descent LaTeX-subset to typst-math converter."""

    def __init__(self, tex: str) -> None:
        self.toks = _tokens(tex)
        self.i = 0

    def _skip(self) -> None:
        while self.i < len(self.toks) and self.toks[self.i].isspace():
            self.i += 1

    def peek(self) -> str | None:
        self._skip()
        return self.toks[self.i] if self.i < len(self.toks) else None

    def take(self) -> str:
        self._skip()
        if self.i >= len(self.toks):
            raise TexError("unexpected end of LaTeX")
        tok = self.toks[self.i]
        self.i += 1
        return tok

    def group(self) -> str:
        """One argument: a braced group or a single token."""
        if self.peek() == "{":
            self.take()
            out = self.seq(until="}")
            self.take()
            return out
        return self.atom()

    def raw_group(self) -> str:
        """A braced group's text, unconverted (for \\text)."""
        if self.take() != "{":
            raise TexError("expected {")
        depth = 1
        parts: list[str] = []
        while True:
            if self.i >= len(self.toks):
                raise TexError("missing }")
            tok = self.toks[self.i]
            self.i += 1
            if tok == "{":
                depth += 1
            elif tok == "}":
                depth -= 1
                if depth == 0:
                    return "".join(parts)
            parts.append(tok)

    def env(self, name: str) -> str:
        rows: list[list[str]] = [[]]
        while True:
            tok = self.peek()
            if tok == "\\end":
                self.take()
                self.raw_group()
                break
            if tok == "&":
                self.take()
                rows[-1].append("")
                continue
            if tok == "\\\\":
                self.take()
                rows.append([])
                continue
            cell = self.seq(until=None, stop={"&", "\\\\", "\\end"})
            if rows[-1] and rows[-1][-1] == "":
                rows[-1][-1] = cell
            else:
                rows[-1].append(cell)
        rows = [r for r in rows if r]
        if name == "cases":
            return "cases(" + ", ".join(" & ".join(r) for r in rows) + ")"
        if name in {"bmatrix", "pmatrix", "matrix"}:
            delim = {"bmatrix": '"["', "pmatrix": '"("', "matrix": "#none"}[name]
            return f"mat(delim: {delim}, " + "; ".join(", ".join(r) for r in rows) + ")"
        raise TexError(f"environment {name} not supported")

    def atom(self) -> str:
        tok = self.take()
        if tok.isalpha() and len(tok) == 1:
            return tok
        if re.fullmatch(r"\d+(?:\.\d+)?", tok) or tok in "+=<>,.;:!'/":
            return {"'": "'", "/": "slash"}.get(tok, tok)
        if tok == "-":
            return "-"
        if tok in "()[]":
            return tok
        if tok == "*":
            return "*"
        if tok == "\\left":
            opener = self.take()
            body = self.seq(until="\\right")
            self.take()
            closer = self.take()
            return f"lr({_FENCES.get(opener, opener)} {body} {_FENCES.get(closer, closer)})"
        if tok == "\\frac":
            num, den = self.group(), self.group()
            return f"frac({num}, {den})"
        if tok in {"\\dot", "\\ddot", "\\hat", "\\bar", "\\tilde"}:
            arg = self.group()
            func = {
                "\\dot": "dot",
                "\\ddot": "dot.double",
                "\\hat": "hat",
                "\\bar": "overline",
                "\\tilde": "tilde",
            }[tok]
            return f"{func}({arg})"
        if tok == "\\mathbb":
            letter = self.raw_group()
            return letter * 2
        if tok == "\\mathfrak":
            return f"frak({self.raw_group()})"
        if tok in {"\\text", "\\mathrm", "\\operatorname"}:
            text = self.raw_group()
            return '"' + text.replace('"', '\\"') + '"' if tok == "\\text" else f'upright("{text}")'
        if tok == "\\sqrt":
            return f"sqrt({self.group()})"
        if tok == "\\begin":
            name = self.raw_group()
            return self.env(name)
        if tok == "{":
            body = self.seq(until="}")
            self.take()
            return f"({body})" if body else '""'
        if tok.startswith("\\"):
            name = tok[1:]
            if name in _SYMBOLS:
                return _SYMBOLS[name]
            raise TexError(f"LaTeX command {tok} not supported")
        raise TexError(f"LaTeX token {tok!r} not supported")

    def seq(self, until: str | None, stop: set[str] | None = None) -> str:
        out: list[str] = []
        while True:
            tok = self.peek()
            if tok is None:
                if until is not None:
                    raise TexError(f"missing {until}")
                break
            if tok == until or (stop and tok in stop):
                break
            if tok in {"^", "_"}:
                self.take()
                arg = self.group()
                # typst groups a script argument with parentheses (shown only when nested).
                script = f"({arg})" if len(arg) > 1 and not arg.isdigit() else arg
                if not out:
                    out.append('""')
                out[-1] = f"{out[-1]}{tok}{script}"
                continue
            out.append(self.atom())
        return " ".join(out)


def tex_typst(tex: str) -> str:
    """typst math markup for a LaTeX-subset string (without ``$``).

    Examples
    --------
    >>> tex_typst(r"\\frac{(1-\\alpha)}{2} \\dot{K}(t)")
    'frac(( 1 - alpha ), 2) dot(K) ( t )'
    """
    parser = _Typst(tex)
    out = parser.seq(until=None)
    if parser.i != len(parser.toks):
        raise TexError("trailing LaTeX")
    return out


_DOT = re.compile(r"<mo>&#x002D9;</mo>")


def tex_mathml(tex: str, *, display: bool = False) -> str:
    """A ``<math>`` element for a LaTeX-subset string (via ``latex2mathml``).

    Time-derivative dots are drawn as a larger accent so they stay visible at 100 %.

    Examples
    --------
    >>> "<mfrac>" in tex_mathml(r"\\frac{1}{2}")
    True
    """
    from latex2mathml.converter import convert

    try:
        out = convert(_braced(tex), display="block" if display else "inline")
    except Exception as exc:  # latex2mathml raises its own exception types
        raise TexError(f"latex2mathml cannot convert {tex!r}: {exc}") from exc
    return _DOT.sub('<mo class="dot" stretchy="false">&#x002D9;</mo>', out)


def tex_inner_mathml(tex: str) -> str:
    """The MathML content of :func:`tex_mathml` without the outer ``<math>`` element."""
    full = tex_mathml(tex)
    start = full.index(">") + 1
    return full[start : full.rindex("</math>")]
