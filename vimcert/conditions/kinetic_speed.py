"""Per-joint speed bounds from the kinetic energy (the speed rows of :mod:`.weighted_region`).

A damped arm moves at about ``|d| / D``; the energy sets of the weighted certificate bound
the speed only through the position energy as well. The bound here uses the speed's own
energy ``T = 1/2 e'^T H e'`` with the spring force bounded over the certified position sets
(:func:`kinetic_speed_gains`).
"""

from __future__ import annotations

import math

import numpy as np

from vimcert.conditions.base import Gains

__all__ = ["SPEED_ROUND_UP", "kinetic_speed_gains"]

#: Relative safety factor on float-computed scalar bounds (a few ulps would do); the
#: weighted region's formulas use the same one.
SPEED_ROUND_UP = 1.0 + 1e-9
_UP = SPEED_ROUND_UP


def kinetic_speed_gains(
    gains: Gains,
    h_max: float,
    hinv: np.ndarray,
    c_gain: float,
    g_w: float,
    h_upper: np.ndarray | None = None,
) -> list[float] | None:
    """Per-joint speed gains from the kinetic energy, with the spring force bounded.

    The energy sets above bound the speed through the position energy as well, so their
    speed bounds are about ``sqrt(K/H)`` times the position bound; a damped arm moves at
    about ``|d| / D``. This bound uses only the speed's own energy ``T = 1/2 e'^T H e'``:
    with ``qdot_d = 0`` and the Coriolis term's passivity (``e'^T (Hdot/2 - C) e' = 0``),
    exactly ``Tdot = e'^T f - e'^T D_s e'`` with ``f = d - K(t) e``, ``D_s = (D + D^T)/2``.
    So ``Tdot < 0`` unless ``|D_s^{1/2} e'| <= phi``, ``phi >= |D_s^{-1/2} f|``, and there
    ``T <= phi^2 h_max / (2 lambda_min(D_s))``: the sublevel set of T at that level attracts
    every trajectory that keeps ``e`` in the ultimate set, and holds one from rest at every
    time. Inside it ``|e'_i| <= sqrt(2 T (H^-1)_ii)``, ``(H(q)^-1)_ii <= hinv_i``.

    ``phi / ||d||_inf`` is ``1 / sqrt(lambda_min D_s)`` (the disturbance) plus the spring
    force ``|D_s^{-1/2} K e|`` over the positions of the ultimate set: ``e^T A e <= c_gain^2
    |d|^2`` (:func:`sublevel_gains`) and ``e^T K_lo e <= g_w^2 |d|^2`` (the energy ball),
    each giving ``|D_s^{-1/2} K_lo e| <= r ||D_s^{-1/2} K_lo M^{-1/2}||`` exactly, and
    ``K(t) - K_lo <= K_hi - K_lo`` the rest. None when ``D_s`` is not positive definite.

    With a certified ``H(q) <= h_upper`` (:mod:`.speed_inertia`) the level is also bounded
    through the set's shape: ``Tdot >= 0`` means ``|y - c/2| <= |c|/2`` for ``y = D_s^{1/2}
    e'``, ``c = D_s^{-1/2} f``, and ``2T <= y^T M y`` with ``M = D_s^{-1/2} h_upper
    D_s^{-1/2}``, so ``2T <= (|M^{1/2} c| / 2 + ||M^{1/2}|| |c| / 2)^2``, with ``|M^{1/2} c|``
    bounded like ``|c|`` (disturbance plus spring) through ``M^{1/2} D_s^{-1/2}``. Each
    joint takes the smaller level.

    Examples
    --------
    >>> g = Gains(K0=np.eye(1), D=4.0 * np.eye(1), eps=0.0, margin=0.1, theta=1.0)
    >>> v = kinetic_speed_gains(g, 1.0, np.array([1.0]), 1.0, 1.0)
    >>> round(v[0], 6)   # phi = 1/2 + 1/2, T <= 1/8: |e'| <= 1/2
    0.5
    """
    d_s = 0.5 * (gains.D + gains.D.T)
    eig_d = np.linalg.eigvalsh(d_s)
    lam_d = float(eig_d[0]) - 1e-12 * float(np.max(np.abs(eig_d)))
    if not lam_d > 0:
        return None
    d_half = _inv_sqrt(d_s)
    k_lo = gains.k_lo
    radii = [(k_lo, g_w)]
    if gains.eps is not None:
        n = k_lo.shape[0]
        eps = float(gains.eps)
        a = k_lo + eps * 0.5 * (gains.D + gains.D.T) - eps**2 * h_max * _UP * np.eye(n)
        if np.linalg.eigvalsh(a)[0] > 1e-9 * max(float(np.linalg.eigvalsh(a)[-1]), 1.0):
            radii.append((a, c_gain))
    spread = max(float(np.linalg.eigvalsh(gains.k_hi - k_lo)[-1]), 0.0)
    spring = math.inf
    for m, r in radii:
        m_half = _inv_sqrt(m)
        lo = float(np.linalg.norm(d_half @ k_lo @ m_half, 2)) * r
        rest = spread * r * float(np.linalg.norm(m_half, 2)) / math.sqrt(lam_d)
        spring = min(spring, (lo + rest) * _UP)
    phi = (1.0 / math.sqrt(lam_d) + spring) * _UP
    t_max = phi**2 * h_max / lam_d * _UP  # twice the kinetic energy per |d|^2
    if h_upper is not None:
        t_max = min(t_max, _shaped_level(d_half, k_lo, np.asarray(h_upper), radii, spread, phi))
    return [float(math.sqrt(t_max * h) * _UP) for h in np.asarray(hinv, dtype=float)]


def _shaped_level(
    d_half: np.ndarray,
    k_lo: np.ndarray,
    h_upper: np.ndarray,
    radii: list[tuple[np.ndarray, float]],
    spread: float,
    phi: float,
) -> float:
    """``2T`` per ``|d|^2`` from ``H <= h_upper`` (:func:`kinetic_speed_gains`), or inf."""
    m = d_half @ (0.5 * (h_upper + h_upper.T)) @ d_half
    lam = np.linalg.eigvalsh(0.5 * (m + m.T))
    if not lam[0] > 0:
        return math.inf
    m_sqrt = _inv_sqrt(np.linalg.inv(0.5 * (m + m.T)))  # M^{1/2}
    top = math.sqrt(float(lam[-1])) * _UP  # ||M^{1/2}||
    md = m_sqrt @ d_half
    md_norm = float(np.linalg.norm(md, 2))
    best = math.inf
    for mat, r in radii:
        m_half = _inv_sqrt(mat)
        lo = float(np.linalg.norm(md @ k_lo @ m_half, 2)) * r
        rest = spread * r * float(np.linalg.norm(m_half, 2)) * md_norm
        shaped = (md_norm + lo + rest) * _UP  # |M^{1/2} c| per |d|
        best = min(best, (0.5 * shaped + 0.5 * top * phi) ** 2 * _UP**2)
    return best


def _inv_sqrt(m: np.ndarray) -> np.ndarray:
    """``M^{-1/2}`` of a symmetric positive definite matrix (eigendecomposition)."""
    lam, vec = np.linalg.eigh(0.5 * (m + m.T))
    return (vec / np.sqrt(lam)) @ vec.T
