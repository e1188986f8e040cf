"""Red team: ``vimcert simulate`` on a generated URDF whose run diverges numerically.

tests.random_urdf seed 211 (prismatic, prismatic, continuous; 3.6 g with 1e-5 kg m^2 on the
continuous joint): with ``D = 1`` and ``dt = 1 ms`` explicit RK4 is unstable (D / H ~ 1e5 /s).
With the ``safe`` policy the run crashed (exit 3, "Eigenvalues did not converge"): the
policy's scale limit and then the log took eigenvalues of overflowed matrices while the state
itself was still finite. Now such a run ends as "not completed" (exit 1). The false variant
(a damping the step resolves) completes.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from conftest import run_inproc

from tests.random_urdf import random_urdf


@pytest.mark.parametrize(("damping", "completed"), [(1.0, False), (1e-4, True)])
def test_diverging_safe_policy_run_is_not_completed_not_a_crash(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, damping: float, completed: bool
) -> None:
    urdf = tmp_path / "r211.urdf"
    urdf.write_text(random_urdf(211, 3).text)
    scenario = {
        "urdf": str(urdf),
        "t_end": 0.05,
        "dt": 1e-3,
        "K0": 0.1,
        "D": damping,
        "targets": [{"t": 0, "q": [0.01, 0.01, 0.01]}],
        "policy": {"kind": "safe", "epsilon": 0.1, "k_min": 0.05, "k_max": 0.2, "mu": 1.0},
    }
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(scenario))
    res = run_inproc(capsys, "simulate", "--scenario", str(path), "--json")
    assert res.code in (0, 1), res.stderr
    assert json.loads(res.stdout)["completed"] is completed
