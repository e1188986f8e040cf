"""``vimcert verify --simulate`` exits 1 when the simulation breaks the file's claim.

A design to the paper's (37), whose rate (12) lets a parametric resonance diverge inside the
assumptions: plain ``verify`` passes (exit 0), ``--simulate`` finds the divergence (exit 1,
never 0). The other way, a scenario above a too-tight bound, is
``tests/test_falsify_crosscheck.py::test_verify_simulate_cli_json_and_violation_exit``.
"""

from __future__ import annotations

import json

import pytest
from conftest import run_inproc

from vimcert.design import DesignSpec, design_gains, save_gains


@pytest.mark.slow
def test_verify_simulate_exits_1_on_a_divergence_inside_the_assumptions(
    capsys: pytest.CaptureFixture[str], tmp_path
) -> None:
    spec = DesignSpec(condition="paper-eq37", objective="damping-only", k_min=(180.0, 120.0))
    res = design_gains(spec, robot="planar2")
    assert res.certified  # the paper's certificate holds; its Theorem 2 does not
    path = tmp_path / "eq37.yaml"
    save_gains(path, res.gains_document(robot_key="robot", robot_value="planar2"))
    plain = run_inproc(capsys, "verify", str(path), "--no-bisect", "--json")
    assert plain.code == 0, plain.stderr  # the certified check alone passes
    out = run_inproc(capsys, "verify", str(path), "--no-bisect", "--simulate", "--json")
    assert out.code == 1, out.stderr
    sim = json.loads(out.stdout)["simulation"]
    assert sim["divergence"]["found"] and not sim["ok"]
    assert sim["verdict"] == "diverges inside the assumptions (finding)"
