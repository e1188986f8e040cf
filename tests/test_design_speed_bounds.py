"""The kinetic-energy speed bound (:func:`vimcert.conditions.weighted_region.kinetic_speed_gains`).

Oracles: the set the proof says holds every speed (sampled on its boundary, for stiffnesses
inside the envelope and inertias below the certified bounds), and an exact linear response
(matrix exponential, no vimcert code): on a heavily damped joint pushed one way and then
reversed, the peak speed reaches more than half of the bound, so a bound half as large is
caught, while the bound itself is never exceeded.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from vimcert.conditions import Gains
from vimcert.conditions.weighted_region import kinetic_speed_gains


def _spd(rng: np.random.Generator, n: int, floor: float) -> np.ndarray:
    a = rng.normal(size=(n, n))
    return a @ a.T + floor * np.eye(n)


def test_every_speed_the_proof_allows_is_inside_the_bound() -> None:
    rng = np.random.default_rng(11)
    for _ in range(25):
        n = int(rng.integers(1, 4))
        k_lo = _spd(rng, n, 1.0)
        k_hi = k_lo + _spd(rng, n, 0.0) * float(rng.uniform(0.0, 1.0))
        damping = _spd(rng, n, 0.5)
        hs = [_spd(rng, n, 0.2) for _ in range(3)]
        h_max = max(float(np.linalg.eigvalsh(h)[-1]) for h in hs)
        hinv = np.max([np.diag(np.linalg.inv(h)) for h in hs], axis=0)
        eps, c_gain, g_w = float(rng.uniform(0.0, 0.3)), float(rng.uniform(0.1, 3.0)), 1.0
        g = Gains(K0=k_lo, K_hi=k_hi, D=damping, eps=eps, margin=0.1, theta=1.0)
        vel = kinetic_speed_gains(g, h_max, hinv, c_gain, g_w)
        assert vel is not None
        a = k_lo + eps * damping - eps**2 * h_max * np.eye(n)
        sets = [k_lo] + ([a] if np.linalg.eigvalsh(a)[0] > 0 else [])
        for _ in range(200):
            # a position in both ultimate sets, a stiffness and a disturbance |d| <= 1
            e = rng.normal(size=n)
            e /= max(math.sqrt(e @ m @ e) / r for m, r in zip(sets, [g_w, c_gain], strict=False))
            k = k_lo + float(rng.uniform()) * (k_hi - k_lo)
            d = rng.normal(size=n)
            d *= float(rng.uniform()) / np.linalg.norm(d)
            f = d - k @ e
            # a speed on the boundary of {v^T D v <= v^T f}, where Tdot >= 0 is possible
            dh = np.linalg.inv(scipy.linalg.sqrtm(damping).real)
            u = rng.normal(size=n)
            v = (
                np.linalg.solve(damping, f) / 2
                + dh @ u / np.linalg.norm(u) * np.linalg.norm(dh @ f) / 2
            )
            for h in hs:
                # the largest |v_i| on the kinetic-energy level set through v, for this H
                top = np.sqrt((v @ h @ v) * np.diag(np.linalg.inv(h)))
                assert np.all(top <= np.asarray(vel) * (1 + 1e-9))


def _reversal_peak(h: float, dmp: float, k: float, t_r: float, horizon: float) -> float:
    """Peak speed of ``h e'' + dmp e' + k e = d`` from rest, ``d = 1`` then ``-1`` at ``t_r``."""
    a = np.array([[0.0, 1.0], [-k / h, -dmp / h]])
    b = np.array([0.0, 1.0 / h])
    aug = np.zeros((3, 3))
    aug[:2, :2], aug[:2, 2] = a, b
    dt = horizon / 20000
    step = scipy.linalg.expm(aug * dt)  # exact for a piecewise constant input
    x, peak = np.zeros(2), 0.0
    for i in range(20000):
        u = 1.0 if i * dt < t_r else -1.0
        x = step[:2, :2] @ x + step[:2, 2] * u
        peak = max(peak, abs(x[1]))
    return peak


def test_a_halved_bound_is_caught_by_an_exact_reversal() -> None:
    h, dmp, k = 0.5, 40.0, 100.0  # overdamped: poles about -2.5 and -77.5 1/s
    # the true position reach of |d| <= 1 is 1/k (a positive impulse response), so the
    # energy ball e^T k e <= g_w^2 with g_w = 1/sqrt(k) is a valid ultimate set
    g = Gains(K0=k * np.eye(1), D=dmp * np.eye(1), eps=0.0, margin=0.1, theta=1.0)
    vel = kinetic_speed_gains(g, h, np.array([1.0 / h]), 1e6, 1.0 / math.sqrt(k))
    assert vel is not None
    peak = _reversal_peak(h, dmp, k, t_r=3.0, horizon=4.0)
    assert peak <= vel[0]
    assert peak > 0.5 * vel[0], (peak, vel)  # the false variant (bound / 2) is caught
    # a constant push alone stays near 1/dmp: the reversal is what reaches the bound
    assert _reversal_peak(h, dmp, k, t_r=10.0, horizon=4.0) < 0.55 * vel[0]


def test_the_shaped_level_holds_every_speed_the_proof_allows_and_is_tighter() -> None:
    # H(q) <= H_up (the certified matrix bound): the level through the set's shape must
    # still hold every speed on the boundary of {v^T D v <= v^T f}, for inertias below H_up
    rng = np.random.default_rng(5)
    tighter = 0
    for _ in range(25):
        n = int(rng.integers(1, 4))
        k_lo = _spd(rng, n, 1.0)
        k_hi = k_lo + _spd(rng, n, 0.0) * float(rng.uniform(0.0, 1.0))
        damping = _spd(rng, n, 0.5)
        h_up = _spd(rng, n, 0.5)
        # inertias below h_up: h_up minus a PSD part (kept positive definite)
        hs = []
        for _ in range(3):
            low = _spd(rng, n, 0.0)
            low *= 0.9 * float(np.linalg.eigvalsh(h_up)[0]) / float(np.linalg.eigvalsh(low)[-1])
            hs.append(h_up - low)
        hs.append(h_up)
        h_max = float(np.linalg.eigvalsh(h_up)[-1])
        hinv = np.max([np.diag(np.linalg.inv(h)) for h in hs], axis=0)
        eps, c_gain, g_w = float(rng.uniform(0.0, 0.3)), float(rng.uniform(0.1, 3.0)), 1.0
        g = Gains(K0=k_lo, K_hi=k_hi, D=damping, eps=eps, margin=0.1, theta=1.0)
        plain = kinetic_speed_gains(g, h_max, hinv, c_gain, g_w)
        vel = kinetic_speed_gains(g, h_max, hinv, c_gain, g_w, h_upper=h_up)
        assert vel is not None and plain is not None
        assert np.all(np.asarray(vel) <= np.asarray(plain) * (1 + 1e-12))
        tighter += bool(np.any(np.asarray(vel) < 0.95 * np.asarray(plain)))
        a = k_lo + eps * damping - eps**2 * h_max * np.eye(n)
        sets = [k_lo] + ([a] if np.linalg.eigvalsh(a)[0] > 0 else [])
        dh = np.linalg.inv(scipy.linalg.sqrtm(damping).real)
        for _ in range(200):
            e = rng.normal(size=n)
            e /= max(math.sqrt(e @ m @ e) / r for m, r in zip(sets, [g_w, c_gain], strict=False))
            k = k_lo + float(rng.uniform()) * (k_hi - k_lo)
            d = rng.normal(size=n)
            d *= float(rng.uniform()) / np.linalg.norm(d)
            f = d - k @ e
            u = rng.normal(size=n)
            v = (
                np.linalg.solve(damping, f) / 2
                + dh @ u / np.linalg.norm(u) * np.linalg.norm(dh @ f) / 2
            )
            for h in hs:
                top = np.sqrt((v @ h @ v) * np.diag(np.linalg.inv(h)))
                assert np.all(top <= np.asarray(vel) * (1 + 1e-9))
    assert tighter >= 5  # the shape is used, not only the old level


def test_a_wrong_matrix_bound_is_caught_by_the_boundary_samples() -> None:
    # the false variant: a claimed H_up below the inertia the loop has (H = 2 H_up) gives a
    # level that a speed on the boundary of the set exceeds
    k_lo, damping = np.diag([100.0, 60.0]), np.diag([80.0, 10.0])
    h = np.array([[1.2, 0.4], [0.4, 0.3]])
    g = Gains(K0=k_lo, D=damping, eps=0.0, margin=0.1, theta=1.0)
    hinv = np.diag(np.linalg.inv(h))
    h_max = float(np.linalg.eigvalsh(h)[-1])
    wrong = kinetic_speed_gains(g, 10 * h_max, hinv, 1e6, 0.01, h_upper=0.5 * h)
    assert wrong is not None
    dh = np.linalg.inv(scipy.linalg.sqrtm(damping).real)
    worst = 0.0
    for f in (np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.7, 0.7])):
        for ang in np.linspace(0, 2 * np.pi, 73):
            u = np.array([math.cos(ang), math.sin(ang)])
            v = np.linalg.solve(damping, f) / 2 + dh @ u * np.linalg.norm(dh @ f) / 2
            worst = max(worst, float(np.max(np.sqrt((v @ h @ v) * hinv) / np.asarray(wrong))))
    assert worst > 1.0
