"""The weighted certificate: kernel-verified derivation (a mutation is not), and its check."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.derive_support import ROOT, derive_json, verdict_of
from vimcert.conditions import Gains, StateBatch, WeightedIss, get_condition, names


@pytest.mark.slow
def test_weighted_derivation_verified_and_mutation_refuted(tmp_path: Path) -> None:
    src = (ROOT / "derivations" / "corrected_iss.py").read_text()
    good = derive_json(ROOT / "derivations" / "corrected_iss.py")
    assert verdict_of(good, "weighted-iss") == "proven"
    # the false variant: a disturbance term 4x too small (4 theta -> 16 theta)
    bad_src = src.replace("d.T * d / (4 * theta)", "d.T * d / (16 * theta)")
    assert bad_src != src
    bad = tmp_path / "corrected_iss_bad.py"
    bad.write_text(bad_src)
    doc = derive_json(bad)
    assert verdict_of(doc, "weighted-iss") != "proven"
    assert verdict_of(doc, "corrected-iss") == "proven"  # the untouched theorem still is


def test_registry_lists_weighted_as_designable() -> None:
    assert "iss-weighted" in names(designable=True)
    assert "paper-eq12" not in names(designable=True)
    assert get_condition("iss-weighted").parameter == "eps"


def _by_hand(g: Gains, H: np.ndarray, Hd: np.ndarray) -> float:
    """Unscaled P - c_P W and Q_w - kappa W - theta G^T G by hand (no vimcert formulas)."""
    n, eps, K, D = g.n, g.eps, g.K0, g.D
    assert eps is not None and g.theta is not None
    N = H.shape[0]
    eye = np.eye(n)
    P = np.zeros((N, 2 * n, 2 * n))
    Q = np.zeros((N, 2 * n, 2 * n))
    P[:, :n, :n] = K + eps * D - 0.5 * K
    P[:, :n, n:] = P[:, n:, :n] = eps * H
    P[:, n:, n:] = 0.5 * H
    Q[:, :n, :n] = (eps - g.mu - g.margin) * K - g.theta * eps**2 * eye
    Q[:, :n, n:] = Q[:, n:, :n] = -eps / 2 * Hd - g.theta * eps * eye
    Q[:, n:, n:] = D - (eps + g.margin) * H - Hd / 2 - g.theta * eye
    return float(min(np.linalg.eigvalsh(P)[:, 0].min(), np.linalg.eigvalsh(Q)[:, 0].min()))


@pytest.mark.parametrize("seed", range(6))
def test_margin_sign_matches_independent_oracle(seed: int) -> None:
    # the scaled (congruent) margin has the sign of the unscaled one: true and false cases
    rng = np.random.default_rng(seed)
    n = 2
    A = rng.normal(size=(20, n, n))
    H = A @ np.swapaxes(A, 1, 2) + 0.05 * np.eye(n)
    B = rng.normal(size=(20, n, n))
    Hd = B + np.swapaxes(B, 1, 2)
    d = float(rng.uniform(0.5, 20.0))
    g = Gains(K0=50 * np.eye(n), D=d * np.eye(n), eps=0.3, margin=0.1, theta=0.2)
    s = StateBatch(q=np.zeros((20, n)), qd=np.zeros((20, n)), H=H, Hdot=Hd)
    cond = WeightedIss(np.array([0.125, 0.125]), np.array([1.0, 2.0]))
    scaled = float(np.min(cond.margin(s, g)))
    assert (scaled >= 0) == (_by_hand(g, H, Hd) >= 0)
