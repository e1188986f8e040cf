"""``SafeStiffness``: keep any requested stiffness inside the certificate's hypotheses, per cycle.

The filter is built from a validated gains file (:func:`vimcert.design.load_gains`: the file
is data, parsed and checked, never executed) and applies, every control cycle, the step of
:mod:`vimcert.runtime.kernel`: symmetrise, project onto the envelope ``K_lo <= K <= K_hi``,
then move from the previous stiffness towards that projection as far as the rate hypothesis
``Kdot <= 2 mu K`` allows over the period. The applied schedule, read as the ramp between
samples, meets every hypothesis the certificate makes of K(t)
(:mod:`vimcert.runtime.hypotheses`).

Examples
--------
>>> import numpy as np
>>> from vimcert.simulate.certified import fig3_gains   # 90 I <= K <= 240 I, mu = 1 1/s
>>> f = SafeStiffness.from_gains(fig3_gains())
>>> K = f.step(np.array([[1e4, 50.0], [0.0, 1e4]]), 1e-3)   # far above K_hi, not symmetric
>>> bool(np.allclose(K, K.T)), f.last_status
(True, ['envelope', 'rate'])
>>> f.step(np.full((2, 2), np.nan), 1e-3) is not None, f.last_status
(True, ['held: request'])
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from vimcert.conditions import Gains
from vimcert.design.gainsfile import GainsFile, load_gains
from vimcert.errors import GainsError
from vimcert.runtime import kernel

__all__ = ["REQUEST_BOUND_FACTOR", "SafeStiffness", "envelope_factor", "status_names"]

#: Requests with an entry above this times the largest ``|K_hi|`` entry are held: they are
#: physically meaningless and squaring them in the projection could overflow.
REQUEST_BOUND_FACTOR = 1e9

_STATUS = (
    (kernel.HELD_REQUEST, "held: request"),
    (kernel.HELD_DT, "held: dt"),
    (kernel.ENVELOPE_ACTIVE, "envelope"),
    (kernel.RATE_ACTIVE, "rate"),
)


def status_names(bits: int) -> list[str]:
    """The status bits of a step as names (empty: the request was applied as given)."""
    return [name for bit, name in _STATUS if bits & bit]


def envelope_factor(K_lo: np.ndarray, K_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``L`` with ``K_hi - K_lo = L L^T`` and its pseudo-inverse (directions with a width
    below ``1e-12`` of the widest are fixed at ``K_lo``).

    Raises
    ------
    GainsError
        ``K_hi - K_lo`` is not positive semidefinite.
    """
    span = 0.5 * ((K_hi - K_lo) + (K_hi - K_lo).T)
    w, U = np.linalg.eigh(span)
    top = float(max(abs(w).max(), 0.0))
    if w.min() < -1e-12 * max(top, 1.0):
        raise GainsError(f"K_hi - K_lo is not positive semidefinite (eigenvalue {w.min():.6g})")
    keep = w > 1e-12 * top if top > 0 else np.zeros(w.size, dtype=bool)
    root = np.where(keep, np.sqrt(np.clip(w, 0.0, None)), 0.0)
    inv = np.where(keep, 1.0 / np.where(keep, root, 1.0), 0.0)
    return U * root[None, :], (U * inv[None, :]).T


@dataclass
class SafeStiffness:
    """The run-time stiffness filter of a certificate.

    Attributes
    ----------
    K_lo, K_hi
        The envelope [N m/rad].
    mu
        The rate bound ``Kdot <= 2 mu K`` [1/s].
    K
        The stiffness applied last (initially ``K0``).
    last_status
        What the last step did (:func:`status_names`).

    Notes
    -----
    ``step`` never raises on a request: a non-finite entry, an entry above
    :data:`REQUEST_BOUND_FACTOR` times the envelope's scale, or a non-finite or non-positive
    ``dt`` hold the previous K, and ``last_status`` says so.
    """

    K_lo: np.ndarray
    K_hi: np.ndarray
    mu: float
    K: np.ndarray
    last_status: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        n = self.K_lo.shape[0]
        self.n = n
        Ls, Lp = envelope_factor(self.K_lo, self.K_hi)
        self._Ls = [float(v) for v in Ls.ravel()]
        self._Lp = [float(v) for v in Lp.ravel()]
        self._K_lo = [float(v) for v in self.K_lo.ravel()]
        self.bound = REQUEST_BOUND_FACTOR * float(np.abs(self.K_hi).max())
        self._K = [float(v) for v in np.asarray(self.K, dtype=float).ravel()]
        self._W = kernel.initial_state(n)

    @classmethod
    def from_gains(cls, source: str | os.PathLike[str] | GainsFile | Gains) -> SafeStiffness:
        """The filter of a gains file (a path, a loaded :class:`GainsFile` or :class:`Gains`)."""
        if isinstance(source, Gains):
            g = source
        else:
            g = (source if isinstance(source, GainsFile) else load_gains(source)).gains
        K0 = 0.5 * (g.K0 + g.K0.T)
        return cls(np.array(g.k_lo, float), np.array(g.k_hi, float), float(g.mu), K0)

    @property
    def factors(self) -> tuple[np.ndarray, np.ndarray]:
        """``(L, L^+)`` of the envelope (what the C filter is given)."""
        n = self.n
        return np.array(self._Ls).reshape(n, n), np.array(self._Lp).reshape(n, n)

    @property
    def warm_state(self) -> list[float]:
        """The eigenvector bases the next step starts from (what the C filter carries as W)."""
        return list(self._W)

    def reset(self, K: np.ndarray) -> None:
        """Start again from ``K`` (which must be admissible; the caller's promise)."""
        self.K = np.array(K, dtype=float)
        self._K = [float(v) for v in self.K.ravel()]
        self._W = kernel.initial_state(self.n)

    def step(self, K_requested: np.ndarray, dt: float) -> np.ndarray:
        """The admissible stiffness closest (in the kernel's sense) to the request.

        Parameters
        ----------
        K_requested
            ``(n, n)``, any values (NaN, infinite, non-symmetric are handled).
        dt
            The control period [s].

        Returns
        -------
        numpy.ndarray
            The stiffness to apply [N m/rad] (a new array).
        """
        R = np.asarray(K_requested, dtype=float)
        if R.shape != (self.n, self.n):
            # a wrong shape is a programming error of the caller, not a request to filter
            raise ValueError(f"K_requested has shape {R.shape}, expected {(self.n, self.n)}")
        out, bits = kernel.filter_step(
            self._K,
            [float(v) for v in R.ravel()],
            float(dt),
            self._K_lo,
            self._Ls,
            self._Lp,
            self.mu,
            self.bound,
            self.n,
            self._W,
        )
        self._K = out
        self.K = np.array(out).reshape(self.n, self.n)
        self.last_status = status_names(bits)
        return self.K.copy()
