"""The state monitor against an independent reading of the region."""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vimcert.runtime import StateMonitor

GAINS = """\
robot: planar2
workspace: {q_min: [-1.0, -2.0], q_max: [1.5, 2.0], vmax: [3.0, 4.0]}
condition: iss
eps: 0.5
mu: 0.5
margin: 0.01
q_d: [0.5, -0.5]
K0: [[180, 0], [0, 120]]
D: [[2, 0], [0, 1]]
"""


@pytest.fixture(scope="module")
def monitor(tmp_path_factory: pytest.TempPathFactory) -> StateMonitor:
    p: Path = tmp_path_factory.mktemp("mon") / "g.yaml"
    p.write_text(GAINS)
    return StateMonitor.from_gains(p)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-5, 5), min_size=4, max_size=4))
def test_inside_exactly_when_in_both_boxes_and_the_ball(
    monitor: StateMonitor, x: list[float]
) -> None:
    q, v = np.array(x[:2]), np.array(x[2:])
    in_boxes = -1.0 <= q[0] <= 1.5 and -2.0 <= q[1] <= 2.0 and abs(v[0]) <= 3.0 and abs(v[1]) <= 4.0
    # R: the largest ball around (q_d, 0) inside both boxes (docs/certificate.md section 5)
    R = min(3.0, 4.0, 1.5 - 0.5, 2.0 + 0.5, 0.5 + 1.0, -0.5 + 2.0)
    in_ball = math.hypot(q[0] - 0.5, q[1] + 0.5, v[0], v[1]) <= R
    report = monitor.check(q, v)
    assert report.inside == (in_boxes and in_ball)
    assert (len(report.violations) == 0) == report.inside


def test_garbage_is_outside_and_shape_is_checked(monitor: StateMonitor) -> None:
    r = monitor.check([np.nan, 0.0], [0.0, 0.0])
    assert not r.inside and r.violations == ["measurement: not finite"]
    with pytest.raises(ValueError, match="2 entries"):
        monitor.check([0.0], [0.0, 0.0])


WEIGHTED = """\
robot: planar2
workspace: {q_min: [-1.0, -2.0], q_max: [1.5, 2.0], vmax: [3.0, 4.0]}
condition: iss-weighted
eps: 0.5
mu: 0.5
margin: 0.2
theta: 0.3
q_d: [0.5, -0.5]
K0: [[180, 0], [0, 120]]
K_hi: [[240, 0], [0, 200]]
D: [[20, 0], [0, 10]]
region: {r_w2: 3.5, q_d: [0.5, -0.5], d_max: 1.0, x0_max: 0.1, gamma: 2.0}
"""
#: The oracle's reading of the file above: rho = c_P r_W^2 / 2 with c_P = 1/2
#: (docs/certificate.md, vimcert/conditions/iss_weighted.py steps 3-4).
RHO = 0.5 * 0.5 * 3.5
K_LO, K_HI, D, EPS = np.diag([180.0, 120.0]), np.diag([240.0, 200.0]), np.diag([20.0, 10.0]), 0.5


@pytest.fixture(scope="module")
def weighted(tmp_path_factory: pytest.TempPathFactory) -> StateMonitor:
    p: Path = tmp_path_factory.mktemp("monw") / "w.yaml"
    p.write_text(WEIGHTED)
    return StateMonitor.from_gains(p)


@functools.cache
def _planar2() -> Any:
    from vimcert.dynamics import build_dynamics
    from vimcert.robot import load_robot

    return build_dynamics(load_robot("planar2"))


def _oracle_energy(q: np.ndarray, v: np.ndarray, K: np.ndarray) -> float:
    """V = 1/2 x^T P x with P assembled as a block matrix (H from the robot's dynamics)."""
    H = _planar2().H_batch(q[None, :])[0]
    P = np.block([[K + EPS * D, EPS * H], [EPS * H, H]])
    x = np.concatenate([q - np.array([0.5, -0.5]), v])
    return 0.5 * float(x @ P @ x)


def _agrees(monitor: StateMonitor, q: np.ndarray, v: np.ndarray, K: np.ndarray | None) -> bool:
    in_boxes = bool(np.all(q >= [-1.0, -2.0]) and np.all(q <= [1.5, 2.0]))
    in_boxes = in_boxes and bool(np.all(np.abs(v) <= [3.0, 4.0]))
    in_region = _oracle_energy(q, v, K_HI if K is None else K) <= RHO
    return monitor.check(q, v, K).inside == (in_boxes and in_region)


_STATES = st.tuples(
    st.lists(st.floats(-1.5, 1.5), min_size=2, max_size=2),
    st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2),
    st.one_of(st.none(), st.floats(0.0, 1.0)),
)


def _state(s: tuple[list[float], list[float], float | None]) -> tuple[np.ndarray, ...]:
    q = np.array([0.5, -0.5]) + np.array(s[0]) * [0.5, 0.8]  # around q_d, the region's scale
    v = np.array(s[1]) * 0.5
    K = None if s[2] is None else K_LO + s[2] * (K_HI - K_LO)
    return q, v, K  # type: ignore[return-value]


@settings(max_examples=150, deadline=None)
@given(_STATES)
def test_weighted_region_matches_the_energy_ellipsoid(
    weighted: StateMonitor, s: tuple[list[float], list[float], float | None]
) -> None:
    q, v, K = _state(s)
    assert _agrees(weighted, q, v, K)
    report = weighted.check(q, v)
    if report.inside:  # judged with K_hi: inside for every admissible K too
        assert _oracle_energy(q, v, K_LO) <= RHO
        assert weighted.check(q, v, K_LO + 0.5 * (K_HI - K_LO)).inside
    assert report.weighted_margin is not None
    assert (report.weighted_margin >= 0) == (_oracle_energy(q, v, K_HI) <= RHO)


def test_the_weighted_check_catches_a_monitor_without_it_or_an_optimistic_one(
    weighted: StateMonitor,
) -> None:
    from dataclasses import replace

    from hypothesis import find

    boxes_only = replace(weighted, weighted=None)
    assert weighted.weighted is not None
    optimistic = replace(weighted, weighted=replace(weighted.weighted, K_hi=K_LO))
    for false_variant in (boxes_only, optimistic):

        def wrong(s: tuple[list[float], list[float], float | None], m=false_variant) -> bool:
            q, v, _ = _state(s)
            return not _agrees(m, q, v, None)

        q, v, _ = _state(
            find(
                _STATES,
                wrong,
                settings=settings(max_examples=2000, derandomize=True, database=None),
            )
        )
        assert false_variant.check(q, v).inside and not weighted.check(q, v).inside


def test_weighted_region_block_is_validated(tmp_path: Path) -> None:
    from vimcert.errors import GainsError

    p = tmp_path / "bad.yaml"
    p.write_text(WEIGHTED.replace("r_w2: 3.5", "r_w2: -1.0"))
    with pytest.raises(GainsError, match="r_w2"):
        StateMonitor.from_gains(p)
    p.write_text(WEIGHTED.replace("q_d: [0.5, -0.5], d_max", "q_d: [0.5], d_max"))
    with pytest.raises(GainsError, match="q_d"):
        StateMonitor.from_gains(p)
