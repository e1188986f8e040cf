"""Run-time filter speed: time per control cycle of the C filter against the Python kernel.

For 2, 6 and 7 joints, on a random envelope (``K_hi - K_lo`` a general positive definite
matrix, so no scalar shortcut) and two request sequences:

* ``smooth``: what a stiffness schedule asks for in a control loop: a slow, slightly
  non-symmetric oscillation that leaves the envelope on part of each period and is
  rate-limited when it moves fast;
* ``worst``: every request independent, far outside the envelope and non-symmetric, so
  each step runs the envelope's Jacobi eigen-decomposition from a useless warm start and the
  rate step's search (the bounded worst case in practice).

The C filter (:mod:`vimcert.runtime.csource`) runs the whole sequence in one call, so the
figure is the filter's time per step and not ctypes' overhead; its peer is the Python
kernel (:mod:`vimcert.runtime.kernel`) on the same requests, and the two must agree to
1e-12 for the target to count as met. Target: at most 5 us per step for 7 joints in C.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from vimcert.bench import Figure

if TYPE_CHECKING:
    from vimcert.conditions import Gains

__all__ = ["figures", "time_filters"]

#: Microseconds per step the 7-joint C filter must not exceed.
TARGET_US = 5.0


def _envelope(n: int, seed: int = 0) -> Gains:
    from vimcert.conditions import Gains

    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    K_lo = A @ A.T + 50.0 * np.eye(n)
    B = rng.normal(size=(n, n)) * 5.0
    K_hi = K_lo + B @ B.T + 20.0 * np.eye(n)
    return Gains(K0=0.5 * (K_lo + K_hi), D=np.eye(n), mu=1.0, K_lo=K_lo, K_hi=K_hi)


def _requests(g: Gains, kind: str, steps: int, seed: int = 1) -> np.ndarray:
    K_lo, K_hi = g.k_lo, g.k_hi
    n = K_lo.shape[0]
    rng = np.random.default_rng(seed)
    if kind == "worst":
        return K_lo + rng.normal(size=(steps, n, n)) * 10.0 * np.abs(K_hi).max()
    t = np.arange(steps) * 1e-3
    mid, half = 0.5 * (K_lo + K_hi), 0.7 * (K_hi - K_lo)
    skew = rng.normal(size=(n, n)) * 0.5
    wave = np.sin(2 * np.pi * 0.5 * t)[:, None, None]
    return mid[None] + wave * (half[None] + skew[None])


def time_filters(n: int, kind: str, steps: int, python_steps: int) -> dict[str, float]:
    """Time per step of the C and Python filters on the same requests (best of three).

    Returns
    -------
    dict
        ``c_us``, ``python_us`` (wall time per step), ``c_cpu_us`` (the C run's CPU time
        per step: on a shared machine, what the step costs without waiting), ``agree`` (max difference over the Python
        steps, relative to the envelope's scale) and the share of steps that hit the
        envelope and the rate limit.
    """
    from vimcert.runtime import SafeStiffness
    from vimcert.runtime.csource import CFilter

    g = _envelope(n)
    R = _requests(g, kind, steps)
    c_best = c_cpu = np.inf
    for _ in range(3):
        c = CFilter(SafeStiffness.from_gains(g))
        started, cpu = time.perf_counter(), time.process_time()
        K_c, status = c.run(R, 1e-3)
        c_best = min(c_best, time.perf_counter() - started)
        c_cpu = min(c_cpu, time.process_time() - cpu)
    py = SafeStiffness.from_gains(g)
    py_best = np.inf
    K_py = np.empty((python_steps, n, n))
    for _ in range(2):
        py.reset(g.K0)
        started = time.perf_counter()
        for k in range(python_steps):
            K_py[k] = py.step(R[k], 1e-3)
        py_best = min(py_best, time.perf_counter() - started)
    scale = float(np.abs(g.k_hi).max())
    return {
        "c_us": 1e6 * c_best / steps,
        "c_cpu_us": 1e6 * c_cpu / steps,
        "python_us": 1e6 * py_best / python_steps,
        "agree": float(np.abs(K_py - K_c[:python_steps]).max()) / scale,
        "envelope_share": float(np.mean((status & 4) != 0)),
        "rate_share": float(np.mean((status & 8) != 0)),
    }


def figures(quick: bool) -> list[Figure]:
    """Per joint count and request kind, the C filter's time per step against Python's."""
    out = []
    steps, python_steps = (2000, 50) if quick else (50000, 500)
    for n in (2, 6, 7):
        for kind in ("smooth", "worst"):
            r = time_filters(n, kind, steps, python_steps)
            agree = r["agree"] <= 1e-12
            target = ""
            meets: bool | None = None
            if n == 7 and not quick:
                target = f"<= {TARGET_US:g} us"
                meets = agree and r["c_us"] <= TARGET_US
            out.append(
                Figure(
                    f"filter step, {n} joints, {kind} requests (C)",
                    r["c_us"],
                    "us",
                    peer="python kernel",
                    peer_value=r["python_us"],
                    target=target,
                    meets_target=meets if meets is not None else (None if agree else False),
                    detail=f"C CPU time {r['c_cpu_us']:.3g} us per step; "
                    f"C and Python differ by {r['agree']:.1e} of max|K_hi|; "
                    f"envelope active on {100 * r['envelope_share']:.0f} %, rate limit on "
                    f"{100 * r['rate_share']:.0f} % of {steps} steps",
                )
            )
    return out
