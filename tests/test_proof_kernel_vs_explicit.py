"""The kernel's identity verdicts agree with SymPy's own explicit expansion at n = 1..4."""

from __future__ import annotations

import random

import sympy as sp

from vimcert.proof import Derivation
from vimcert.proof.scope import Scope


def _explicit_zero(expr: sp.Basic, mats: dict[sp.MatrixSymbol, bool], dim: int) -> bool:
    """SymPy's explicit matrices (symmetric ones with symmetric entries), expanded."""
    from vimcert.proof.kernel.symbols import n

    subs = {}
    for m, symmetric in mats.items():
        rows, cols = (dim, 1) if m.shape[1] == 1 else (dim, dim)
        entries = [
            [
                sp.Symbol(
                    f"{m.name}{min(i, j) if symmetric else i}_{max(i, j) if symmetric else j}"
                )
                for j in range(cols)
            ]
            for i in range(rows)
        ]
        subs[m] = sp.Matrix(entries)
    sized = expr.xreplace({n: dim})
    value = sized.xreplace(
        {
            sp.MatrixSymbol(m.name, *[sp.sympify(s).subs(n, dim) for s in m.shape]): v
            for m, v in subs.items()
        }
    )
    return sp.expand(sp.Matrix(value.doit())[0, 0]) == 0


def _cases(seed: int) -> list[tuple[sp.Basic, sp.Basic]]:
    P = Derivation(f"rand{seed}")
    x, y = P.vectors("x y")
    A, B = P.matrix("A"), P.matrix("B")
    S = P.matrix("S", symmetric=True)
    rng = random.Random(seed)
    letters = [A, B, S, A.T, S * A]
    out = []
    for _ in range(6):
        word = [rng.choice(letters) for _ in range(rng.randint(1, 2))]
        lhs = x.T * sp.MatMul(*word) * y
        # equal by transposition, or a random (usually different) reordering
        if rng.random() < 0.5:
            rhs = y.T * sp.MatMul(*[w.T for w in reversed(word)]) * x
        else:
            rng.shuffle(word)
            rhs = x.T * sp.MatMul(*word) * y
        out.append((lhs, rhs))
    return [(P, *c) for c in out]  # type: ignore[misc]


def test_kernel_matches_explicit_expansion() -> None:
    seen = set()
    for seed in range(3):
        for P, lhs, rhs in _cases(seed):  # type: ignore[misc]
            T = P.theorem(f"t{len(P.theorems)}")
            out = Scope(T).difference(lhs, rhs)
            mats = {
                s: P.objects[s].symmetric
                for s in (lhs - rhs).free_symbols
                if isinstance(s, sp.MatrixSymbol)
            }
            # words have <= 2 matrices (S*A counts as two, so up to 4): n = 4 holds every index pattern
            truth = _explicit_zero(lhs - rhs, mats, 4)
            assert out.zero is truth, (lhs, rhs, out)
            seen.add(truth)
    assert seen == {True, False}  # both kinds of case were exercised
