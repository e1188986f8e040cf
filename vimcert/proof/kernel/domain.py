"""Where a step is defined: every denominator nonzero, every inverted matrix invertible.

An identity of rational functions holds only where both sides are defined, so a step
``(s^2 - 1)/(s - 1) = s + 1`` is not proven for ``s = 1``; nor is ``x^T (A B)^-1 A B y =
x^T y`` for a singular ``A``. :func:`undefined_at` names the first piece of an expression
the kernel cannot show defined for every admissible value (None: defined everywhere):

- a scalar ``b^-k`` needs ``b > 0`` or ``b < 0`` over the scalar ranges (norms ``|v|^2``
  of nonzero vectors are positive), by :func:`~.certificate.scalar_sign`;
- a matrix ``X^-1`` (or ``X^-k``) needs ``X > 0`` by the rules of :func:`~.certificate.psd_of`
  (declarations, strict assumptions, powers, sums), or ``X`` a product or transpose of such;
- a non-integer power is never shown defined.

SymPy cancels ``A A^-1`` while a derivation builds an expression, before the kernel sees
it; the kernel can only judge what it is given (docs/verdicts.md).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.proof.kernel.certificate import psd_of, scalar_sign
from vimcert.proof.kernel.evaluate import split_term

if TYPE_CHECKING:
    from vimcert.proof.scope import Scope

__all__ = ["invertible", "undefined_at"]


def invertible(X: MatrixExpr, scope: Scope) -> bool:
    """Whether ``X`` is shown invertible for every admissible value."""
    if isinstance(X, sp.Transpose | sp.Inverse):
        return invertible(X.arg, scope)
    if isinstance(X, sp.MatPow) and X.exp.is_Integer:
        return invertible(X.base, scope)
    if isinstance(X, sp.MatMul):
        coeff, mats = split_term(X)
        if all(m.is_square for m in mats) and (
            coeff == 1 or scalar_sign(coeff, scope) == "pos" or scalar_sign(-coeff, scope) == "pos"
        ):
            return all(invertible(m, scope) for m in mats)
    ok, strict, _ = psd_of(X, scope)
    return ok and strict


def undefined_at(expr: sp.Basic, scope: Scope) -> str | None:
    """The first denominator or inverse in ``expr`` not shown nonzero/invertible, or None."""
    seen: set[sp.Basic] = set()
    for node in sp.preorder_traversal(expr):
        if node in seen:
            continue
        seen.add(node)
        if isinstance(node, sp.Inverse):
            if not invertible(node.arg, scope):
                return f"({node.arg})^-1: {node.arg} is not shown invertible"
        elif isinstance(node, sp.MatPow):
            if not node.exp.is_Integer:
                return f"the power {node}"
            if node.exp < 0 and not invertible(node.base, scope):
                return f"{node}: {node.base} is not shown invertible"
        elif isinstance(node, sp.Pow) and not getattr(node.base, "is_Matrix", False):
            if not node.exp.is_Integer:
                return f"the power {node}"
            if node.exp < 0 and not (
                scalar_sign(node.base, scope) == "pos" or scalar_sign(-node.base, scope) == "pos"
            ):
                return f"the denominator {node.base} may vanish"
    return None
