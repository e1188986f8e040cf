"""Sampled oracles of the workspace quantities, from Pinocchio only (never vimcert's enclosures).

``c_H(q) = sum_i ||dH/dq_i||_2``, ``zeta(q) = sup_{|u|=1} ||sum_i u_i dH/dq_i||_2`` and the
extreme eigenvalues of ``H(q)``, at a configuration, then their extremes over a box by dense
sampling (random points, vertices) polished by L-BFGS-B. A certified side that a sampled
extreme beats by more than :func:`float_noise` is a soundness bug.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from tests.random_urdf import mass_matrix_and_derivatives

__all__ = ["Oracle", "float_noise", "zeta_at"]


def zeta_at(dh: np.ndarray, rng: np.random.Generator, starts: int = 4) -> float:
    """An attained value of ``sup_{|u|=1} ||sum_i u_i A_i||_2``: alternating eigen-ascent.

    From ``x`` (unit) take ``u = (x^T A_i x)_i / |.|`` and ``x`` = dominant eigenvector of
    ``sum_i u_i A_i``; ``||sum_i u_i A_i||_2`` at each unit ``u`` visited is attained, so
    the maximum over the visited ``u`` is a valid sampled value (a lower bound of zeta).
    """
    n = dh.shape[1]
    best = 0.0
    for s in range(starts + n):
        x = np.eye(n)[s] if s < n else rng.normal(size=n)
        x = x / np.linalg.norm(x)
        for _ in range(12):
            u = np.einsum("j,ijk,k->i", x, dh, x)
            nu = np.linalg.norm(u)
            if nu == 0.0:
                break
            w, vec = np.linalg.eigh(np.einsum("i,ijk->jk", u / nu, dh))
            k = int(np.argmax(np.abs(w)))
            best = max(best, float(abs(w[k])))
            x = vec[:, k]
    return best


class Oracle:
    """Sampled extremes of c_H, zeta, lambda_min(H), lambda_max(H) of a Pinocchio model."""

    def __init__(self, model: pin.Model, seed: int = 0) -> None:
        self.model = model
        self.names = tuple(model.names[j] for j in range(1, model.njoints))
        self.rng = np.random.default_rng(seed)

    def at(self, q: np.ndarray) -> dict[str, float]:
        h, dh = mass_matrix_and_derivatives(self.model, self.names, np.asarray(q, float))
        eig = np.linalg.eigvalsh(h)
        return {
            "c_H": float(sum(np.max(np.abs(np.linalg.eigvalsh(a))) for a in dh)),
            "zeta": zeta_at(dh, self.rng),
            "lmin": float(eig[0]),
            "lmax": float(eig[-1]),
            "hscale": float(np.max(np.abs(h))),
            "dhscale": float(np.max(np.abs(dh))),
        }

    def extreme(
        self, lo: np.ndarray, hi: np.ndarray, key: str, sense: str, samples: int = 64
    ) -> tuple[float, np.ndarray]:
        """The sampled ``sense`` ('max' or 'min') of ``key`` over the box, and where."""
        sign = -1.0 if sense == "max" else 1.0
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)

        def f(q: np.ndarray) -> float:
            return sign * self.at(np.clip(q, lo, hi))[key]

        pts = [lo + (hi - lo) * self.rng.uniform(size=lo.size) for _ in range(samples)]
        pts += [np.where(self.rng.uniform(size=lo.size) < 0.5, lo, hi) for _ in range(8)]
        pts += [(lo + hi) / 2]
        vals = [f(p) for p in pts]
        order = np.argsort(vals)[:4]
        best, arg = vals[int(order[0])], pts[int(order[0])]
        for k in order[:2]:
            res = minimize(
                f, pts[int(k)], method="L-BFGS-B", bounds=list(zip(lo, hi)), options={"maxiter": 30}
            )
            if res.fun < best:
                best, arg = float(res.fun), np.clip(res.x, lo, hi)
        return sign * best, arg

    def polish(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, key: str, sense: str) -> float:
        """Local optimum from a given start (e.g. vimcert's own argmax)."""
        sign = -1.0 if sense == "max" else 1.0
        g: Callable[[np.ndarray], float] = lambda x: sign * self.at(np.clip(x, lo, hi))[key]  # noqa: E731
        res = minimize(
            g,
            np.clip(q, lo, hi),
            method="L-BFGS-B",
            bounds=list(zip(lo, hi)),
            options={"maxiter": 30},
        )
        return sign * min(float(res.fun), g(np.asarray(q, float)))


def float_noise(value_scale: float, n: int) -> float:
    """A generous bound of the float error of one sampled evaluation: ``1e3 n^2 eps`` relative.

    RNEA and its derivatives take O(n) operations per entry on numbers of size
    ``value_scale`` (for dH/dq that is the scale of H itself: a dH/dq that is zero in exact
    arithmetic comes out at about eps ||H||); eigvalsh adds O(n eps ||A||). 1e3 n^2 eps covers both with room; a
    violation has to exceed it (plus an absolute 1e-300) to count.
    """
    return 1e3 * n * n * np.finfo(float).eps * value_scale + 1e-300
