"""An independent replay of evidence records against the derivation they judge.

``vimcert replay RECORDS.json DERIVATION.json`` reads a ``vimcert derive --json`` document
and the derivation's saved document, and for every step record checks that it is bound
to its statement (the SHA-256 of the derivation document and of the step's statement:
sides, relation, the theorem's assumptions, ranges, dynamics and the declarations) and,
for a verified step, re-checks the record with plain SymPy: no kernel module is imported
or called. The sides come from the derivation document, never from the records, so a
record moved to another step (with that step's sides and a "verified") is rejected.

For each verified step it re-derives the form from the step's sides, re-applies the
recorded substitutions and changes of variables, counts the summation indices with its
own walk of the expression, evaluates with SymPy's explicit matrices at the recorded
dimension, and for a certificate replays each term: the terms match the identity, each
coefficient's sign argument (its own sign test on every piece, and that the pieces cover
the scalar's declared range) and each PSD reason (a declaration, an assumption, the
identity, or ``psd_by`` parts whose sum it checks). Record text is read with the
restricted parser :func:`vimcert.proof.srepr.parse`.
"""

from __future__ import annotations

import itertools
import random
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import sympy as sp

from vimcert.proof.document import sha256, statement
from vimcert.proof.srepr import ReprError, parse

__all__ = ["ReplayError", "Replayed", "replay", "replay_step"]

N_SYM = sp.Symbol("n", integer=True, positive=True)


class ReplayError(Exception):
    """A record that does not replay (the message says which check failed)."""


def _same(a: object, b: object) -> bool:
    """Equal as printed: ``srepr`` orders the terms of a sum, which SymPy's matrix sums
    keep in construction order (so ``==`` depends on how each side was built)."""
    return bool(sp.srepr(a) == sp.srepr(b))


def _require(ok: object, why: str) -> None:
    if not ok:
        raise ReplayError(why)


@dataclass(frozen=True)
class Replayed:
    """The outcome for one step record: ``replayed``, ``bound`` (hashes match, nothing
    to replay: the step is not verified) or ``rejected`` with the reason."""

    step: str
    verdict: str
    outcome: str
    reason: str = ""

    def to_dict(self) -> dict[str, str]:
        """JSON-safe form."""
        return {
            "step": self.step,
            "verdict": self.verdict,
            "outcome": self.outcome,
            "reason": self.reason,
        }


# -- the derivation document, decoded by this module's own walk ---------------------------

_OPS: dict[str, Any] = {
    "Add": lambda *a: sp.Add(*a),
    "Mul": lambda *a: sp.Mul(*a),
    "Pow": lambda b, e: sp.Pow(b, e),
    "MatAdd": lambda *a: sp.MatAdd(*a),
    "MatMul": lambda *a: sp.MatMul(*a),
    "MatPow": lambda b, e: sp.MatPow(b, e),
    "Transpose": lambda a: sp.Transpose(a),
    "Inverse": lambda a: sp.Inverse(a),
    "Identity": lambda k: sp.Identity(k),
    "ZeroMatrix": lambda r, c: sp.ZeroMatrix(r, c),
}


class _Tree:
    def __init__(self, document: dict[str, Any]):
        self.mats = {
            o["name"]: sp.MatrixSymbol(o["name"], N_SYM, 1 if o["kind"] == "vector" else N_SYM)
            for o in document["objects"]
        }
        self.syms = {s["name"]: sp.Symbol(s["name"], real=True) for s in document["scalars"]}
        self.syms |= {m["name"]: sp.Symbol(m["name"], positive=True) for m in document["norms"]}
        self.syms["n"] = N_SYM

    def __call__(self, tree: Any) -> Any:
        tag, args = tree[0], tree[1:]
        if tag == "Rational":
            q = Fraction(args[0])
            return sp.Rational(q.numerator, q.denominator)
        if tag == "Symbol":
            return self.syms[args[0]]
        if tag == "MatrixSymbol":
            return self.mats[args[0]]
        if tag == "BlockMatrix":
            return sp.BlockMatrix([[self(b) for b in row] for row in args[0]])
        return _OPS[tag](*(self(a) for a in args))


def _declarations(document: dict[str, Any], tree: _Tree) -> dict[str, Any]:
    scalars = {s["name"]: s for s in document["scalars"]}
    theorems = {}
    for t in document["theorems"]:
        ranges = dict(scalars)
        ranges.update({r["name"]: r for r in t["ranges"]})
        theorems[t["id"]] = {
            "assumptions": [(tree(a["expr"]), a["strict"]) for a in t["assumptions"]],
            "ranges": ranges,
        }
    return {
        "objects": {o["name"]: o for o in document["objects"]},
        "norms": {m["name"]: m["vector"] for m in document["norms"]},
        "theorems": theorems,
    }


# -- its own dimension count --------------------------------------------------------------


def _monomials(e: sp.Basic) -> list[tuple[sp.Expr, int]]:
    """(scalar coefficient, summation indices) of every monomial of ``e`` (own walk)."""
    if isinstance(e, sp.MatAdd):
        return [m for a in e.args for m in _monomials(a)]
    if isinstance(e, sp.MatMul):
        coeff = sp.Mul(*[a for a in e.args if not getattr(a, "is_Matrix", False)])
        mats = [a for a in e.args if getattr(a, "is_Matrix", False)]
        inner = sum(1 for a in mats[:-1] if sp.sympify(a.shape[1]).has(N_SYM))
        out: list[tuple[sp.Expr, int]] = [(sp.Integer(1), inner)]
        for m in mats:
            out = [
                (c1 * c2, k1 + k2) for (c1, k1), (c2, k2) in itertools.product(out, _monomials(m))
            ]
        return [(c * coeff, k) for c, k in out]
    if isinstance(e, sp.MatPow):
        k = abs(int(e.exp))
        base = _monomials(e.base)
        out = [(sp.Integer(1), (k - 1) * int(sp.sympify(e.base.shape[1]).has(N_SYM)))]
        for _ in range(k):
            out = [(c1 * c2, a + b) for (c1, a), (c2, b) in itertools.product(out, base)]
        return out
    if isinstance(e, sp.Transpose | sp.Inverse):
        return _monomials(e.arg)
    if isinstance(e, sp.BlockMatrix):
        return [m for b in e.blocks for m in _monomials(b)]
    _require(isinstance(e, sp.MatrixSymbol | sp.Identity | sp.ZeroMatrix), f"a {type(e)} leaf")
    return [(sp.Integer(1), 0)]


def own_bound(parts: list[tuple[sp.Expr, sp.Basic]], norms: list[sp.Symbol]) -> int:
    """The summation indices (with norms cleared) of a form, by this module's own count."""
    rows = []
    for c, e in parts:
        for c2, k in _monomials(e):
            for term in sp.Add.make_args(sp.expand(c * c2)):
                powers = term.as_powers_dict()
                rows.append((k, [int(powers.get(nu, 0)) for nu in norms]))
    clear = [max([0] + [-r[1][i] for r in rows]) for i in range(len(norms))]
    return max([1] + [k + sum(e + cl for e, cl in zip(es, clear, strict=True)) for k, es in rows])


# -- explicit evaluation ---------------------------------------------------------------------


def explicit_zero(parts: list[tuple[sp.Expr, sp.Basic]], dim: int, decl: dict[str, Any]) -> bool:
    """Whether the form vanishes identically at ``n = dim`` (symbolic explicit entries)."""
    total = sp.MatAdd(*[sp.MatMul(c, e) for c, e in parts]).xreplace({N_SYM: dim})
    env: dict[sp.Basic, sp.Basic] = {}
    for s in total.free_symbols:
        if isinstance(s, sp.MatrixSymbol):
            info = decl["objects"].get(s.name, {})
            r, c = int(s.shape[0]), int(s.shape[1])
            sym = info.get("symmetric", False)
            env[s] = sp.Matrix(
                r,
                c,
                lambda i, j, s=s, sym=sym: sp.Symbol(
                    f"{s.name}_{min(i, j)}_{max(i, j)}" if sym else f"{s.name}_{i}_{j}"
                ),
            )
    value = total.xreplace(env)
    for name, vec in decl["norms"].items():
        nu = sp.Symbol(name, positive=True)
        v = next((m for k, m in env.items() if k.name == vec), None)
        if v is not None:
            value = value.xreplace({nu: (v.T * v)[0, 0]})
    value = sp.Matrix(value.doit())[0, 0] if value.is_Matrix else value
    return bool(sp.cancel(sp.together(value)) == 0)


def points_zero(parts: list[tuple[sp.Expr, sp.Basic]], dim: int, decl: dict[str, Any]) -> bool:
    """Exact rational points (symmetric / PD as declared): the form is zero at each."""
    rnd = random.Random(dim)
    total = sp.MatAdd(*[sp.MatMul(c, e) for c, e in parts]).xreplace({N_SYM: dim})
    for _ in range(3):
        env: dict[sp.Basic, sp.Basic] = {}
        for s in total.free_symbols:
            if isinstance(s, sp.MatrixSymbol):
                info = decl["objects"].get(s.name, {})
                r, c = int(s.shape[0]), int(s.shape[1])
                m = sp.Matrix(r, c, lambda i, j: sp.Rational(rnd.randint(-5, 5), 3))
                if info.get("definite"):
                    m = m * m.T + sp.eye(r)
                elif info.get("symmetric"):
                    m = m + m.T
                env[s] = m
            elif isinstance(s, sp.Symbol):
                env[s] = sp.Rational(rnd.randint(1, 5), 7)
        value = sp.Matrix(total.xreplace(env).doit())
        if value[0, 0] != 0:
            return False
    return True


def replay_identity(rec: dict[str, Any], decl: dict[str, Any]) -> None:
    """Re-check an identity record (substitutions, changes of variables, dimension)."""
    parts = [(parse(c), parse(e)) for c, e in rec["form"]]
    for sub in rec["substitutions"]:
        value = parse(sub["value"])
        var = sp.MatrixSymbol(sub["var"], *value.shape)
        parts = [(c, e.xreplace({var: value})) for c, e in parts]
    for ch in rec["changes_of_variables"]:
        X = parse(ch["X"])
        v = next(
            (s for _, e in parts for s in e.free_symbols if getattr(s, "name", "") == ch["v"]),
            None,
        )
        _require(v is not None, f"change of variables of an absent {ch['v']}")
        w = sp.MatrixSymbol(ch["w"], *v.shape)  # type: ignore[union-attr]
        parts = [(c, e.xreplace({v: X * w})) for c, e in parts]
    norms = sorted(
        {s for c, e in parts for s in (sp.sympify(c).free_symbols | e.free_symbols)}
        & {sp.Symbol(k, positive=True) for k in decl["norms"]},
        key=str,
    )
    if "reduced" in rec:
        # inverses were cancelled (X X^-1 = I): the reduced form must agree with the
        # substituted one exactly at explicit dimensions, then carries the all-n argument
        reduced = [(parse(c), parse(e)) for c, e in rec["reduced"]]
        _require(not any(e.has(sp.Inverse) for _, e in reduced), "the reduced form has inverses")
        both = parts + [(-c, e) for c, e in reduced]
        for dim in (1, 2, 3):
            _require(points_zero(both, dim, decl), f"the cancellation differs at n = {dim}")
        parts = reduced
    dimension = rec["dimension"]
    _require(type(dimension) is int and 1 <= dimension <= 12, "the dimension is not 1..12")
    _require(own_bound(parts, norms) <= dimension, "the recorded dimension is too small")
    _require(explicit_zero(parts, dimension, decl), "the form is not zero at that dimension")


# -- signs and PSD reasons -------------------------------------------------------------------


def _covers(pieces: list[sp.Expr], closed: list[bool], p: sp.Symbol, rng: dict[str, Any]) -> bool:
    """The images of the pieces (p >= 0 when closed, p > 0 otherwise) cover the range."""
    lo = None if rng["lo"] is None else sp.Rational(str(Fraction(rng["lo"])))
    hi = None if rng["hi"] is None else sp.Rational(str(Fraction(rng["hi"])))
    ends = []
    for f, z in zip(pieces, closed, strict=True):
        if not f.has(p):
            ends.append((f, f, True, True))
            continue
        a, b = f.subs(p, 0), sp.limit(f, p, sp.oo)
        q = sp.Symbol("_q", positive=True)
        inc = sp.simplify(sp.diff(f, p).subs(p, q))
        _require(inc.is_positive or (-inc).is_positive, "a piece is not monotone")
        lo_f, hi_f, lo_c, hi_c = (a, b, z, False) if b > a else (b, a, False, z)
        ends.append((lo_f, hi_f, lo_c, hi_c))

    def inside(x: sp.Expr) -> bool:
        return any(
            (lf < x or (lf == x and lc)) and (x < hf or (x == hf and hc)) for lf, hf, lc, hc in ends
        )

    probes = [sp.Rational(k, 7) for k in range(-70, 71)]
    probes += [x for x in (lo, hi) if x is not None]
    for x in probes:
        in_range = (lo is None or x > lo or (x == lo and rng["lo_closed"])) and (
            hi is None or x < hi or (x == hi and rng["hi_closed"])
        )
        if in_range and not inside(x):
            return False
    return True


def replay_sign(c: sp.Expr, sign: str, argument: list[dict[str, str]], rng: dict[str, Any]) -> None:
    """Re-check that ``c`` is positive (``pos``) or nonnegative over the scalar ranges."""
    c = sp.sympify(c)
    if c.is_Number:
        _require((c > 0) if sign == "pos" else (c >= 0), f"the number {c} has the wrong sign")
        return
    by_name = {s.name: s for s in c.free_symbols}
    pieces: dict[str, list[tuple[sp.Expr, bool]]] = {}
    for piece in argument:
        closed = set(filter(None, piece["_closed"].split(",")))
        subs = {by_name[k]: parse(v) for k, v in piece.items() if k != "_closed"}
        params = sorted({q for f in subs.values() for q in f.free_symbols}, key=str)
        num, den = sp.fraction(sp.together(c.xreplace(subs)))
        pn, pd_ = sp.Poly(sp.expand(num), *params), sp.Poly(sp.expand(den), *params)
        idx = [i for i, q in enumerate(params) if q.name in closed]
        free = [m for m, x in pd_.terms() if x != 0 and all(m[i] == 0 for i in idx)]
        flip = 1 if all(x >= 0 for x in pd_.coeffs()) else -1
        _require(all(flip * x >= 0 for x in pd_.coeffs()) and free, "a denominator changes sign")
        _require(all(flip * x >= 0 for x in pn.coeffs()), "a numerator changes sign")
        if sign == "pos":
            _require(
                any(flip * x > 0 and all(m[i] == 0 for i in idx) for m, x in pn.terms()),
                "a numerator may vanish",
            )
        for k, f in subs.items():
            q = next(iter(f.free_symbols), None)
            pieces.setdefault(k.name, []).append((f, q is not None and q.name in closed))
    for name in by_name:
        _require(name.startswith("|") or name in pieces, f"no sign argument for {name}")
    for name, fs in pieces.items():
        if name.startswith("|"):
            continue  # a norm |v|^2 > 0 (v declared nonzero)
        q = next((s for f, _ in fs for s in f.free_symbols), sp.Symbol("_p"))
        _require(
            _covers([f for f, _ in fs], [z for _, z in fs], q, rng[name]),
            f"the pieces do not cover the range of {name}",
        )


def replay_psd(
    M: sp.Basic, why: str, term: dict[str, Any], decl: dict[str, Any], th: dict[str, Any]
) -> bool:
    """Whether the reason makes M PSD (ReplayError if not); returns whether it makes M PD."""
    if why == "identity":
        _require(isinstance(M, sp.Identity), f"{M} is not the identity")
        return True
    if why.endswith("declared"):
        info = decl["objects"].get(getattr(M, "name", ""), {})
        _require(info.get("definite") in ("pd", "psd"), f"{M} is not declared definite")
        return bool(info["definite"] == "pd")
    if why.startswith("assumption"):
        match = [strict for a, strict in th["assumptions"] if _same(a, M)]
        _require(match, f"{M} is not an assumption")
        return any(match)
    if why == "sum of PSD parts":
        total = sp.MatAdd(*[sp.MatMul(parse(p["c"]), parse(p["N"])) for p in term["psd_by"]])
        u = sp.MatrixSymbol("_cu", M.shape[0], 1)  # type: ignore[attr-defined]
        v = sp.MatrixSymbol("_cv", M.shape[1], 1)  # type: ignore[attr-defined]
        parts = [(sp.Integer(1), u.T * M * v), (sp.Integer(-1), u.T * total * v)]
        _require(explicit_zero(parts, own_bound(parts, []), decl), "the parts do not sum to M")
        strict = False
        for p in term["psd_by"]:
            replay_sign(parse(p["c"]), p["sign"], p["sign_argument"], th["ranges"])
            pd_part = replay_psd(parse(p["N"]), p["psd"], {}, decl, th)
            strict = strict or (pd_part and p["sign"] == "pos")
        return strict
    if why.startswith("power "):  # X^k of X > 0 (declared or assumed)
        base = M.arg if isinstance(M, sp.Inverse) else getattr(M, "base", None)
        info = decl["objects"].get(getattr(base, "name", ""), {})
        _require(
            info.get("definite") == "pd"
            or any(strict and _same(a, base) for a, strict in th["assumptions"]),
            f"the base of {M} is not positive definite",
        )
        return True
    if why.startswith("even power "):
        base = getattr(M, "base", None)
        info = decl["objects"].get(getattr(base, "name", ""), {})
        _require(
            isinstance(M, sp.MatPow) and int(M.exp) % 2 == 0 and info.get("symmetric"),
            f"{M} is not an even power of a symmetric matrix",
        )
        return False
    raise ReplayError(f"no replay rule for the reason {why!r}")


def replay_certificate(
    rec: dict[str, Any], lhs: sp.Basic, rhs: sp.Basic, decl: dict[str, Any], th: dict[str, Any]
) -> None:
    """Re-check a certificate record of ``lhs <= rhs`` (or ``<``)."""
    ident = rec["identity"]
    form = [(parse(c), parse(e)) for c, e in ident["form"]]
    _require(
        len(form) >= 2
        and form[0][0] == 1
        and _same(form[0][1], rhs)
        and form[1][0] == -1
        and _same(form[1][1], lhs),
        "the certificate is not about this step's sides",
    )
    _require(len(form) == 2 + len(rec["terms"]), "the terms do not match the identity")
    any_strict = False
    for (c_f, e_f), term in zip(form[2:], rec["terms"], strict=True):
        c, w, M = parse(term["c"]), parse(term["w"]), parse(term["M"])
        _require(c_f == -c and e_f.doit() == sp.MatMul(w.T, M, w).doit(), "a term differs")
        replay_sign(c, term["sign"], term["sign_argument"], th["ranges"])
        pd_m = replay_psd(M, term["psd"], term, decl, th)
        nonzero = isinstance(w, sp.MatrixSymbol) and decl["objects"][w.name]["nonzero"]
        any_strict = any_strict or (pd_m and term["sign"] == "pos" and nonzero)
    if rec["strict"]:
        _require(any_strict, "no term is strictly positive")
    replay_identity(ident, decl)


def replay_step(
    record: dict[str, Any], lhs: sp.Basic, relation: str, rhs: sp.Basic, decl: dict[str, Any]
) -> None:
    """Re-check the record of a verified step ``lhs RELATION rhs`` (ReplayError if not)."""
    kind = record.get("kind")
    if kind == "certificate":
        _require(relation in ("<=", "<"), "a certificate for an equality")
        _require(bool(record["strict"]) == (relation == "<"), "strictness differs")
        replay_certificate(record, lhs, rhs, decl, decl["theorem"])
        return
    _require(kind in ("identity", "equality"), f"no replay rule for a {kind!r} record")
    _require(kind == "identity" or relation == "<=", "an equality record for a strict step")
    form = [(parse(c), parse(e)) for c, e in record["form"]]
    first, second = (lhs, rhs) if kind == "identity" else (rhs, lhs)
    _require(
        len(form) == 2
        and (form[0][0], form[1][0]) == (1, -1)
        and _same(form[0][1], first)
        and _same(form[1][1], second),
        "the record is not about this step's sides",
    )
    replay_identity(record, decl)


def replay(records: dict[str, Any], document: dict[str, Any]) -> list[Replayed]:
    """Check every step record of a ``derive --json`` document against ``document``."""
    tree = _Tree(document)
    decl = _declarations(document, tree)
    doc_hash = sha256(document)
    out = []
    for step in records["steps"]:
        sid, verdict = str(step.get("id")), str(step.get("verdict"))
        rec = step.get("record") or {}
        try:
            _require(rec.get("derivation_sha256") == doc_hash, "recorded for another derivation")
            try:
                stmt = statement(document, sid)
            except KeyError as exc:
                raise ReplayError(f"the derivation has no step {sid}") from exc
            _require(
                rec.get("statement_sha256") == sha256(stmt),
                "bound to another statement (moved from another step, or edited)",
            )
            if verdict != "verified":
                out.append(Replayed(sid, verdict, "bound"))
                continue
            th = decl["theorems"][stmt["theorem"]]
            replay_step(
                rec,
                tree(stmt["lhs"]),
                stmt["relation"],
                tree(stmt["rhs"]),
                {**decl, "theorem": th},
            )
            out.append(Replayed(sid, verdict, "replayed"))
        except (ReplayError, ReprError) as exc:
            out.append(Replayed(sid, verdict, "rejected", str(exc)))
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            why = f"malformed record: {type(exc).__name__}: {exc}"
            out.append(Replayed(sid, verdict, "rejected", why))
    return out
