"""Design on planar2: certified gains hold at random states (independent numpy), are minimal."""

from __future__ import annotations

import numpy as np
import pytest

from vimcert.conditions import Gains
from vimcert.conditions.vertex import vertex_certify
from vimcert.design import DesignSpec, design_gains
from vimcert.design.context import load_context
from vimcert.errors import InfeasibleDesign


@pytest.fixture(scope="module")
def ctx() -> object:
    return load_context("planar2")


def _random_states(
    ctx: object, count: int = 10_000, seed: int = 11
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ws = ctx.ws  # type: ignore[attr-defined]
    rng = np.random.default_rng(seed)
    q = rng.uniform(ws.q_min, ws.q_max, size=(count, ws.n))
    qd = rng.uniform(-ws.v_max, ws.v_max, size=(count, ws.n))
    qd[: count // 2] = np.sign(qd[: count // 2]) * ws.v_max  # half at the velocity vertices
    H = ctx.dyn.H_batch(q)  # type: ignore[attr-defined]
    Hd = ctx.dyn.Hdot_batch(q, qd)  # type: ignore[attr-defined]
    return q, H, Hd


def _iss_min(g: Gains, H: np.ndarray, Hd: np.ndarray) -> float:
    """P and Q by hand (no vimcert.conditions code), worst rate Kdot = 2 mu K."""
    n = g.n
    N = H.shape[0]
    P = np.zeros((N, 2 * n, 2 * n))
    Q = np.zeros((N, 2 * n, 2 * n))
    eps, K, D = g.eps, g.K0, g.D
    assert eps is not None
    P[:, :n, :n] = K + eps * D
    P[:, :n, n:] = eps * H
    P[:, n:, :n] = eps * H
    P[:, n:, n:] = H
    Q[:, :n, :n] = (eps - g.mu) * K
    Q[:, :n, n:] = -eps / 2 * Hd
    Q[:, n:, :n] = -eps / 2 * Hd
    Q[:, n:, n:] = D - eps * H - Hd / 2
    return float(min(np.linalg.eigvalsh(P)[:, 0].min(), np.linalg.eigvalsh(Q)[:, 0].min()))


@pytest.fixture(scope="module")
def iss_design(planar2_iss_design: object) -> object:
    # DesignSpec("iss", k_min=(180, 120), objective="damping-only", margin=0.01) on
    # planar2, designed once for the session
    return planar2_iss_design


@pytest.fixture(scope="module")
def eq34_design(ctx: object) -> object:
    spec = DesignSpec("paper-eq34", k_min=(1.0,), alpha=0.75, budget_s=30)
    return design_gains(spec, context=ctx)  # type: ignore[arg-type]


def test_iss_design_certified_and_holds_at_random_states(ctx: object, iss_design: object) -> None:
    res = iss_design
    assert res.certified and res.status == "certified"  # type: ignore[attr-defined]
    g = res.gains  # type: ignore[attr-defined]
    _, H, Hd = _random_states(ctx)
    assert _iss_min(g, H, Hd) >= g.margin
    assert res.iss is not None and res.iss.gamma > 0 and res.iss.d_max > 0  # type: ignore[attr-defined]
    assert res.solvers["clarabel"]["status"] == "optimal"  # type: ignore[attr-defined]
    assert res.solvers["scs"]["objective"] == pytest.approx(
        res.solvers["clarabel"]["objective"], rel=1e-3
    )  # type: ignore[attr-defined]


def test_iss_design_is_minimal(ctx: object, iss_design: object) -> None:
    g = iss_design.gains  # type: ignore[attr-defined]
    cond = __import__("vimcert.conditions", fromlist=["IssCertificate"]).IssCertificate()
    assert cond.certify(g, ctx.dyn, ctx.ws, tol=1e-3, budget_s=20).certified  # type: ignore[attr-defined]
    smaller = g.scaled(d=0.98)
    assert not cond.certify(smaller, ctx.dyn, ctx.ws, tol=1e-3, budget_s=20).certified  # type: ignore[attr-defined]
    # and the exact vertex oracle agrees on both
    assert vertex_certify(cond, g, ctx.dyn, ctx.ws).holds  # type: ignore[attr-defined]
    assert not vertex_certify(cond, smaller, ctx.dyn, ctx.ws).holds  # type: ignore[attr-defined]


def test_eq34_design_holds_at_random_states_and_is_minimal(
    ctx: object, eq34_design: object
) -> None:
    res = eq34_design
    assert res.certified  # type: ignore[attr-defined]
    g = res.gains  # type: ignore[attr-defined]
    _, _, Hd = _random_states(ctx)
    G = (1 - g.alpha) / 2 * g.K0 + g.D
    assert np.linalg.eigvalsh(G - Hd / 2)[:, 0].min() >= 0
    from vimcert.conditions import PaperEq34

    smaller = g.scaled(d=0.98)
    assert not PaperEq34().certify(smaller, ctx.dyn, ctx.ws, tol=1e-3, budget_s=20).certified  # type: ignore[attr-defined]
    assert res.eq12 is not None and res.eq12.certified  # type: ignore[attr-defined]
    assert any("alpha -> 0" in n for n in res.notes)  # type: ignore[attr-defined]


def test_alpha_search_favours_small_alpha(ctx: object) -> None:
    """With a stiffness floor, eq37/34 designs get cheaper as alpha -> 0 (the paper's flaw)."""
    spec = DesignSpec("paper-eq34", k_min=(2.0,), budget_s=20, max_iterations=1)
    res = design_gains(spec, context=ctx)  # type: ignore[arg-type]
    objs = [row["objective"] for row in res.table]
    alphas = [row["alpha"] for row in res.table]
    assert alphas == sorted(alphas)
    assert objs[0] < objs[-1]
    assert res.parameter <= 0.5


def test_rate_caps_alpha(ctx: object) -> None:
    spec = DesignSpec("paper-eq34", k_min=(1.0,), mu=1.0, budget_s=20, max_iterations=1)
    res = design_gains(spec, context=ctx)  # type: ignore[arg-type]
    assert max(row["alpha"] for row in res.table) <= 1 / 3 + 1e-12
    with pytest.raises(InfeasibleDesign, match=r"Eq. \(12\) binds"):
        design_gains(DesignSpec("paper-eq34", alpha=0.5, mu=1.0), context=ctx)  # type: ignore[arg-type]


def test_full_structure_and_lambda_max(ctx: object) -> None:
    spec = DesignSpec(
        "iss",
        structure="full",
        objective="lambda-max",
        k_min=(50.0,),
        eps=0.05,
        margin=0.01,
        budget_s=20,
    )
    res = design_gains(spec, context=ctx)  # type: ignore[arg-type]
    assert res.certified
    _, H, Hd = _random_states(ctx, 2000)
    assert _iss_min(res.gains, H, Hd) >= 0.01


def test_infeasible_damping_cap_names_the_binding_constraint(ctx: object) -> None:
    spec = DesignSpec("iss", k_min=(180.0, 120.0), d_max=0.2, margin=0.01, budget_s=20)
    with pytest.raises(InfeasibleDesign) as info:
        design_gains(spec, context=ctx)  # type: ignore[arg-type]
    msg = info.value.message
    assert "damping cap" in msg and "binds" in msg and "largest certifiable speed bound" in msg
    # the suggested vmax is computed: designing at it succeeds
    v = float(msg.split("vmax = ")[-1].split(" ")[0])
    assert 0 < v < 2.0
    ok = design_gains(spec, robot="planar2", vmax=v)
    assert ok.certified


def test_infeasible_margin(ctx: object) -> None:
    spec = DesignSpec("iss", k_min=(180.0, 120.0), margin=5.0, eps=0.1, budget_s=10)
    with pytest.raises(InfeasibleDesign, match="margin binds"):
        design_gains(spec, context=ctx)  # type: ignore[arg-type]


def test_eq37_design_certified_minimal_and_vmax_closed_form(ctx: object) -> None:
    from vimcert.conditions import PaperEq37
    from vimcert.design import largest_vmax

    res = design_gains(DesignSpec("paper-eq37", k_min=(1.0,), alpha=0.5, budget_s=20), context=ctx)  # type: ignore[arg-type]
    assert res.certified
    g = res.gains
    c_H = res.certificate.detail["c_H"]
    assert c_H == pytest.approx(0.25 * (1 + np.sqrt(2)), rel=0.02)  # planar2-tips closed form
    # independent pointwise re-check of (37) at 10k states: lambda_min(G) >= 1/2 sum ||dH_i|| ||qd||
    ws = ctx.ws  # type: ignore[attr-defined]
    rng = np.random.default_rng(5)
    q = rng.uniform(ws.q_min, ws.q_max, size=(10_000, 2))
    qd = rng.uniform(-ws.v_max, ws.v_max, size=(10_000, 2))
    dH = ctx.dyn.dH_batch(q)  # type: ignore[attr-defined]
    rhs = 0.5 * np.linalg.norm(dH, ord=2, axis=(-2, -1)).sum(axis=1) * np.linalg.norm(qd, axis=1)
    lam = np.linalg.eigvalsh(0.25 * g.K0 + g.D)[0]
    assert np.all(lam >= rhs)
    cond = PaperEq37(c_H=c_H)
    assert not cond.certify(g.scaled(d=0.98), ctx.dyn, ws).certified  # type: ignore[attr-defined]
    vr = largest_vmax(cond, g, ctx.dyn, ws, budget_s=10)  # type: ignore[attr-defined]
    closed = 2 * lam / (c_H * np.sqrt(2))
    assert vr.certified_vmax <= closed <= vr.refuted_vmax
    assert vr.certified_vmax == pytest.approx(closed, rel=0.03)
