"""Signs of scalar coefficients over their declared ranges.

Each scalar is replaced by parametrisations covering its range, ``p >= 0`` real
(``lo + (hi - lo) p / (1 + p)``, ``lo + p``, ``hi - p``; a closed end is reached at
``p = 0``, a range closed at both ends adds its upper end as a piece, an unbounded scalar
is split into ``s >= 0`` and ``s <= 0``); on every combination of pieces the numerator and
denominator must have coefficients of one sign, and for ``> 0`` a positive monomial that
no closed parameter can switch off.

Examples
--------
>>> import sympy as sp
>>> from vimcert.proof.kernel.declared import ScalarRange
>>> h = sp.Symbol("h")
>>> sign_over(h, {h: ScalarRange(lo=0, lo_closed=True)}, set())
'nonneg'
>>> sign_over(h + 1, {h: ScalarRange(lo=0, lo_closed=True)}, set())
'pos'
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import TYPE_CHECKING

import sympy as sp

if TYPE_CHECKING:
    from vimcert.proof.kernel.declared import ScalarRange

__all__ = ["SignArgument", "sign_over"]

#: Per piece: the substitution of each scalar and which parameters may be zero.
SignArgument = list[dict[str, str]]


def _pieces(rng: ScalarRange, p: sp.Symbol) -> list[tuple[sp.Expr, bool]]:
    """Cover a range by parametrisations ``s = f(p)``: ``(f, p may be 0)``, ``p >= 0`` real.

    An open end is never reached (``p > 0``); a closed end is reached at ``p = 0``; a range
    closed at both ends adds the upper end as its own piece; an unbounded scalar is split
    into ``s >= 0`` and ``s <= 0``.
    """
    lo = sp.Rational(str(rng.lo)) if rng.lo is not None else None
    hi = sp.Rational(str(rng.hi)) if rng.hi is not None else None
    if lo is not None and hi is not None:
        if lo == hi:
            return [(lo, True)]
        if rng.hi_closed and not rng.lo_closed:
            return [(hi - (hi - lo) * p / (1 + p), True)]
        out = [(lo + (hi - lo) * p / (1 + p), rng.lo_closed)]
        return out + ([(hi, True)] if rng.hi_closed else [])
    if lo is not None:
        return [(lo + p, rng.lo_closed)]
    if hi is not None:
        return [(hi - p, rng.hi_closed)]
    return [(p, True), (-p, True)]


def _sign_on_piece(c: sp.Expr, params: list[tuple[sp.Symbol, bool]]) -> str | None:
    """Sign of a rational function of parameters ``p > 0`` (``p >= 0`` when flagged)."""
    num, den = sp.fraction(sp.together(c))
    gens = [p for p, _ in params]
    closed = [i for i, (_, z) in enumerate(params) if z]
    try:
        num_t = sp.Poly(sp.expand(num), *gens).terms() if gens else [((), sp.sympify(num))]
        den_t = sp.Poly(sp.expand(den), *gens).terms() if gens else [((), sp.sympify(den))]
    except sp.PolynomialError:  # not a rational function (sqrt, exp, ...): no sign proof
        return None

    def strictly(terms: list[tuple[tuple[int, ...], sp.Expr]]) -> bool:
        # > 0 for every admissible p: a positive monomial that no closed p can switch off
        return any(c > 0 and all(m[i] == 0 for i in closed) for m, c in terms)

    for sign in (1, -1):
        if all(sign * x >= 0 for _, x in den_t) and strictly([(m, sign * x) for m, x in den_t]):
            num_s = [(m, sign * x) for m, x in num_t]
            if not all(x >= 0 for _, x in num_s):
                return None
            return "pos" if strictly(num_s) else "nonneg"
    return None  # the denominator may vanish or change sign


def sign_over(
    c: sp.Expr,
    ranges: Mapping[sp.Symbol, ScalarRange],
    norms: set[sp.Symbol],
    argument: SignArgument | None = None,
) -> str | None:
    """``"pos"`` or ``"nonneg"`` when proven for all scalars in ``ranges``, else None.

    Parameters
    ----------
    c
        A rational function of the scalars (and norm symbols, taken ``> 0``).
    ranges
        The range of each scalar that may appear.
    norms
        Norm symbols ``|v|^2`` of nonzero vectors.
    argument
        When given, receives the pieces used (the replayable sign argument).
    """
    c = sp.sympify(c)
    if c.is_Number:
        return "pos" if c > 0 else ("nonneg" if c == 0 else None)
    syms = sorted(c.free_symbols, key=str)
    options: list[list[tuple[sp.Symbol, sp.Expr, bool]]] = []
    for k, s in enumerate(syms):
        p = sp.Symbol(f"_p{k}", real=True)
        if s in norms:  # |v|^2 > 0 for the nonzero v
            options.append([(p, p, False)])
        elif s in ranges:
            options.append([(p, f, z) for f, z in _pieces(ranges[s], p)])
        else:
            return None
    signs = set()
    for combo in itertools.product(*options):
        subs = {s: f for s, (_, f, _) in zip(syms, combo)}
        params = [(p, z) for p, f, z in combo if f.has(p)]
        sign = _sign_on_piece(c.xreplace(subs), params)
        if sign is None:
            return None
        signs.add(sign)
        if argument is not None:
            argument.append(
                {
                    **{str(s): str(f) for s, f in subs.items()},
                    "_closed": ",".join(str(p) for p, z in params if z),
                }
            )
    return "pos" if signs == {"pos"} else "nonneg"
