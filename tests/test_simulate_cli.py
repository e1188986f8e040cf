"""`vimcert simulate` from the command line: summary keys, files, and bad scenarios."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from conftest import assert_one_line_error, run_inproc

GOOD = {
    "name": "yaml-test",
    "robot": "planar2",
    "t_end": 0.05,
    "dt": 1e-3,
    "K0": [100, 80],
    "D": 10,
    "targets": [{"t": 0, "position": [0.3, 0.4], "seed": [0.5, 1.5]}],
    "force": {"frame": "tool0", "pieces": [{"t": 0, "wrench": [5, 0, 0, 0, 0, 0]}]},
    "policy": {"kind": "symmetrised", "epsilon": 0.1},
}

KEYS = {
    "scenario",
    "t_end",
    "dt",
    "steps",
    "max_norm_e",
    "final_norm_e",
    "max_Vdot",
    "frac_Vdot_positive",
    "cond12",
    "cond13",
    "K",
    "iss_Q_min_eig",
    "wall_s",
    "realtime_factor",
}


def _write(tmp_path: Path, spec: dict[str, object]) -> str:
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(spec))
    return str(path)


def test_yaml_scenario_runs_and_writes_log_and_plots(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "out"
    r = run_inproc(
        capsys, "simulate", "--scenario", _write(tmp_path, GOOD), "--out", str(out), "--json"
    )
    assert r.code in (0, 1), r.stderr
    doc = r.json()
    assert set(doc) >= KEYS
    assert {"max", "frac_violated"} <= set(doc["cond12"])
    assert "min_margin" in doc["cond13"]
    assert {"min_eig", "max_asymmetry"} <= set(doc["K"])
    assert doc["steps"] == 50
    # the exit code follows the checks it reports
    assert (r.code == 0) == doc["holds"]
    for name in ("log.npz", "panels.svg", "panels.png", "summary.json"):
        assert (out / name).stat().st_size > 0
    assert json.loads((out / "summary.json").read_text())["steps"] == 50


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"colour": "red"}, "unknown key 'colour'"),
        ({"dt": -1e-3}, "dt must be > 0"),
        ({"targets": [{"t": 0, "position": [2.0, 0.0]}]}, "out of reach"),
        (
            {"force": {"frame": "gripper", "pieces": [{"t": 0, "wrench": [1, 0, 0, 0, 0, 0]}]}},
            "frame 'gripper' does not exist",
        ),
    ],
)
def test_bad_scenario_exits_2_with_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, change: dict[str, object], message: str
) -> None:
    r = run_inproc(capsys, "simulate", "--scenario", _write(tmp_path, {**GOOD, **change}), "--json")
    assert_one_line_error(r, 2, message)
    assert json.loads(r.stdout)["error"]["kind"] == "scenario"  # --json: the error document


def test_unknown_named_scenario_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert_one_line_error(
        run_inproc(capsys, "simulate", "--scenario", "park-choi-fig9"), 2, "no scenario"
    )


def test_cli_policy_choices_match_the_library() -> None:
    from vimcert.cli.simulate_cmd import POLICIES
    from vimcert.simulate.policies import POLICY_NAMES

    assert POLICIES == POLICY_NAMES
