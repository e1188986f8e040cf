"""The certificate's hypotheses on the stiffness, evaluated on a schedule: one implementation.

Every condition vimcert certifies (``docs/certificate.md`` section 6,
:mod:`vimcert.conditions.base`) assumes of the stiffness K(t):

* K(t) symmetric;
* ``K_lo <= K(t) <= K_hi`` (Loewner order);
* ``Kdot(t) <= 2 mu K(t)`` (Loewner order; an upper bound only: K may fall at any rate).

:func:`stiffness_margins` evaluates the three at given samples of ``(K, Kdot)``; the
simulation's per-sample margins (:func:`vimcert.simulate.certified.certificate_margins`), the
run-time filter's tests and the filter comparison all call it, so the hypotheses are written
down once.

A run-time filter produces samples ``K_0, K_1, ...`` one control period ``dt`` apart.
:func:`schedule_margins` reads them as the piecewise-linear schedule through the samples
(the controller ramps from one value to the next over a period). On each period
``Kdot = (K_{k+1} - K_k) / dt`` is constant and K is affine in t, so each hypothesis is a
convex condition in t and holds on the whole period iff it holds at both ends. With
``a = 2 mu dt``, ``Delta = K_{k+1} - K_k`` and ``X = a K_k - Delta`` (the rate at the start,
``X >= 0``), the rate at the end is ``a K_{k+1} - Delta = (1 - a) X + a^2 K_k`` for
``a <= 1`` and ``K_k + (a - 1) K_{k+1}`` for ``a > 1``, both ``>= 0`` when K is positive
definite. So the samples' checks, rate at the start of each period, cover the continuous
schedule.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "HYPOTHESIS_UNITS",
    "REL_TOL",
    "hypotheses_hold",
    "schedule_margins",
    "stiffness_margins",
]

#: Relative slack (times the largest stiffness entry) for floating-point rounding of K.
REL_TOL = 1e-6

#: Units of each margin.
HYPOTHESIS_UNITS = {
    "asymmetry": "N m/rad (spectral norm of K - K^T)",
    "envelope": "N m/rad (min(lambda_min(K - K_lo), lambda_min(K_hi - K)))",
    "rate": "N m/(rad s) (lambda_min(2 mu K - Kdot))",
}


def _sym(M: np.ndarray) -> np.ndarray:
    return 0.5 * (M + np.swapaxes(M, -1, -2))


def stiffness_margins(
    K: np.ndarray, Kdot: np.ndarray, K_lo: np.ndarray, K_hi: np.ndarray, mu: float
) -> dict[str, np.ndarray]:
    """The three stiffness hypotheses at every sample (module docstring).

    Parameters
    ----------
    K, Kdot
        Stiffness and its rate, ``(N, n, n)``.
    K_lo, K_hi
        The envelope, ``(n, n)``.
    mu
        The rate bound [1/s].

    Returns
    -------
    dict
        ``asymmetry`` (``||K - K^T||_2``, 0 holds), ``envelope`` and ``rate`` (>= 0 holds),
        each ``(N,)``, in the units of :data:`HYPOTHESIS_UNITS`.

    Examples
    --------
    >>> K = np.array([[[2.0, 0.0], [0.0, 2.0]]])
    >>> m = stiffness_margins(K, np.zeros_like(K), np.eye(2), 3 * np.eye(2), 0.5)
    >>> [float(m[k][0]) for k in ("asymmetry", "envelope", "rate")]
    [0.0, 1.0, 2.0]
    """
    K = np.asarray(K, dtype=float)
    Ks, Kd = _sym(K), _sym(np.asarray(Kdot, dtype=float))
    return {
        "asymmetry": np.linalg.norm(K - np.swapaxes(K, 1, 2), ord=2, axis=(1, 2)),
        "envelope": np.minimum(
            np.linalg.eigvalsh(Ks - K_lo[None])[:, 0], np.linalg.eigvalsh(K_hi[None] - Ks)[:, 0]
        ),
        "rate": np.linalg.eigvalsh(2.0 * mu * Ks - Kd)[:, 0],
    }


def schedule_margins(K: np.ndarray, dt: float, gains: Any) -> dict[str, np.ndarray]:
    """The hypotheses of a sampled schedule ``K_0, K_1, ...`` (``(N, n, n)``, period ``dt``).

    ``asymmetry`` and ``envelope`` are per sample (``N``); ``rate`` is per period
    (``N - 1``): ``lambda_min(2 mu K_k - (K_{k+1} - K_k) / dt)``, which covers the whole
    piecewise-linear schedule (module docstring).

    Parameters
    ----------
    K
        The samples.
    dt
        The period [s].
    gains
        A :class:`vimcert.conditions.Gains` (its ``k_lo``, ``k_hi``, ``mu``).
    """
    K = np.asarray(K, dtype=float)
    Kdot = np.diff(K, axis=0) / dt
    every = stiffness_margins(K, np.zeros_like(K), gains.k_lo, gains.k_hi, gains.mu)
    rate = stiffness_margins(K[:-1], Kdot, gains.k_lo, gains.k_hi, gains.mu)["rate"]
    return {"asymmetry": every["asymmetry"], "envelope": every["envelope"], "rate": rate}


def hypotheses_hold(margins: dict[str, np.ndarray], k_scale: float) -> dict[str, np.ndarray]:
    """Per hypothesis, whether it holds at each sample, up to ``REL_TOL * k_scale``.

    Parameters
    ----------
    margins
        From :func:`stiffness_margins` or :func:`schedule_margins`.
    k_scale
        The stiffness scale (the largest entry of ``K_hi``) [N m/rad].
    """
    tol = REL_TOL * k_scale
    return {
        "asymmetry": margins["asymmetry"] <= tol,
        "envelope": margins["envelope"] >= -tol,
        "rate": margins["rate"] >= -tol,
    }
