"""CLI parameters at the edge no other test names: each must end in a verdict, not exit 3.

For example ``vimcert design --samples 1`` (planar2, iss-weighted, no requirement, so the
trade-off table is built) has a trade-off row whose SDP returns no gains without raising:
that row must read "not feasible", not crash. Four samples beside it give the same kind of
answer.
"""

from __future__ import annotations

import json

import pytest
from conftest import run_inproc


@pytest.mark.parametrize(
    "samples", [["--samples", "1"], pytest.param(["--samples", "4"], marks=pytest.mark.slow)]
)
def test_design_with_one_sample_is_a_verdict_not_a_crash(
    capsys: pytest.CaptureFixture[str], samples: list[str]
) -> None:
    res = run_inproc(capsys, "design", *samples, "--budget", "60", "--json")
    assert res.code in (0, 1), res.stderr
    doc = json.loads(res.stdout)  # exactly one JSON document
    assert "Traceback" not in res.stderr and "internal error" not in res.stderr
    assert isinstance(doc, dict)


@pytest.mark.parametrize(
    ("robot", "code", "verdict"), [("ur5", 1, "not refuted"), ("planar2", 0, "refuted")]
)
def test_refute_on_a_robot_whose_integration_blows_up(
    capsys: pytest.CaptureFixture[str], robot: str, code: int, verdict: str
) -> None:
    """On the UR5 the explicit RK4 run of the candidate blew up to NaN and the hypothesis
    margins crashed in an SVD (LinAlgError, exit 3). A blown-up run is no evidence: growth
    NaN, "not refuted" (exit 1). planar2 beside it is still refuted."""
    res = run_inproc(capsys, "refute", "park-choi-2020/theorem-2", "--robot", robot, "--json")
    assert res.code == code, res.stderr
    assert json.loads(res.stdout)["verdict"] == verdict
