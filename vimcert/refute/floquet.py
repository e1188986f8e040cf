"""Floquet multipliers of periodically excited linear closed loops, vectorised over candidates.

Every parametric-resonance search in vimcert (:mod:`vimcert.refute.search`,
:mod:`vimcert.refute.robot`, :mod:`vimcert.crosscheck.divergence`) ranks its candidates by the
same quantity: the largest modulus of the monodromy matrix (the state transition over one
period ``T = pi / w``) of ``H e'' + D e' + K(t) e = 0``. A multiplier of modulus > 1 means the
zero solution is unstable and almost every solution grows like ``|mu|^(t/T)`` without bound.
The multipliers are computed numerically (RK4 on the ``2n`` fundamental solutions at once), so
they are evidence for growth, re-checked by each caller's time-domain simulation.

:func:`monodromy` integrates the fundamental solutions and :func:`largest_modulus` reads the
multipliers off them; the two public entry points only state their equation:

- :func:`mathieu_multipliers`: scalar, ``h e'' + delta e' + k0 (1 + a cos(2 w t)) e = 0`` with
  every parameter per candidate;
- :func:`floquet_multipliers`: ``(n, n)`` matrices shared by the candidates,
  ``H e'' + D e' + B (1 + a (1 + cos 2 w t)) e = 0``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from vimcert.simulate.integrate import rk4_step

__all__ = ["floquet_multipliers", "largest_modulus", "mathieu_multipliers", "monodromy"]


def monodromy(
    rhs: Callable[[np.ndarray, np.ndarray], np.ndarray],
    candidates: int,
    states: int,
    dt: np.ndarray,
    steps: int,
) -> np.ndarray:
    """Fundamental matrices after ``steps`` RK4 steps of ``dt`` (one period), from the identity.

    Parameters
    ----------
    rhs
        ``rhs(t, Y)`` with ``t`` of shape ``(m, 1, 1)`` and ``Y`` of shape ``(m, states, states)``.
    candidates, states
        ``m`` and the state dimension ``2 n``.
    dt
        Step per candidate, ``(m,)`` (the period over ``steps``).
    steps
        RK4 steps.

    Returns
    -------
    numpy.ndarray
        ``(m, states, states)``; may hold inf/NaN where the step was too coarse (RK4 overflow).

    Examples
    --------
    >>> Y = monodromy(lambda t, Y: 0 * Y, 1, 2, np.array([0.1]), 10)
    >>> bool(np.array_equal(Y[0], np.eye(2)))
    True
    """
    Y = np.broadcast_to(np.eye(states), (candidates, states, states)).copy()
    t = np.zeros((candidates, 1, 1))
    step = dt[:, None, None]
    with np.errstate(over="ignore", invalid="ignore"):  # unresolved candidates may overflow
        for _ in range(steps):
            Y = rk4_step(rhs, t, Y, step)
            t = t + step
    return Y


def largest_modulus(Y: np.ndarray) -> np.ndarray:
    """``max |eig|`` of each monodromy matrix; NaN where it is not finite.

    Examples
    --------
    >>> largest_modulus(np.array([np.diag([2.0, -3.0]), np.full((2, 2), np.nan)])).tolist()
    [3.0, nan]
    """
    mu = np.full(Y.shape[0], np.nan)
    finite = np.isfinite(Y).all(axis=(1, 2))
    if np.any(finite):
        mu[finite] = np.abs(np.linalg.eigvals(Y[finite])).max(axis=1)
    return mu


def mathieu_multipliers(
    h: np.ndarray,
    delta: np.ndarray,
    k0: np.ndarray,
    a: np.ndarray,
    w: np.ndarray,
    steps: int = 400,
) -> np.ndarray:
    """Largest Floquet multiplier modulus of the scalar damped Mathieu equation, per candidate.

    The equation is ``h e'' + delta e' + k0 (1 + a cos(2 w t)) e = 0``.

    Parameters
    ----------
    h, delta, k0, a, w
        Inertia, damping, mean stiffness, relative amplitude and half-frequency; arrays of
        one shape (broadcast together).
    steps
        RK4 steps per period.

    Returns
    -------
    numpy.ndarray
        ``max |mu|`` per candidate; > 1 means parametric instability. NaN where the step is
        too coarse for the candidate's damping or stiffness (RK4 would be inaccurate there).

    Examples
    --------
    >>> import numpy as np
    >>> mu = mathieu_multipliers(np.array([1.0]), np.array([0.0]), np.array([1.0]),
    ...                          np.array([0.0]), np.array([1.0]))
    >>> bool(abs(mu[0] - 1.0) < 1e-6)
    True
    """
    h, delta, k0, a, w = np.broadcast_arrays(
        *(np.asarray(v, dtype=float).ravel() for v in (h, delta, k0, a, w))
    )
    period = np.pi / w
    dt = period / steps

    def rhs(t: np.ndarray, Y: np.ndarray) -> np.ndarray:
        k = k0 * (1.0 + a * np.cos(2.0 * w * t.reshape(-1)))
        out = np.empty_like(Y)
        out[:, 0, :] = Y[:, 1, :]
        out[:, 1, :] = -(k[:, None] * Y[:, 0, :] + delta[:, None] * Y[:, 1, :]) / h[:, None]
        return out

    # RK4 is accurate only when dt resolves both the oscillation and the damping time scale.
    stiff = dt * (np.sqrt(k0 * (1.0 + a) / h) + delta / h)
    resolved = stiff <= 0.25
    X = monodromy(rhs, h.size, 2, dt, steps)
    X[~resolved] = np.nan
    return largest_modulus(X)


def floquet_multipliers(
    H: np.ndarray, D: np.ndarray, B: np.ndarray, a: np.ndarray, w: np.ndarray, steps: int
) -> np.ndarray:
    """Largest Floquet multiplier modulus of ``H e'' + D e' + B (1 + a (1 + cos 2wt)) e = 0``.

    Parameters
    ----------
    H, D, B
        Constant ``(n, n)`` matrices.
    a, w
        Candidate amplitudes and half-frequencies (rad/s), ``(m,)``.
    steps
        RK4 steps per period ``pi / w``.

    Returns
    -------
    numpy.ndarray
        ``max |mu|`` per candidate; NaN where the step was too coarse and RK4 blew up.

    Examples
    --------
    >>> I = np.eye(1)
    >>> mu = floquet_multipliers(I, 0 * I, I, np.array([0.0]), np.array([1.0]), 200)
    >>> bool(abs(mu[0] - 1.0) < 1e-8)
    True
    """
    n, m = H.shape[0], a.size
    Minv = np.linalg.inv(H)
    MD, MB = Minv @ D, Minv @ B
    amp, ww = a[:, None, None], w[:, None, None]

    def rhs(t: np.ndarray, Y: np.ndarray) -> np.ndarray:
        E, V = Y[:, :n, :], Y[:, n:, :]
        f = 1.0 + amp * (1.0 + np.cos(2.0 * ww * t))
        return np.concatenate([V, -(MD @ V) - f * (MB @ E)], axis=1)

    return largest_modulus(monodromy(rhs, m, 2 * n, np.pi / w / steps, steps))
