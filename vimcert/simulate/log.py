"""The simulation log: every logged quantity at every sample, and its derived margins.

Quadratic forms use the symmetric part of K and Kdot (``e^T K e = e^T sym(K) e``), so the
margins are meaningful for the faithful, non-symmetric update rule (26) as well.

* ``V`` is Eq. (14): ``1/2 edot^T H edot + alpha/2 e^T K e``.
* ``Vdot`` is its exact derivative along the simulated motion, with the actual Kdot and the
  plant's actual acceleration: ``1/2 edot^T Hdot edot + edot^T H eddot + alpha/2 e^T Kdot e
  + alpha e^T sym(K) edot``. It is valid with model mismatch and non-symmetric K.
* ``Vdot_eq17`` is the paper's Eq. (17), which assumes Eq. (9) and K = K^T.
* ``dVdt_num`` is a central finite difference of the sampled V.
* ``cond12`` is ``lambda_max(sym(Kdot) - (1-alpha)/alpha sym(K))`` (<= 0 when (12) holds).
* ``cond13`` is ``lambda_min((1-alpha)/2 sym(K) + D) - ||1/2 Hdot||_2`` (>= 0 when (13) holds).
* ``cond34`` is ``lambda_min((1-alpha)/2 sym(K) + D - 1/2 Hdot)`` (> 0 when (34) holds).
* ``iss_Q_min_eig`` is ``lambda_min(Q)`` of the corrected certificate (docs/certificate.md),
  ``Q = [[eps K - 1/2 Kdot, -eps/2 Hdot], [-eps/2 Hdot, D - eps H - 1/2 Hdot]]``.
* ``K_asymmetry`` is ``||K - K^T||_2``.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from vimcert.conditions.blocks import (
    NUMPY,
    iss_q_matrix,
    paper_eq12_matrix,
    paper_eq13_margin,
    paper_eq34_matrix,
)
from vimcert.io import atomic_write_bytes
from vimcert.progress import ProgressFn, report_progress
from vimcert.simulate.closed_loop import ClosedLoop

__all__ = ["SimulationLog", "build_log", "iss_q_min_eig", "sample_values"]


def _sym(A: np.ndarray) -> np.ndarray:
    return 0.5 * (A + np.swapaxes(A, -1, -2))


def _quad(x: np.ndarray, A: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.einsum("ni,nij,nj->n", x, A, y)


def iss_q_min_eig(
    eps: float, K: np.ndarray, Kdot: np.ndarray, D: np.ndarray, H: np.ndarray, Hdot: np.ndarray
) -> np.ndarray:
    """``lambda_min(Q)`` of the corrected certificate at each sample (arrays ``(N, n, n)``)."""
    Q = iss_q_matrix(_sym(K), _sym(Kdot), D[None], H, Hdot, eps, NUMPY)
    return np.linalg.eigvalsh(_sym(Q))[:, 0]


@dataclass(frozen=True)
class SimulationLog:
    """Arrays over the ``N`` samples (first axis); see the module docstring for definitions."""

    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    q_d: np.ndarray
    e: np.ndarray
    edot: np.ndarray
    K: np.ndarray
    Kdot: np.ndarray
    d: np.ndarray
    d_used: np.ndarray
    f_ext: np.ndarray
    tau: np.ndarray
    H: np.ndarray
    Hdot: np.ndarray
    V: np.ndarray
    Vdot: np.ndarray
    Vdot_eq17: np.ndarray
    dVdt_num: np.ndarray
    cond12: np.ndarray
    cond13: np.ndarray
    cond34: np.ndarray
    iss_Q_min_eig: np.ndarray
    K_asymmetry: np.ndarray
    K_min_eig: np.ndarray

    def arrays(self) -> dict[str, np.ndarray]:
        """Every logged array by name."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def save_npz(self, path: str | os.PathLike[str], *, inertia: bool = False) -> Path:
        """Write the arrays to an (uncompressed, so fast) ``.npz`` file, atomically.

        Parameters
        ----------
        path
            Destination.
        inertia
            Also write ``H`` and ``Hdot``; left out by default because they are functions of
            ``q`` and ``qdot`` and double the file of a long 6-DoF run.
        """
        arrays = self.arrays()
        if not inertia:
            arrays.pop("H")
            arrays.pop("Hdot")
        buf = io.BytesIO()
        np.savez(buf, **arrays)  # type: ignore[arg-type]
        return atomic_write_bytes(path, buf.getvalue())


def sample_values(
    loop: ClosedLoop, times: np.ndarray, states: np.ndarray, progress: ProgressFn | None = None
) -> dict[str, np.ndarray]:
    """Per-sample values from the Pinocchio closed loop (controller, plant, policy, H, Hdot).

    Returns arrays ``q, qdot, q_d, e, d, d_used, tau, qdd, f_ext`` of shape ``(N, .)`` and
    ``K, Kdot, H, Hdot`` of shape ``(N, n, n)``.
    """
    N, n = times.size, loop.n
    dt = float(times[1] - times[0]) if N > 1 else 1.0
    cols: dict[str, np.ndarray] = {
        k: np.empty((N, n)) for k in ("q", "qdot", "q_d", "e", "d", "d_used", "tau", "qdd")
    }
    cols["f_ext"] = np.zeros((N, 6))
    for name in ("K", "Kdot", "H", "Hdot"):
        cols[name] = np.empty((N, n, n))
    every = max(1, N // 50)
    for k in range(N):
        # The value on the step that starts here (the last sample reuses the last step's).
        held = loop.held(min(times[k] + 0.5 * dt, times[-1] - 0.5 * dt) if N > 1 else 0.0)
        x = states[k]
        s = loop.evaluate(x, held)
        theta, v, _, _ = loop.unpack(x)
        cols["q"][k], cols["qdot"][k], cols["q_d"][k] = theta, v, held.q_d
        cols["e"][k], cols["d"][k], cols["d_used"][k], cols["tau"][k] = s.e, s.d, s.d_used, s.tau
        cols["qdd"][k], cols["K"][k], cols["Kdot"][k] = s.qdd, s.K, s.Kdot
        cols["H"][k] = loop.plant.mass(theta)
        cols["Hdot"][k] = loop.plant.hdot(theta, v)
        if held.wrench is not None:
            cols["f_ext"][k] = held.wrench
        if k % every == 0:
            report_progress(progress, k, N, "logging")
    return cols


def build_log(
    loop: ClosedLoop,
    times: np.ndarray,
    states: np.ndarray,
    alpha: float,
    iss_eps: float,
    progress: ProgressFn | None = None,
    *,
    cols: dict[str, np.ndarray] | None = None,
) -> SimulationLog:
    """Evaluate every logged quantity at the integrator's samples.

    Parameters
    ----------
    loop
        The closed loop that produced ``states``.
    times, states
        The integrator's output (rows after a blow-up are dropped).
    alpha
        Park–Choi's alpha (for V and the margins).
    iss_eps
        The eps of the corrected certificate's Q.
    progress
        Progress callback.
    cols
        Per-sample values already computed by a compiled backend (same keys as
        :func:`sample_values`); computed with Pinocchio when None.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # a diverged run's last samples overflow
        return _build_log(loop, times, states, alpha, iss_eps, progress, cols)


def _build_log(
    loop: ClosedLoop,
    times: np.ndarray,
    states: np.ndarray,
    alpha: float,
    iss_eps: float,
    progress: ProgressFn | None,
    cols: dict[str, np.ndarray] | None,
) -> SimulationLog:
    ok = np.all(np.isfinite(states), axis=1)
    last = int(np.argmin(ok)) if not ok.all() else times.size
    times, states = times[:last], states[:last]
    if cols is None:
        cols = sample_values(loop, times, states, progress)
    else:
        cols = {k: v[:last] for k, v in cols.items()}
    # a state can be finite while what it implies (K, Kdot, Hdot of a diverging run) is not:
    # the log ends before the first such sample too (the run then is not completed)
    good = np.ones(times.size, dtype=bool)
    for v in cols.values():
        arr = np.asarray(v)
        if arr.ndim and arr.shape[0] == times.size and np.issubdtype(arr.dtype, np.number):
            good &= np.all(np.isfinite(arr.reshape(times.size, -1)), axis=1)
    if not good.all():
        cut = int(np.argmin(good))
        times, states = times[:cut], states[:cut]
        cols = {k: v[:cut] for k, v in cols.items()}
    N = times.size
    e, edot, K, Kdot, H, Hdot = (cols[k] for k in ("e", "qdot", "K", "Kdot", "H", "Hdot"))
    d, D = cols["d"], loop.D
    Ks = _sym(K)
    V = 0.5 * _quad(edot, H, edot) + 0.5 * alpha * _quad(e, Ks, e)
    Vdot = (
        0.5 * _quad(edot, Hdot, edot)
        + np.einsum("ni,nij,nj->n", edot, H, cols["qdd"])
        + 0.5 * alpha * _quad(e, Kdot, e)
        + alpha * _quad(e, Ks, edot)
    )
    Vdot17 = (
        0.5 * alpha * _quad(e, Kdot, e)
        + (alpha - 1.0) * _quad(edot, K, e)
        + _quad(edot, 0.5 * Hdot - D[None], edot)
        + np.einsum("ni,ni->n", edot, d)
    )
    dVdt = np.gradient(V, times) if N > 2 else np.zeros(N)
    return SimulationLog(
        t=times,
        q=cols["q"],
        qdot=edot,
        q_d=cols["q_d"],
        e=e,
        edot=edot.copy(),
        K=K,
        Kdot=Kdot,
        d=d,
        d_used=cols["d_used"],
        f_ext=cols["f_ext"],
        tau=cols["tau"],
        H=H,
        Hdot=Hdot,
        V=V,
        Vdot=Vdot,
        Vdot_eq17=Vdot17,
        dVdt_num=dVdt,
        cond12=np.linalg.eigvalsh(paper_eq12_matrix(Ks, _sym(Kdot), alpha))[:, -1],
        cond13=paper_eq13_margin(Ks, D[None], Hdot, alpha),
        cond34=np.linalg.eigvalsh(paper_eq34_matrix(Ks, D[None], Hdot, alpha))[:, 0],
        iss_Q_min_eig=iss_q_min_eig(iss_eps, K, Kdot, D, H, Hdot),
        K_asymmetry=np.linalg.norm(K - np.swapaxes(K, 1, 2), ord=2, axis=(1, 2)),
        K_min_eig=np.linalg.eigvalsh(Ks)[:, 0],
    )
