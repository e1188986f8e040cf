"""The certificate check for ``<=`` and ``<`` steps.

A certificate says ``rhs - lhs = sum_i c_i w_i^T M_i w_i``. The kernel checks (1) that
identity exactly, (2) ``c_i >= 0`` for every value of the scalars in their declared
ranges (:mod:`~vimcert.proof.kernel.signs`), and (3) ``M_i`` PSD: a declared PSD/PD
matrix, the identity, an assumption (matched exactly), a sum or transpose of those with
nonnegative coefficients, or the certificate's explicit ``psd_by`` sum (its equality checked
exactly). A strict step needs a term with ``c > 0``, ``M > 0`` and ``w`` a declared
nonzero vector.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.proof.facts import Square, SumOfSquares
from vimcert.proof.kernel.evaluate import split_term
from vimcert.proof.kernel.signs import SignArgument, sign_over

if TYPE_CHECKING:
    from vimcert.proof.scope import Scope

__all__ = ["check_certificate", "psd_of", "scalar_sign"]


def scalar_sign(c: sp.Expr, scope: Scope, argument: SignArgument | None = None) -> str | None:
    """The sign of ``c`` over the theorem's scalar ranges (see :func:`sign_over`)."""
    ranges = {s: scope.theorem.range(s) for s in scope.derivation.scalars}
    return sign_over(c, ranges, scope.norms, argument)


def psd_of(M: MatrixExpr, scope: Scope) -> tuple[bool, bool, str]:
    """Whether ``M`` is PSD (and PD) by the rules above; with a short reason."""
    objs = scope.derivation.objects
    for a in scope.theorem.assumptions:
        if a.expr == M:
            return True, a.strict, f"assumption {a.label or a.text()}"
    if isinstance(M, sp.Identity):
        return True, True, "identity"
    if isinstance(M, sp.MatrixSymbol) and M in objs and objs[M].definite:
        strict = objs[M].definite == "pd"
        return True, strict, f"{M} {'> 0' if strict else '>= 0'} declared"
    if isinstance(M, sp.Inverse) or (isinstance(M, sp.MatPow) and M.exp.is_Integer):
        base = M.arg if isinstance(M, sp.Inverse) else M.base
        k = -1 if isinstance(M, sp.Inverse) else int(M.exp)
        if scope.is_pd(base):  # X > 0 has positive eigenvalues, so has X^k for every k
            return True, True, f"power {k} of {base} > 0"
        info = objs.get(base) if isinstance(base, sp.MatrixSymbol) else None
        if k % 2 == 0 and k > 0 and info is not None and info.symmetric:
            return True, False, f"even power {k} of symmetric {base}"  # X^2m = (X^m)^T X^m
    if isinstance(M, sp.BlockMatrix) and M.blockshape == (2, 2):
        # Schur: [[A, B], [B^T, C]] = L^T diag(A, C - B^T A^-1 B) L, L = [[I, A^-1 B], [0, I]]
        (A, B), (Bt, C) = M.blocks.tolist()
        if scope.is_pd(A) and scope.matrix_equal(Bt, B.T):
            ok, strict, why = psd_of(C - B.T * A.I * B, scope)
            if ok:
                return True, strict, f"Schur complement of {A} > 0: {why}"
    if isinstance(M, sp.Transpose):  # u^T X^T u = u^T X u, and X^T is invertible with X
        ok, strict, why = psd_of(M.arg, scope)
        if ok:
            return True, strict, f"transpose of {why}"
    if isinstance(M, sp.MatMul):
        coeff, mats = split_term(M)
        if len(mats) == 1 and coeff != 1:
            sign = scalar_sign(coeff, scope)
            ok, strict, why = psd_of(mats[0], scope)
            if sign and ok:
                return True, strict and sign == "pos", f"{coeff} >= 0 times {why}"
    if isinstance(M, sp.MatAdd):
        parts = [psd_of(t, scope) for t in M.args]
        if all(p[0] for p in parts):
            return True, any(p[1] for p in parts), " + ".join(p[2] for p in parts)
    for a in scope.theorem.assumptions:
        if a.expr.shape == M.shape and scope.matrix_equal(M, a.expr):
            return True, a.strict, f"equals assumption {a.label or a.text()}"
    return False, False, f"cannot show {M} >= 0 from the assumptions"


def _term_ok(term: Square, scope: Scope, record: dict[str, Any]) -> tuple[bool, bool, str]:
    argument: SignArgument = []
    sign = scalar_sign(term.coeff, scope, argument)
    record.update(c=term.coeff, w=term.w, sign=sign, sign_argument=argument)
    if sign is None:
        return False, False, f"coefficient {term.coeff} is not >= 0 for all scalars in range"
    M = term.M if term.M is not None else sp.Identity(term.w.shape[0])
    if term.psd_by:
        total = sp.MatAdd(*[sp.MatMul(c, N) for c, N in term.psd_by])
        if not scope.matrix_equal(M, total):
            return False, False, f"{M} is not equal to its psd_by sum"
        strict_any = False
        record["psd_by"] = []
        for c, N in term.psd_by:
            arg: SignArgument = []
            s = scalar_sign(c, scope, arg)
            ok, strict, why = psd_of(N, scope)
            record["psd_by"].append({"c": c, "N": N, "sign": s, "sign_argument": arg, "psd": why})
            if s is None or not ok:
                return False, False, f"psd_by part {c}*{N} not shown >= 0 ({why})"
            strict_any = strict_any or (strict and s == "pos")
        ok, strict, why = True, strict_any, "sum of PSD parts"
    else:
        ok, strict, why = psd_of(M, scope)
    if not ok:
        return False, False, why
    nonzero_w = (
        isinstance(term.w, sp.MatrixSymbol)
        and scope.derivation.objects.get(term.w) is not None
        and scope.derivation.objects[term.w].nonzero
    )
    return True, strict and sign == "pos" and nonzero_w, why


def check_certificate(
    lhs: MatrixExpr, rhs: MatrixExpr, cert: SumOfSquares, strict: bool, scope: Scope
) -> tuple[bool, str, dict[str, Any]]:
    """Check ``rhs - lhs = sum(terms)`` exactly and that every term is nonnegative.

    Returns whether the certificate proves ``lhs <= rhs`` (``lhs < rhs`` when ``strict``),
    a one-line account and the evidence record (the identity, and per term ``c``, ``w``,
    ``M``, the sign and its argument, the PSD reason).
    """
    record: dict[str, Any] = {"kind": "certificate", "strict": strict, "terms": []}
    parts: list[tuple[sp.Expr, MatrixExpr]] = [(sp.Integer(1), rhs), (sp.Integer(-1), lhs)]
    for t in cert.terms:
        M = t.M if t.M is not None else sp.Identity(t.w.shape[0])
        parts.append((-t.coeff, sp.MatMul(t.w.T, M, t.w)))
    out = scope.vanishes(parts)
    record["identity"] = out.record
    if not cert.terms:
        ok = out.zero is True and not strict
        return ok, "empty certificate: " + ("rhs = lhs" if out.zero else "rhs != lhs"), record
    if out.zero is not True:
        return (
            False,
            f"certificate rejected: rhs - lhs != sum of its terms ({out.evidence()})",
            record,
        )
    reasons: list[str] = []
    any_strict = False
    for i, t in enumerate(cert.terms, 1):
        term_rec: dict[str, Any] = {}
        ok, strict_t, why = _term_ok(t, scope, term_rec)
        M = t.M if t.M is not None else sp.Identity(t.w.shape[0])
        term_rec.update(M=M, psd=why, strict=strict_t)
        record["terms"].append(term_rec)
        if not ok:
            return False, f"certificate rejected: term {i}: {why}", record
        any_strict = any_strict or strict_t
        reasons.append(f"{t.coeff} >= 0, M: {why}")
    if strict and not any_strict:
        return (
            False,
            "certificate rejected: no term is strictly positive (needs c > 0, M > 0, w a "
            "declared nonzero vector)",
            record,
        )
    return (
        True,
        f"certificate checked: rhs - lhs = sum of {len(cert.terms)} term(s) c w^T M w with "
        f"c >= 0, M >= 0; identity exact ({out.evidence()}); " + "; ".join(reasons),
        record,
    )
