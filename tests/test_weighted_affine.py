"""The affine-family path of the workspace check, the effective-inertia facets and their lemma.

Oracles: numpy eigenvalues of matrices assembled by hand from Pinocchio's CRBA (never from
vimcert's formulas), and the proof kernel for the facet lemma (with a false variant).
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.derive_support import ROOT, derive_json, verdict_of
from vimcert.conditions import Gains
from vimcert.conditions.affine_family import AffineFamily, affine_form, basis_enclosure
from vimcert.conditions.base import active_joints, velocity_vertices
from vimcert.conditions.enclosure import certify_family
from vimcert.conditions.inertia_search import inertia_member
from vimcert.conditions.iss_weighted import WeightedIss
from vimcert.conditions.weighted_region import facet_radius
from vimcert.design.context import load_context


@pytest.fixture(scope="module")
def planar() -> object:
    return load_context("planar2", None, q_min=[-1.0, -1.0], q_max=[1.0, 1.0], vmax=2.0)


def _pin_H(ctx: object, q: np.ndarray) -> np.ndarray:
    robot = ctx.robot  # type: ignore[attr-defined]
    model = robot.model
    data = model.createData()
    out = []
    for row in q:
        M = pin.crba(model, data, robot.to_pinocchio_q(row))
        out.append(np.triu(M) + np.triu(M, 1).T)
    return np.array(out)


def test_affine_form_is_exact() -> None:
    def build(H: object, Hd: object) -> object:
        H, Hd = np.asarray(H, dtype=object), np.asarray(Hd, dtype=object)
        return np.array(
            [[Fraction(1, 3) + H[0, 0], H[0, 1] - Hd[1, 1] / 2], [H[0, 1] - Hd[1, 1] / 2, H[1, 1]]],
            dtype=object,
        )

    form = affine_form(build, 2)
    assert form.k == 2 and form.n == 2
    # C = [[1/3, 0], [0, 0]]: 1/3 is not a float; its rounding is bounded, not ignored
    assert form.const[0] == float(Fraction(1, 3)) and form.const_err[0] > 0.0
    assert abs(Fraction(form.const[0]) - Fraction(1, 3)) <= Fraction(form.const_err[0])
    # H_01 enters entry (0, 1) of the upper triangle with coefficient 1, Hdot_11 with -1/2
    assert form.lin_h[1, 1] == 1.0 and form.lin_d[1, 2] == -0.5


def _gains(D: tuple[float, float], eps: float, kappa: float, theta: float) -> Gains:
    return Gains(K0=30.0 * np.eye(2), D=np.diag(D), eps=eps, margin=kappa, theta=theta)


@settings(max_examples=6, deadline=None)
@given(
    st.floats(2.0, 20.0),
    st.floats(2.0, 20.0),
    st.floats(0.05, 1.0),
    st.floats(0.05, 0.8),
    st.floats(0.0, 2.0),
    st.integers(0, 10_000),
)
def test_affine_lower_bound_below_pinocchio_oracle(
    planar: object, d1: float, d2: float, eps: float, kappa: float, theta: float, seed: int
) -> None:
    """Over random boxes the certified lower bound never exceeds lambda_min at any point."""
    ctx = planar
    g = _gains((d1, d2), eps, kappa, theta)
    cond = WeightedIss(scale_e=np.array([0.25, 0.25]), scale_v=np.array([1.0, 4.0]))
    members = cond.members(g, ctx.dyn, ctx.ws)  # type: ignore[attr-defined]
    fam = AffineFamily([(m.affine, m.qd) for m in members], basis_enclosure(ctx.dyn))  # type: ignore[attr-defined]
    rng = np.random.default_rng(seed)
    half = rng.uniform(0.01, 0.4)
    c = rng.uniform(-1.0 + half, 1.0 - half, size=(4, 2))
    lower, _ = fam.lambda_min_lower(c - half, c + half)
    # the oracle: the unscaled matrices by hand from Pinocchio, scaled by S, at points
    for b in range(4):
        pts = c[b] + rng.uniform(-half, half, size=(32, 2))
        H = _pin_H(ctx, pts)
        for j, m in enumerate(members):
            v = m.qd
            eps_, K, D = g.eps, g.K0, g.D
            n = 2
            dq = 1e-6
            Hd = np.zeros_like(H)
            for i in range(n):  # Hdot = sum_i v_i dH/dq_i, by central differences of CRBA
                e = np.zeros(n)
                e[i] = dq
                Hd += v[i] * (_pin_H(ctx, pts + e) - _pin_H(ctx, pts - e)) / (2 * dq)
            S = np.diag(np.concatenate([cond.scale_e, cond.scale_v]))
            if j == 0:
                mats = [
                    np.block([[K + eps_ * D - 0.5 * K, eps_ * h], [eps_ * h, 0.5 * h]]) for h in H
                ]
            else:
                mats = [
                    np.block(
                        [
                            [
                                eps_ * K - kappa * K - theta * eps_**2 * np.eye(n),
                                -eps_ / 2 * hd - theta * eps_ * np.eye(n),
                            ],
                            [
                                -eps_ / 2 * hd - theta * eps_ * np.eye(n),
                                D - (eps_ + kappa) * h - hd / 2 - theta * np.eye(n),
                            ],
                        ]
                    )
                    for h, hd in zip(H, Hd)
                ]
            true = min(float(np.linalg.eigvalsh(S @ mm @ S)[0]) for mm in mats)
            assert lower[b, j] <= true + 1e-6 * (1.0 + abs(true))


def test_family_true_and_false_variants(planar: object) -> None:
    """A family shifted just above its minimum is certified; shifted below, it is not."""
    ctx = planar
    rng = np.random.default_rng(3)
    q = rng.uniform(ctx.ws.q_min, ctx.ws.q_max, size=(4000, 2))  # type: ignore[attr-defined]
    H = _pin_H(ctx, q)
    t_true = float(np.min(np.linalg.eigvalsh(H)[:, 0]))
    ones = np.ones(2)
    good = inertia_member(ctx.dyn, ones, 0.9 * t_true, None, 1.0)
    bad = inertia_member(ctx.dyn, ones, 1.02 * t_true, None, 1.0)
    lo, hi = ctx.ws.q_min, ctx.ws.q_max  # type: ignore[attr-defined]
    ok = certify_family([good], lo, hi, 0.0, tol=1e-3, budget_s=60, dyn=ctx.dyn)  # type: ignore[attr-defined]
    no = certify_family([bad], lo, hi, 0.0, tol=1e-3, budget_s=60, dyn=ctx.dyn)  # type: ignore[attr-defined]
    assert ok.certified
    assert not no.certified and no.worst_value is not None and no.worst_value < 0.0


def test_effective_inertia_against_pinocchio(planar: object) -> None:
    """The prepared t_i never exceed 1 / (H^-1)_ii at sampled states (Pinocchio CRBA)."""
    ctx = planar
    cond = WeightedIss.prepare(ctx, k_lo=30.0 * np.eye(2), tol=1e-3, budget_s=60)
    assert cond.t_eff is not None and cond.active is not None
    assert cond.active.tolist() == active_joints(ctx.dyn)  # type: ignore[attr-defined]
    q = np.random.default_rng(5).uniform(ctx.ws.q_min, ctx.ws.q_max, size=(3000, 2))  # type: ignore[attr-defined]
    inv = np.linalg.inv(_pin_H(ctx, q))
    t_true = np.min(1.0 / np.einsum("nii->ni", inv), axis=0)
    assert np.all(cond.t_eff <= t_true)
    # the facets it gives are never below the sigma facets of before
    ws = ctx.ws  # type: ignore[attr-defined]
    qd = 0.5 * (ws.q_min + ws.q_max)
    old, _ = facet_radius(
        30.0 * np.eye(2), cond.scale_v, cond.sigma, ws.q_min, ws.q_max, ws.v_max, qd
    )
    new, _ = facet_radius(
        30.0 * np.eye(2),
        cond.scale_v,
        cond.sigma,
        ws.q_min,
        ws.q_max,
        ws.v_max,
        qd,
        cond.t_eff,
    )
    assert new >= old


def test_every_joint_has_a_facet_also_one_h_does_not_depend_on() -> None:
    """The region promises the whole speed box: a tiny speed bound on joint 1 (a base joint,
    which H never depends on) binds; without it, another facet does (true and false variant)."""
    k, one = 100.0 * np.eye(3), np.ones(3)
    tiny = np.array([0.01, 1.0, 1.0])
    r_tiny, facet_tiny = facet_radius(k, one, 0.5, -one, one, tiny, 0 * one, np.ones(3))
    loose = np.array([2.0, 1.0, 1.0])
    r_one, facet_one = facet_radius(k, one, 0.5, -one, one, loose, 0 * one, np.ones(3))
    assert "joint 1" in facet_tiny and r_tiny == pytest.approx(1e-4)
    assert r_one == pytest.approx(1.0) and r_one > r_tiny and "joint 1" not in facet_one


def test_facet_lemma_verified_and_mutation_not(tmp_path: Path) -> None:
    src = (ROOT / "derivations" / "corrected_iss.py").read_text()
    assert (
        verdict_of(derive_json(ROOT / "derivations" / "corrected_iss.py"), "weighted-facet")
        == "proven"
    )
    bad_src = src.replace(
        'TF.start("facet-a", t_eff * edot.T', 'TF.start("facet-a", 2 * t_eff * edot.T'
    )
    assert bad_src != src
    bad = tmp_path / "corrected_iss_bad.py"
    bad.write_text(bad_src)
    doc = derive_json(bad)
    assert verdict_of(doc, "weighted-facet") != "proven"
    assert verdict_of(doc, "weighted-iss") == "proven"


def test_vertices_cover_active_joints(planar: object) -> None:
    ctx = planar
    verts = velocity_vertices(ctx.ws.v_max, active_joints(ctx.dyn))  # type: ignore[attr-defined]
    assert len(verts) == 2 ** sum(active_joints(ctx.dyn))  # type: ignore[attr-defined]
