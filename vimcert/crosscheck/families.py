"""The worst-case families a falsification runs, inside the certificate's assumptions.

Stiffness ``K(t) = f(t) B`` (:mod:`.claim`):

* ``constant``: ``f = 1`` (``K_lo``) and ``f = f_hi`` (``K_hi``);
* ``parametric``: ``f = 1 + a (1 + cos(2 w t))``, the family that breaks Theorem 2, with ``w``
  at each linearised natural frequency of the closed loop (and detuned by +-1 %), and the
  largest ``a`` the rate and the envelope allow (:func:`parametric_amplitude`);
* ``switching``: the admissible extreme, ``f`` grows at the largest rate ``f' = r f`` up to
  the envelope's top and drops to 1 (drops are free: the rate bound is one-sided) each time
  ``e^T B e`` passes a minimum, which pumps energy in as fast as the assumptions allow.

Disturbances ``|d| <= d_bar``: none, constant, sign-switching (square wave) and sinusoidal at
each natural frequency, the energy-pumping feedback ``d = d_bar w / |w|``,
``w = e' + eps e`` (the input term of the certificate's ``Vdot``), and for each joint a
reversal: ``d_bar`` on that joint until the spring has nearly balanced it, then ``-d_bar``,
so spring and disturbance push together (a damped joint's fastest motion, about twice the
``d_bar / D_i`` a constant push gives). The reversal time is set by the falsification from
the slowest closed-loop mode and its horizon (:func:`reversal_frequency`, two variants); reversals start
from rest only, where the per-joint bounds are tested.

For each joint's position and speed, both signs, and each constant stiffness schedule: the
**worst-case disturbance** of the closed loop linearised at the set point
(:func:`worst_case_table`). For ``x' = A x + B d`` from rest, ``c^T x(T) = int_0^T
g(T - s)^T d(s) ds`` with ``g(tau) = B^T exp(A^T tau) c``, so over ``|d(s)| <= d_bar`` the
largest value is ``d_bar int_0^T |g|``, reached exactly by ``d(s) = d_bar g(T - s) / |g(T -
s)|`` (Pontryagin's maximum principle for a linear system; its supremum over ``T`` is the
peak-to-peak gain of that output). It is computed, not searched: no seed, and its work is
one matrix exponential and one step per table entry. On the full nonlinear loop it is a
strong candidate, not the worst case (the inertia moves with ``e``).

Initial states ``|x(0)| = x0_max``: zero, along the largest and smallest eigenvector of
``P(q_d)``, and each mode shape as a position or a velocity.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from vimcert.crosscheck.claim import StiffnessAssumption

__all__ = [
    "DISTURBANCE_KINDS",
    "RATE_SAFETY",
    "REVERSAL",
    "REVERSAL_TIMES",
    "STIFFNESS_KINDS",
    "WORST_CASE",
    "WORST_CASE_LATE",
    "Modes",
    "ScenarioBatch",
    "closed_loop_modes",
    "parametric_amplitude",
    "reversal_frequency",
    "worst_case_table",
]

#: Name prefix of the per-joint reversal disturbances (their frequency is set per run).
REVERSAL = "reversal on joint"
#: Name prefix of the linear worst-case disturbances (their table is computed per run).
WORST_CASE = "worst case for"
#: The worst case is built for the peak at this fraction of the horizon at the latest (the
#: rest of the run shows the peak is not an edge effect).
WORST_CASE_LATE = 0.8
#: ... and no later than the time at which ``int_0^T |g|`` is within this fraction of its
#: supremum (the closed loop's memory is over).
WORST_CASE_TAIL = 1e-4
#: When a reversal may come at the latest, as a fraction of the horizon: at half of it the
#: reversed push has time to act on every mode; at 4/5 the spring has balanced more of the
#: first push (a faster reversed motion, if the joint's fast mode settles in the rest).
REVERSAL_TIMES = (("mid", 0.5), ("late", 0.8))

#: Schedules use this fraction of the admissible rate, so the rate bound holds strictly.
RATE_SAFETY = 1.0 - 1e-3
#: Stiffness codes in :class:`ScenarioBatch`: closed-form ``f(t)`` or the switching law.
STIFFNESS_KINDS = ("closed-form", "switching")
#: Disturbance codes in :class:`ScenarioBatch` (``table``: sampled at half steps, the
#: worst-case inputs of :func:`worst_case_table`).
DISTURBANCE_KINDS = ("none", "constant", "square", "sine", "feedback", "table")


def parametric_amplitude(rate: float, w: float, f0: float, f_hi: float) -> float:
    """Largest ``a`` with ``f = f0 + a (1 + cos(2 w t))`` admissible (times :data:`RATE_SAFETY`).

    Rate: ``f' = -2 a w sin(2 w t) <= r f`` for all t iff ``r (f0 + a) >= a sqrt(r^2 + 4 w^2)``,
    i.e. ``a <= r f0 / (sqrt(r^2 + 4 w^2) - r)``. Envelope: ``f0 + 2 a <= f_hi``.

    Examples
    --------
    >>> parametric_amplitude(0.0, 10.0, 1.0, 2.0)
    0.0
    >>> a = parametric_amplitude(1 / 3, 1.0, 1.0, math.inf)
    >>> bool(abs(a - 0.999 * (1 / 3) / (math.sqrt(1 / 9 + 4) - 1 / 3)) < 1e-12)
    True
    """
    if rate <= 0 or w <= 0:
        return 0.0
    a_rate = rate * f0 / (math.sqrt(rate * rate + 4.0 * w * w) - rate)
    a_env = (f_hi - f0) / 2.0 if math.isfinite(f_hi) else math.inf
    return RATE_SAFETY * max(0.0, min(a_rate, a_env))


@dataclass(frozen=True)
class Modes:
    """Linearised closed loop at ``q_d``: ``H(q_d) e'' + K e = 0`` with ``K = f B``.

    Attributes
    ----------
    H
        Inertia at the set point (kg m^2).
    frequencies
        Natural frequencies (rad/s), ascending, at ``f = 1``.
    shapes
        Unit mode shapes (columns).
    """

    H: np.ndarray
    frequencies: np.ndarray
    shapes: np.ndarray


def closed_loop_modes(H: np.ndarray, B: np.ndarray) -> Modes:
    """The natural frequencies and unit mode shapes of ``(B, H)``.

    Examples
    --------
    >>> m = closed_loop_modes(np.diag([1.0, 4.0]), np.diag([4.0, 4.0]))
    >>> m.frequencies.tolist()
    [1.0, 2.0]
    """
    lam, vec = scipy.linalg.eigh(B, H)
    shapes = vec / np.linalg.norm(vec, axis=0)
    return Modes(H=H, frequencies=np.sqrt(lam), shapes=shapes)


@dataclass
class ScenarioBatch:
    """Every scenario's parameters as arrays over the batch (first axis)."""

    names: list[str] = field(default_factory=list)
    k_kind: list[int] = field(default_factory=list)
    f0: list[float] = field(default_factory=list)
    amp: list[float] = field(default_factory=list)
    w: list[float] = field(default_factory=list)
    f_cap: list[float] = field(default_factory=list)
    d_kind: list[int] = field(default_factory=list)
    d_dir: list[np.ndarray] = field(default_factory=list)
    d_freq: list[float] = field(default_factory=list)
    d_bar: list[float] = field(default_factory=list)
    x0: list[np.ndarray] = field(default_factory=list)
    d_target: list[int] = field(default_factory=list)
    describe: list[dict[str, Any]] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.names)

    def arrays(self) -> dict[str, np.ndarray]:
        """The parameters as numpy arrays."""
        return {
            "k_kind": np.asarray(self.k_kind, dtype=int),
            "f0": np.asarray(self.f0, dtype=float),
            "amp": np.asarray(self.amp, dtype=float),
            "w": np.asarray(self.w, dtype=float),
            "f_cap": np.asarray(self.f_cap, dtype=float),
            "d_kind": np.asarray(self.d_kind, dtype=int),
            "d_dir": np.asarray(self.d_dir, dtype=float),
            "d_freq": np.asarray(self.d_freq, dtype=float),
            "d_bar": np.asarray(self.d_bar, dtype=float),
            "x0": np.asarray(self.x0, dtype=float),
            "d_target": np.asarray(self.d_target, dtype=int),
        }

    def subset(self, keep: np.ndarray) -> ScenarioBatch:
        """The scenarios at the indices ``keep`` (in order)."""
        out = ScenarioBatch()
        for name in self.__dataclass_fields__:
            setattr(out, name, [getattr(self, name)[int(i)] for i in keep])
        return out


def stiffness_family(
    stiffness: StiffnessAssumption, modes: Modes
) -> list[tuple[str, int, float, float, float, float]]:
    """``(name, kind, f0, a, w, f_cap)`` of every stiffness schedule (module docstring)."""
    r, f_hi = stiffness.rate, stiffness.f_hi
    out = [("K_lo constant", 0, 1.0, 0.0, 1.0, 1.0)]
    if math.isfinite(f_hi) and f_hi > 1.0 + 1e-9:
        out.append(("K_hi constant", 0, f_hi, 0.0, 1.0, f_hi))
    for i, w_n in enumerate(modes.frequencies):
        for ratio in (0.99, 1.0, 1.01):
            # resonance of the mean stiffness: w_n sqrt(f_mean); one fixed point suffices
            a = parametric_amplitude(r, float(w_n), 1.0, f_hi)
            if a == 0.0:
                break
            w = float(w_n) * math.sqrt(1.0 + a) * ratio
            a = parametric_amplitude(r, w, 1.0, f_hi)
            out.append((f"parametric mode {i + 1} w/w_n={ratio:g}", 0, 1.0, a, w, 1.0 + 2 * a))
    cap = min(f_hi, 2.0)
    if cap > 1.0 + 1e-9 and (r > 0 or math.isfinite(f_hi)):
        # with r = 0 the only admissible switching is one drop: start at the top
        out.append(("extreme switching", 1, cap if r == 0 else 1.0, 0.0, 0.0, cap))
    return out


def disturbance_family(
    d_bar: float, modes: Modes
) -> list[tuple[str, int, np.ndarray, float, float]]:
    """``(name, kind, direction, frequency, d_bar)`` of every disturbance (module docstring)."""
    n = modes.shapes.shape[0]
    zero = np.zeros(n)
    out = [("d = 0", 0, zero, 0.0, 0.0)]
    if d_bar <= 0:
        return out
    top = modes.shapes[:, 0]
    out.append(("constant", 1, top, 0.0, d_bar))
    for i, w_n in enumerate(modes.frequencies):
        shape = modes.shapes[:, i]
        out.append((f"square at mode {i + 1}", 2, shape, float(w_n), d_bar))
        out.append((f"sine at mode {i + 1}", 3, shape, float(w_n), d_bar))
    out.append(("energy feedback", 4, zero, 0.0, d_bar))
    for i, (when, _late) in itertools.product(range(n), REVERSAL_TIMES):
        # a square wave whose first half period is the reversal time (reversal_frequency)
        out.append((f"{REVERSAL} {i + 1} ({when})", 2, np.eye(n)[i], 0.0, d_bar))
    return out


def reversal_frequency(
    H: np.ndarray, D: np.ndarray, K: np.ndarray, horizon: float, late: float
) -> float:
    """Angular frequency [rad/s] of the reversal square wave: its sign flips at ``t_r``.

    ``t_r = ln(10) / lambda_slow`` (the slowest closed-loop mode of ``H s^2 + D s + K`` at
    the set point has settled to 10 %), at most the fraction ``late`` of the horizon so that
    the reversed push is seen; the wave is ``sign(sin(pi t / t_r))``.

    Examples
    --------
    >>> one = np.eye(1)
    >>> round(reversal_frequency(one, 3.0 * one, 2.0 * one, 100.0, 0.5), 4)  # poles -1, -2
    1.3644
    >>> round(reversal_frequency(one, 3.0 * one, 2.0 * one, 2.0, 0.5), 4)  # t_r = 1 s
    3.1416
    """
    n = H.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(H, K), -np.linalg.solve(H, D)]])
    slow = float(np.min(np.abs(np.linalg.eigvals(a).real)))
    t_r = math.log(10.0) / slow if slow > 0 else math.inf
    return math.pi / min(t_r, late * horizon)


def initial_family(x0_max: float, modes: Modes, P: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """``(name, x0)`` with ``|x0| = x0_max`` (and the zero state)."""
    n = modes.shapes.shape[0]
    out = [("x0 = 0", np.zeros(2 * n))]
    if x0_max <= 0:
        return out
    _, vec = np.linalg.eigh(0.5 * (P + P.T))
    out.append(("x0 on top eigvec of P", x0_max * vec[:, -1]))
    out.append(("x0 on bottom eigvec of P", x0_max * vec[:, 0]))
    for i in range(n):
        shape = modes.shapes[:, i]
        out.append((f"e0 on mode {i + 1}", x0_max * np.concatenate([shape, np.zeros(n)])))
        out.append((f"edot0 on mode {i + 1}", x0_max * np.concatenate([np.zeros(n), shape])))
    return out


def build_batch(
    stiffness: StiffnessAssumption,
    modes: Modes,
    d_bar: float,
    x0_max: float,
    P: np.ndarray,
    max_scenarios: int,
) -> ScenarioBatch:
    """The product of the three families, strided deterministically to ``max_scenarios``."""
    batch = ScenarioBatch()
    families = itertools.product(
        stiffness_family(stiffness, modes),
        disturbance_family(d_bar, modes),
        initial_family(x0_max, modes, P),
    )
    for (kn, kk, f0, a, w, cap), (dn, dk, ddir, dw, db), (xn, x0) in families:
        if dn == "d = 0" and xn == "x0 = 0":
            continue  # the equilibrium: nothing to measure
        if dn.startswith(REVERSAL) and xn != "x0 = 0":
            continue  # a reversal tests the per-joint bounds, which are stated from rest
        batch.names.append(f"{kn} | {dn} | {xn}")
        batch.k_kind.append(kk)
        batch.f0.append(f0)
        batch.amp.append(a)
        batch.w.append(w)
        batch.f_cap.append(cap)
        batch.d_kind.append(dk)
        batch.d_dir.append(ddir)
        batch.d_freq.append(dw)
        batch.d_bar.append(db)
        batch.x0.append(x0)
        batch.d_target.append(-1)
        batch.describe.append(
            {"stiffness": kn, "disturbance": dn, "initial_state": xn, "a": a, "w_rad_s": w}
        )
    if len(batch) > max_scenarios:
        keep = np.unique(np.linspace(0, len(batch) - 1, max_scenarios).round().astype(int))
        batch = batch.subset(keep)
    if d_bar > 0:
        _add_worst_cases(batch, stiffness_family(stiffness, modes), d_bar, modes.shapes.shape[0])
    return batch


def _add_worst_cases(
    batch: ScenarioBatch,
    schedules: list[tuple[str, int, float, float, float, float]],
    d_bar: float,
    n: int,
) -> None:
    """Append the worst-case scenarios (module docstring), from rest, outside the stride.

    One per constant stiffness schedule, state component and sign (``4 n`` per schedule):
    they test the per-joint bounds, so none is strided away. ``d_target`` codes the output
    ``c = +-e_k`` as ``2 k`` (plus) or ``2 k + 1`` (minus), ``k < n`` a position.
    """
    for kn, kk, f0, a, w, cap in schedules:
        if kk != 0 or a != 0.0:
            continue  # the table is the worst case of a time-invariant loop only
        for k, sign in itertools.product(range(2 * n), (0, 1)):
            what = "position" if k < n else "speed"
            label = f"{WORST_CASE} {'-+'[sign == 0]}{what} of joint {k % n + 1}"
            batch.names.append(f"{kn} | {label} | x0 = 0")
            batch.k_kind.append(kk)
            batch.f0.append(f0)
            batch.amp.append(a)
            batch.w.append(w)
            batch.f_cap.append(cap)
            batch.d_kind.append(DISTURBANCE_KINDS.index("table"))
            batch.d_dir.append(np.zeros(n))
            batch.d_freq.append(0.0)
            batch.d_bar.append(d_bar)
            batch.x0.append(np.zeros(2 * n))
            batch.d_target.append(2 * k + sign)
            batch.describe.append(
                {
                    "stiffness": kn,
                    "disturbance": label,
                    "initial_state": "x0 = 0",
                    "a": a,
                    "w_rad_s": w,
                }
            )


def worst_case_table(
    H: np.ndarray, D: np.ndarray, K: np.ndarray, target: int, dt: float, steps: int
) -> tuple[np.ndarray, float, float]:
    """The unit worst-case input of one output, sampled every ``dt / 2`` (module docstring).

    The loop ``H e'' + D e' + K e = d`` at the set point, ``x = (e, e')``; the output is
    ``c^T x`` with ``c = +-e_k`` (``target = 2 k`` or ``2 k + 1``). The peak time ``T`` is
    where ``int_0^T |g|`` is within :data:`WORST_CASE_TAIL` of its value over
    :data:`WORST_CASE_LATE` of the horizon, at the latest there. Entry ``j`` is ``d(j dt/2)``
    per unit ``d_bar``: ``g(T - s) / |g(T - s)|`` up to ``T``, then held (the peak is at
    ``T``; what follows only shows it).

    Returns
    -------
    table, t_peak, gain
        ``(2 steps + 1, n)`` unit directions, ``T`` [s], and ``int_0^T |g|``: the linear
        loop's ``c^T x(T)`` per unit ``d_bar`` [rad or rad/s per N m].

    Examples
    --------
    One joint with ``H = 1``, ``D = 2``, ``K = 1`` (a double pole at -1): the speed's
    impulse response ``(1 - t) exp(-t)`` changes sign once, and the worst case reverses
    there; its gain ``int |g| = 2/e`` is twice the step response's peak ``1/e``.

    >>> one = np.eye(1)
    >>> table, t_peak, gain = worst_case_table(one, 2.0 * one, one, 2, 1e-3, 40000)
    >>> round(gain, 3), round(2 / math.e, 3)
    (0.736, 0.736)
    >>> float(table[0, 0]), float(table[int(2 * (t_peak - 0.5) / 1e-3), 0])
    (-1.0, 1.0)
    """
    n = H.shape[0]
    Hi = np.linalg.inv(0.5 * (H + H.T))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Hi @ K, -Hi @ D]])
    B = np.vstack([np.zeros((n, n)), Hi])
    k, sign = divmod(int(target), 2)
    c = np.zeros(2 * n)
    c[k] = -1.0 if sign else 1.0
    h = 0.5 * dt
    last = int(2 * WORST_CASE_LATE * steps)
    step = scipy.linalg.expm(A.T * h)
    lam = np.empty((last + 1, 2 * n))
    lam[0] = c
    for j in range(last):
        lam[j + 1] = step @ lam[j]
    g = lam @ B  # g(j h), (last + 1, n)
    mag = np.linalg.norm(g, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (mag[1:] + mag[:-1]) * h)])
    m_peak = int(np.searchsorted(cum, (1.0 - WORST_CASE_TAIL) * cum[-1]))
    m_peak = min(max(m_peak, 1), last)
    unit = np.divide(g, mag[:, None], out=np.zeros_like(g), where=mag[:, None] > 0)
    if not mag[0] > 0:
        unit[0] = unit[1]  # a position has no direct response: keep pushing as just before
    table = np.empty((2 * steps + 1, n))
    table[: m_peak + 1] = unit[m_peak::-1]  # d(j h) = g((m_peak - j) h) / |g|
    table[m_peak + 1 :] = unit[0]
    return table, m_peak * h, float(cum[m_peak])
