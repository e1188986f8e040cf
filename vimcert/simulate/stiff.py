"""The stiff integrator: three-stage Radau IIA (order 5) on a batch, with step-size control.

Radau IIA is implicit, L-stable and stiffly accurate, so its step is set by the accuracy
the slow dynamics need, not by the fastest decaying mode (a UR5 wrist's ``D / H`` of
10^4 1/s, whose explicit RK4 limit ``h <= 0.5 H / D`` would take 10^5 steps per second).
Coefficients, the simplified Newton iteration and the embedded error estimate are those of
Hairer & Wanner, *Solving Ordinary Differential Equations II*, 2nd ed., Sec. IV.8 (the
estimate ``err = (gamma_0 / h - J)^-1 (f(y_0) + sum_i e_i z_i / h)``, Eq. 8.20 there, with
``gamma_0 = 3 + 3^(2/3) - 3^(-1/3)``... written as the real eigenvalue of ``A^-1``).

Batch: every row of ``y`` (shape ``(M, s)``) is an independent system; all rows share one
step (the batch's stiffness is one arm's), each row has its own Jacobian and Newton matrix,
and the step is accepted when **every** live row's error satisfies
``|err_i| <= atol + rtol |y_i|`` component by component (a max norm: no row's error is
averaged away by the others). The Jacobian is a forward difference of the right-hand side,
column by column over the whole batch (``s`` evaluations); it only drives the Newton
iteration, whose converged stages and the error estimate decide accuracy.

The caller steps (:meth:`RadauBatch.step`) towards a stopping time it chooses, so a
switching instant is a step boundary, and may change rows between steps
(:meth:`RadauBatch.replace`): a reset or a clamp of a state. Stages are evaluated at
``t + c_i h`` moved inside the step by a relative ``1e-9`` (and the derivative at a step's
start just after it), so a time-switched input is always evaluated on the step's own side of
a switching instant the step lands on.

Examples
--------
``y' = -y`` and the stiff ``y' = -1e6 (y - cos t)`` in one batch, to t = 1:

>>> import numpy as np
>>> lam = np.array([1.0, 1e6])
>>> def rhs(t, y):
...     return -lam[:, None] * (y - np.array([[0.0], [np.cos(t)]]))
>>> s = RadauBatch(rhs, 0.0, np.array([[1.0], [1.0]]), rtol=1e-8, atol=1e-10)
>>> while s.t < 1.0:
...     s.step(1.0)
>>> bool(abs(s.y[0, 0] - np.exp(-1.0)) < 1e-7), bool(abs(s.y[1, 0] - np.cos(1.0)) < 1e-6)
(True, True)
>>> s.work.steps < 100
True
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from vimcert.errors import SolverError

__all__ = ["RadauBatch", "StiffWork"]

_S6 = math.sqrt(6.0)
#: Stage times of Radau IIA (s = 3).
C = np.array([(4.0 - _S6) / 10.0, (4.0 + _S6) / 10.0, 1.0])
#: Its Butcher matrix (the last row is the weights: stiffly accurate).
A = np.array(
    [
        [(88.0 - 7.0 * _S6) / 360.0, (296.0 - 169.0 * _S6) / 1800.0, (-2.0 + 3.0 * _S6) / 225.0],
        [(296.0 + 169.0 * _S6) / 1800.0, (88.0 + 7.0 * _S6) / 360.0, (-2.0 - 3.0 * _S6) / 225.0],
        [(16.0 - _S6) / 36.0, (16.0 + _S6) / 36.0, 1.0 / 9.0],
    ]
)
#: Weights of the embedded (order 3) error estimate on the stage increments.
E = np.array([-13.0 - 7.0 * _S6, -13.0 + 7.0 * _S6, -1.0]) / 3.0
#: The real eigenvalue of ``A^-1``.
GAMMA0 = 3.0 + 3.0 ** (2.0 / 3.0) - 3.0 ** (1.0 / 3.0)
#: Newton iterations per step attempt before the attempt is abandoned.
NEWTON_MAXITER = 7
#: Inside-the-step offset of the stage times (relative to h), for time-switched inputs.
_INSIDE = 1e-9
#: Nodes of the collocation polynomial (the step's start and its three stages).
_NODES = np.concatenate([[0.0], C])


@dataclass
class StiffWork:
    """The work the stiff integrator did (counted, deterministic).

    Attributes
    ----------
    steps
        Accepted steps.
    rejected
        Steps rejected by the error test.
    newton_iterations
        Simplified Newton iterations, all attempts.
    newton_failures
        Attempts whose Newton iteration did not converge (retried with a fresh Jacobian or
        half the step).
    jacobians
        Jacobian evaluations (each ``s`` right-hand sides of the whole batch).
    factorizations
        Newton-matrix factorisations (one per new ``h`` or Jacobian).
    rhs_evaluations
        Right-hand-side evaluations of the whole batch, the Jacobians' included.
    """

    steps: int = 0
    rejected: int = 0
    newton_iterations: int = 0
    newton_failures: int = 0
    jacobians: int = 0
    factorizations: int = 0
    rhs_evaluations: int = 0

    def to_dict(self) -> dict[str, int]:
        """JSON-safe form."""
        return dict(self.__dict__)


def _lagrange(nodes: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``L[k, j]``: the ``j``-th Lagrange basis polynomial on ``nodes`` at ``at[k]``."""
    L = np.ones((at.size, nodes.size))
    for j, xj in enumerate(nodes):
        for m, xm in enumerate(nodes):
            if m != j:
                L[:, j] *= (at - xm) / (xj - xm)
    return L


class RadauBatch:
    """Radau IIA on a batch ``y' = rhs(t, y)``, ``y`` of shape ``(M, s)``, stepped by the caller.

    Parameters
    ----------
    rhs
        Right-hand side of the whole batch: ``(t, (M, s)) -> (M, s)``.
    t0, y0
        Start.
    rtol, atol
        Per-component local error tolerance: ``|err| <= atol + rtol |y|`` on every row.
    h_max
        Largest step.
    h0
        First step (default: from the derivative at the start).
    hold
        ``hold(t, h, y)``, called before every step attempt: the caller may freeze inputs
        for the step ``[t, t + h]`` (a sampled-and-held input), which ``rhs`` then reads.
        The derivative at the step's start is re-evaluated after it, so the step and its
        error estimate see one smooth right-hand side.
    """

    def __init__(
        self,
        rhs: Callable[[float, np.ndarray], np.ndarray],
        t0: float,
        y0: np.ndarray,
        *,
        rtol: float,
        atol: float | np.ndarray,
        h_max: float = math.inf,
        h0: float | None = None,
        hold: Callable[[float, float, np.ndarray], None] | None = None,
    ) -> None:
        if not rtol > 0:
            raise SolverError("radau", f"rtol must be positive (got {rtol})", "stiff integration")
        self.rhs, self.rtol, self.atol, self.h_max, self.hold = rhs, rtol, atol, h_max, hold
        self.t = float(t0)
        self.y = np.array(y0, dtype=float)
        self.alive = np.all(np.isfinite(self.y), axis=1)
        self.work = StiffWork()
        self.h = min(1e-6, h_max) if h0 is None else h0  # provisional: sets the first offset
        self._f0 = self._eval(self._after(self.t), self.y)
        self._J: np.ndarray | None = None
        self._J_current = False
        self._h_for: float | None = None
        self._newton_inv = np.empty(0)
        self._error_inv = np.empty(0)
        self._guess: np.ndarray | None = None  # the last step's stage increments
        self._h_last = 0.0
        self._rejected_last = False
        if h0 is None:
            self.h = self._first_step()
        self.newton_tol = max(10.0 * np.finfo(float).eps / rtol, min(0.03, rtol**0.5))

    # -- bookkeeping the caller sees -------------------------------------------------------

    def replace(self, y: np.ndarray, rows: np.ndarray) -> None:
        """The caller changed ``rows`` of the state between steps (a reset or clamp)."""
        rows = np.asarray(rows, dtype=bool)
        if not rows.any():
            return
        self.y[rows] = y[rows]
        self.alive &= np.all(np.isfinite(self.y), axis=1)
        self._f0 = self._eval(self._after(self.t), self.y)
        if self._guess is not None:
            self._guess[rows] = 0.0  # the old collocation polynomial is not theirs any more

    def drop(self, rows: np.ndarray) -> None:
        """Stop integrating ``rows`` (they blew up); they stay NaN and out of every norm."""
        self.alive &= ~np.asarray(rows, dtype=bool)
        self.y[~self.alive] = np.nan

    # -- internals ---------------------------------------------------------------------------

    def _after(self, t: float) -> float:
        """Just after ``t``: where a step starting at ``t`` evaluates its inputs."""
        return t + _INSIDE * self.h

    def _eval(self, t: float, y: np.ndarray) -> np.ndarray:
        self.work.rhs_evaluations += 1
        live = np.where(self.alive[:, None], y, 0.0)  # a dead row computes on zeros
        with np.errstate(over="ignore", invalid="ignore"):
            return np.asarray(self.rhs(t, live), dtype=float)

    def _scale(self, *ys: np.ndarray) -> np.ndarray:
        big = np.max(np.abs(np.stack(ys)), axis=0)
        return np.where(np.isfinite(big), self.atol + self.rtol * big, np.inf)

    def _norm(self, v: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """Per row, the largest scaled component (dead rows 0, non-finite rows inf)."""
        with np.errstate(invalid="ignore"):
            r = np.max(np.abs(v) / scale, axis=tuple(range(1, v.ndim)))
        r = np.where(np.isnan(r), np.inf, r)
        return np.where(self.alive, r, 0.0)

    def _first_step(self) -> float:
        scale = self._scale(self.y)
        d0 = float(np.max(self._norm(self.y, scale)))
        d1 = float(np.max(self._norm(self._f0, scale)))
        h = 1e-6 if d0 < 1e-5 or d1 < 1e-5 or not math.isfinite(d1) else 0.01 * d0 / d1
        return float(min(h, self.h_max))

    def _jacobian(self) -> None:
        """Forward differences, one column of every row per batch evaluation."""
        M, s = self.y.shape
        J = np.empty((M, s, s))
        scale = self._scale(self.y)
        step = np.sqrt(np.finfo(float).eps) * np.maximum(np.abs(self.y), scale / self.rtol)
        step = np.where(np.isfinite(step), step, 1.0)
        t = self._after(self.t)
        for j in range(s):
            y = self.y.copy()
            y[:, j] += step[:, j]
            J[:, :, j] = (self._eval(t, y) - self._f0) / step[:, j][:, None]
        self._J = np.where(np.isfinite(J), J, 0.0)
        self._J_current = True
        self._h_for = None
        self.work.jacobians += 1

    def _factor(self, h: float) -> None:
        """Inverse Newton matrices ``I - h A (x) J`` and error matrices ``gamma0/h - J``."""
        assert self._J is not None
        M, s, _ = self._J.shape
        big = np.einsum("ij,mab->miajb", A, self._J).reshape(M, 3 * s, 3 * s)
        newton = np.eye(3 * s)[None] - h * big
        err = (GAMMA0 / h) * np.eye(s)[None] - self._J
        try:
            self._newton_inv = np.linalg.inv(newton)
            self._error_inv = np.linalg.inv(err)
        except np.linalg.LinAlgError as exc:
            raise SolverError(
                "radau", str(exc), f"factorising the Newton matrix at h={h:g} s"
            ) from exc
        self._h_for = h
        self.work.factorizations += 1

    def _stage_guess(self, h: float) -> np.ndarray:
        M, s = self.y.shape
        if self._guess is None or self._h_last == 0.0:
            return np.zeros((M, 3, s))
        # extrapolate the last step's collocation polynomial to this step's stages
        L = _lagrange(_NODES, 1.0 + C * h / self._h_last)
        values = np.concatenate([np.zeros((M, 1, s)), self._guess], axis=1)
        Z = np.einsum("kj,mjs->mks", L, values) - self._guess[:, 2:3, :]
        return np.where(np.isfinite(Z), Z, 0.0)

    def _newton(
        self, h: float, scale: np.ndarray
    ) -> tuple[np.ndarray | None, np.ndarray, int, float]:
        """Solve the stage equations by simplified Newton.

        Returns
        -------
        ``(Z or None when some live row failed, the rows that failed, iterations, the
        slowest row's contraction rate)``.
        """
        M, s = self.y.shape
        Z = self._stage_guess(h)
        prev = np.full(M, np.nan)
        rate = np.zeros(M)
        done = ~self.alive
        tol = self.newton_tol
        times = self.t + C * h * (1.0 - _INSIDE)  # the last stage just before the step's end
        for k in range(NEWTON_MAXITER):
            self.work.newton_iterations += 1
            F = np.stack([self._eval(float(times[i]), self.y + Z[:, i]) for i in range(3)], 1)
            G = Z - h * np.einsum("ij,mjs->mis", A, F)
            dZ = -np.einsum("mab,mb->ma", self._newton_inv, G.reshape(M, 3 * s)).reshape(M, 3, s)
            norm = self._norm(dZ, scale[:, None, :])
            failed = ~done & ~np.isfinite(norm)
            if k > 0:
                with np.errstate(divide="ignore", invalid="ignore"):
                    r = np.where(norm > 0, norm / prev, 0.0)
                    hopeless = (r >= 1.0) | (r ** (NEWTON_MAXITER - k) / (1.0 - r) * norm > tol)
                rate = np.where(done, rate, r)
                failed |= ~done & hopeless & (norm > 1e-3 * tol)
            if failed.any():
                return None, failed, k + 1, float(np.max(rate))
            Z = Z + np.where(done[:, None, None], 0.0, dZ)
            with np.errstate(divide="ignore", invalid="ignore"):
                small = (norm <= 1e-3 * tol) | ((k > 0) & (rate / (1.0 - rate) * norm < tol))
            done = done | small
            if done.all():
                return Z, np.zeros(M, dtype=bool), k + 1, float(np.max(rate))
            prev = norm
        return None, ~done, NEWTON_MAXITER, float(np.max(rate))

    # -- one step --------------------------------------------------------------------------

    def step(self, t_stop: float, h_min: float = 0.0) -> None:
        """Take one accepted step from :attr:`t`, never past ``t_stop`` (it lands there).

        Long on purpose: the step's attempt loop (Newton, error test, retry) is one
        algorithm whose branches share the attempt's state.

        Parameters
        ----------
        t_stop
            The step ends here or before (a switching instant or the horizon).
        h_min
            Smallest step tried; rows whose Newton iteration or error test still fails there
            are dropped (made NaN: the caller reports them as not integrated, never as fine).
        """
        h_min = max(h_min, 64.0 * np.finfo(float).eps * max(1.0, abs(self.t)))
        planned = min(self.h, self.h_max)
        while True:
            h = min(self.h, self.h_max)
            landing = t_stop - self.t <= h * (1.0 + 1e-12)
            if landing:
                h = t_stop - self.t
            if self.hold is not None:
                self.hold(self.t, h, self.y)
                self._f0 = self._eval(self._after(self.t), self.y)
            if self._J is None:
                self._jacobian()
            if self._h_for != h:
                self._factor(h)
            Z, failed, iters, rate = self._newton(h, self._scale(self.y))
            if Z is None:
                self.work.newton_failures += 1
                if not self._J_current:
                    self._jacobian()
                elif 0.5 * h < h_min:
                    self.drop(failed)
                else:
                    self.h = 0.5 * h
                    planned = min(planned, self.h)
                    self._guess = None
                continue
            y_new = self.y + Z[:, 2]
            ZE = np.einsum("i,mis->ms", E, Z) / h
            err = np.einsum("mab,mb->ma", self._error_inv, self._f0 + ZE)
            scale = self._scale(self.y, y_new)
            err_norm = float(np.max(self._norm(err, scale)))
            if err_norm > 1.0:
                # the estimate's refinement for stiff components (Hairer & Wanner IV.8, there
                # after a rejection or at the first step): every step here may follow a jump
                # of a held input or a reset, which is a first step for the fast modes
                f = self._eval(self._after(self.t), self.y + err)
                err = np.einsum("mab,mb->ma", self._error_inv, f + ZE)
                err_norm = float(np.max(self._norm(err, scale)))
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + iters)
            if err_norm <= 1.0:
                break
            self.work.rejected += 1
            self._rejected_last = True
            shrink = max(0.2, safety * err_norm**-0.25) if math.isfinite(err_norm) else 0.2
            self.h = h * shrink
            planned = min(planned, self.h)
            if self.h < h_min:
                self.drop(self._norm(err, scale) > 1.0)
                self.h = h_min
        grow = 10.0 if err_norm == 0 else min(10.0, safety * err_norm**-0.25)
        if self._rejected_last:
            grow = min(1.0, grow)
        self._rejected_last = False
        self.t = t_stop if landing else self.t + h
        self.y = np.where(self.alive[:, None], y_new, np.nan)
        self._guess, self._h_last = Z, h
        self.work.steps += 1
        self._J_current = False
        if rate > 1e-3:
            self._J = None  # slow contraction: a fresh Jacobian at the next step
        # a step cut short to land says nothing against the planned one
        self.h = min(self.h_max, planned if landing and grow >= 1.0 else h * grow)
        self._f0 = self._eval(self._after(self.t), self.y)
