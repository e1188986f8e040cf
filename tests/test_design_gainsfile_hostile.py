"""Red team: gains files a hand (not vimcert design) wrote, verified on a random URDF.

Found by the red team (each with its true variant beside it):

* ``q_d`` outside the joint box was certified with a region "about q_d" (``x0_max`` 0.05 on
  a box q_d lies 1.9 rad beyond): the facet formula squared the negative distance. Now a
  ``GainsError`` (exit 2); a ``q_d`` inside is accepted.
* ``theta: 0`` (allowed: no disturbance damping) crashed verify with ZeroDivisionError
  (exit 3) in the ISS gain. Now the region has ``d_max = 0`` and an infinite gain; a
  positive theta keeps both finite. The terminal output of that region crashed too (a
  float format applied to the JSON-safe string "inf").

The gains (from a ``vimcert design`` run on tests.random_urdf seed 5, two continuous
joints) are inputs here, not verdicts: verify re-proves everything.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import assert_one_line_error, run_inproc

from tests.random_urdf import random_urdf
from vimcert.design import verify_gains
from vimcert.errors import GainsError

GAINS: dict[str, Any] = {
    "condition": "iss-weighted",
    "workspace": {"q_min": [-3.14, -3.14], "q_max": [3.14, 3.14], "vmax": [1.0, 1.0]},
    "K0": [[1.0, 0.0], [0.0, 1.0]],
    "D": [[1.0521056087083853, 0.0], [0.0, 0.4426648444811425]],
    "eps": 0.04,
    "mu": 0.0,
    "margin": 0.02,
    "theta": 0.16157340315121035,
}


def _file(tmp: Path, **changes: Any) -> Path:
    urdf = tmp / "r5.urdf"
    urdf.write_text(random_urdf(5, 2).text)
    path = tmp / "gains.yaml"
    path.write_text(yaml.safe_dump({**GAINS, "urdf": str(urdf), **changes}))
    return path


def test_set_point_outside_the_box_is_refused_inside_accepted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(GainsError, match="outside the joint box"):
        verify_gains(_file(tmp_path, q_d=[3.5, 0.0]), bisect=False)
    res = run_inproc(capsys, "verify", str(_file(tmp_path, q_d=[5.0, 5.0])), "--no-bisect")
    assert_one_line_error(res, 2, "q_d")
    res = verify_gains(_file(tmp_path, q_d=[0.5, 0.0]), bisect=False)
    assert res.checks[0].certificate.certified
    region = res.checks[0].region
    assert region is not None and region["q_d"] == [0.5, 0.0] and region["x0_max"] > 0


@pytest.mark.parametrize("theta", [0.0, GAINS["theta"]])
def test_zero_theta_gives_no_disturbance_bound_not_a_crash(
    tmp_path: Path, theta: float, capsys: pytest.CaptureFixture[str]
) -> None:
    res = verify_gains(_file(tmp_path, theta=theta), bisect=False)
    check = res.checks[0]
    assert check.certificate.certified and check.region is not None
    gamma, d_max = float(check.region["gamma"]), float(check.region["d_max"])
    if theta == 0.0:
        assert d_max == 0.0 and gamma == math.inf
        # the terminal table printed the JSON-safe "inf" with a float format: exit 3
        out = run_inproc(capsys, "verify", str(_file(tmp_path, theta=theta)), "--no-bisect")
        assert out.code == 0 and "gamma inf" in " ".join(out.stdout.split()), out.stderr
    else:
        assert d_max > 0.0 and math.isfinite(gamma)


#: A design's gains for tests.random_urdf seed 32 (two joints, each on its own branch from
#: the base: H is constant, no joint is "active").
CONSTANT_H: dict[str, Any] = {
    "condition": "iss-weighted",
    "workspace": {"q_min": [-3.14, -3.1], "q_max": [3.14, 3.1], "vmax": [1.0, 1.0]},
    "K0": [[1.0, 0.0], [0.0, 1.0]],
    "D": [[0.10147313050532561, 0.0], [0.0, 0.01179775481706978]],
    "eps": 0.282842712474619,
    "mu": 0.0,
    "margin": 0.1414213562373095,
    "theta": 0.00023081640778463097,
}


@pytest.mark.parametrize("d_scale", [1.0, 0.05])
def test_constant_inertia_robot_is_checked_not_a_solver_error(
    tmp_path: Path, d_scale: float
) -> None:
    """With H constant the affine path had no joint to expand in: 'solver numpy failed while
    bounding lambda_min: cannot reshape array of size 0' (design and verify, exit 2). The
    graph path bounds it: the design's gains are certified, D / 20 is refused."""
    urdf = tmp_path / "r32.urdf"
    urdf.write_text(random_urdf(32, 2).text)
    gains = {**CONSTANT_H, "urdf": str(urdf)}
    gains["D"] = [[d_scale * v for v in row] for row in CONSTANT_H["D"]]
    path = tmp_path / "gains.yaml"
    path.write_text(yaml.safe_dump(gains))
    res = verify_gains(path, bisect=False)
    assert res.checks[0].certificate.certified is (d_scale == 1.0)
