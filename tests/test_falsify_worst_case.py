"""The linear worst-case disturbance of the falsification (:func:`worst_case_table`).

Oracle: the exact response of the linear loop (matrix exponential of the augmented system,
no vimcert code) to the table's input held over each half step. It reaches the predicted
gain ``int |g|``; no other admissible input (random bang-bang switching in random
directions, constant pushes, the per-joint reversal) does better, so a falsification that
used one of those alone would understate the worst case; and the gain is the exact
peak-to-peak gain of the output (a quadrature of the impulse response, independent of the
table), so a table that were not optimal would fall short of it.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.crosscheck.families import worst_case_table


def _loop(H: np.ndarray, D: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = H.shape[0]
    Hi = np.linalg.inv(H)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Hi @ K, -Hi @ D]])
    return A, np.vstack([np.zeros((n, n)), Hi])


def _respond(A: np.ndarray, B: np.ndarray, inputs: np.ndarray, h: float) -> np.ndarray:
    """States after each of ``inputs`` (held for ``h`` each), from rest: exact (ZOH)."""
    m, n = A.shape[0], B.shape[1]
    aug = np.zeros((m + n, m + n))
    aug[:m, :m], aug[:m, m:] = A, B
    step = scipy.linalg.expm(aug * h)
    x, out = np.zeros(m), np.empty((len(inputs), m))
    for j, u in enumerate(inputs):
        x = step[:m, :m] @ x + step[:m, m:] @ u
        out[j] = x
    return out


def _system(seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    H = a @ a.T + 0.3 * np.eye(n)
    K = np.diag(rng.uniform(5.0, 50.0, size=n))
    D = np.diag(rng.uniform(0.5, 15.0, size=n))
    return H, D, K


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 2), target=st.integers(0, 7))
def test_the_table_reaches_its_gain_and_no_other_input_beats_it(
    seed: int, n: int, target: int
) -> None:
    H, D, K = _system(seed, n)
    target %= 4 * n
    A, B = _loop(H, D, K)
    slow = float(np.min(np.abs(np.linalg.eigvals(A).real)))
    dt = min(0.01, 0.05 / float(np.max(np.abs(np.linalg.eigvals(A)))))
    steps = int(min(math.ceil(12.0 / slow / dt), 6000))
    table, t_peak, gain = worst_case_table(H, D, K, target, dt, steps)
    assert table.shape == (2 * steps + 1, n)
    assert np.allclose(np.linalg.norm(table, axis=1), 1.0)  # admissible: |d| = d_bar
    k, sign = divmod(target, 2)
    c = np.zeros(2 * n)
    c[k] = -1.0 if sign else 1.0
    h = 0.5 * dt
    m_peak = round(t_peak / h)
    reached = float(_respond(A, B, table[:m_peak], h)[-1] @ c)
    # the table reaches its predicted gain (quadrature error of the half-step grid only)
    assert abs(reached - gain) <= 0.02 * gain + 1e-9, (reached, gain)
    # nothing admissible does better: random bang-bang inputs in random directions
    rng = np.random.default_rng(seed + 1)
    for _ in range(6):
        switches = np.sort(rng.uniform(0.0, m_peak, size=int(rng.integers(1, 6)))).astype(int)
        dirs = rng.normal(size=(len(switches) + 1, n))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        seg = np.searchsorted(switches, np.arange(m_peak), side="right")
        other = _respond(A, B, dirs[seg], h) @ c
        assert float(np.max(other)) <= gain * 1.02 + 1e-9


def test_a_reversal_the_constant_push_misses_is_found() -> None:
    # one underdamped joint: its speed's impulse response changes sign many times, the
    # worst case reverses at each zero of it; a constant push reaches less than half of it
    H, D, K = np.eye(1), 0.4 * np.eye(1), 25.0 * np.eye(1)
    dt, steps = 2e-3, 20_000
    table, t_peak, gain = worst_case_table(H, D, K, 2, dt, steps)
    A, B = _loop(H, D, K)
    h = 0.5 * dt
    m_peak = round(t_peak / h)
    reached = float(_respond(A, B, table[:m_peak], h)[-1, 1])
    push = float(np.max(_respond(A, B, np.ones((m_peak, 1)), h)[:, 1]))
    assert abs(reached - gain) <= 0.02 * gain
    assert push < 0.5 * reached, (push, reached)
    # the switches of the table are the zeros of the impulse response, ~pi / w_d apart
    flips = np.flatnonzero(np.diff(np.sign(table[:m_peak, 0])))
    w_d = math.sqrt(25.0 - 0.04)
    assert np.allclose(np.diff(flips) * h, math.pi / w_d, rtol=0.02)
