"""Generated envelopes and request sequences for the run-time filter tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from vimcert.conditions import Gains
from vimcert.runtime.hypotheses import hypotheses_hold, schedule_margins

__all__ = ["envelopes", "requests", "run_and_check", "schedule_holds"]

#: Entries a request may have: ordinary values, jumps, and garbage.
_ENTRY = st.one_of(
    st.floats(-2000.0, 2000.0),
    st.sampled_from([0.0, -1e6, 1e6, 1e300, -1e300, np.nan, np.inf, -np.inf]),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
)


@st.composite
def envelopes(draw: st.DrawFn, n_max: int = 4) -> Gains:
    """A random SPD envelope ``K_lo <= K0 <= K_hi`` with a rate bound mu (some degenerate)."""
    n = draw(st.integers(1, n_max))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    K_lo = A @ A.T + draw(st.floats(1.0, 200.0)) * np.eye(n)
    kind = draw(st.sampled_from(["scalar", "general", "flat"]))
    if kind == "scalar":
        K_hi = K_lo + draw(st.floats(1.0, 300.0)) * np.eye(n)
    elif kind == "general":
        B = rng.normal(size=(n, n)) * draw(st.floats(0.5, 15.0))
        K_hi = K_lo + B @ B.T + 0.1 * np.eye(n)
    else:  # a constant stiffness: K_lo = K_hi
        K_hi = K_lo.copy()
    K0 = K_lo + draw(st.floats(0.0, 1.0)) * (K_hi - K_lo)
    mu = draw(st.sampled_from([0.0, 0.1, 1.0, 5.0, 200.0]))
    return Gains(K0=K0, D=np.eye(n), mu=mu, K_lo=K_lo, K_hi=K_hi)


@st.composite
def requests(draw: st.DrawFn, n: int, length: int = 10, gains: Gains | None = None) -> np.ndarray:
    """A sequence of requested stiffnesses: any values, non-symmetric, jumps, some garbage.

    Each request is, about equally often: near the envelope of ``gains`` (a point between
    ``K_lo`` and ``K_hi``, slightly non-symmetric, so the request is often inside and only
    the rate acts), an ordinary matrix (entries up to 2000 N m/rad, scaled by up to 1e3: jumps),
    or one mixing in NaN, infinities and overflowing entries.
    """
    steps = draw(st.integers(1, length))
    out = []
    for _ in range(steps):
        kind = draw(st.integers(0, 2 if gains is not None else 1))
        if kind == 2 and gains is not None:
            u = draw(st.floats(-0.2, 1.2))
            noise = draw(st.lists(st.floats(-1.0, 1.0), min_size=n * n, max_size=n * n))
            R = gains.k_lo + u * (gains.k_hi - gains.k_lo) + np.array(noise).reshape(n, n)
            out.append(R)
            continue
        scale = draw(st.sampled_from([1.0, 10.0, 1e3]))
        entries = st.floats(-2000.0, 2000.0) if kind == 0 or draw(st.booleans()) else _ENTRY
        flat = draw(st.lists(entries, min_size=n * n, max_size=n * n))
        with np.errstate(over="ignore", invalid="ignore"):  # inf * 1e3, 1e300 * 1e3: garbage too
            out.append(np.array(flat, dtype=float).reshape(n, n) * scale)
    return np.array(out)


def schedule_holds(K: np.ndarray, dt: float, gains: Gains) -> dict[str, bool]:
    """Each hypothesis on the whole schedule, by the code the simulation's margins use."""
    m = schedule_margins(K, dt, gains)
    held = hypotheses_hold(m, float(np.abs(gains.k_hi).max()))
    return {k: bool(np.all(v)) for k, v in held.items()}


def run_and_check(flt: object, R: np.ndarray, dt: float, gains: Gains) -> dict[str, bool]:
    """Feed ``R`` through ``flt`` (``step``) and check the applied schedule, K0 first."""
    K = [np.array(flt.K, dtype=float)]  # type: ignore[attr-defined,type-var]
    for r in R:
        K.append(flt.step(r, dt))  # type: ignore[attr-defined]
    return schedule_holds(np.array(K), dt, gains)
