"""The state monitor against an independent reading of the region."""

from __future__ import annotations

import math
from pathlib import Path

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
