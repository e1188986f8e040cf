"""`vimcert bounds` through the CLI's ``main`` in this process (the contract suite runs it as a
process): JSON contract, exit codes, one-line bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import assert_one_line_error, run_inproc

from vimcert.cli.bounds_cmd import DEFAULT_BOXES

TIPS = 0.25 * (1 + np.sqrt(2))
DATA = Path(__file__).parent / "data"


def test_planar2_json_document(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "bounds", "--robot", "planar2", "--json")
    assert res.code == 0, res.stderr
    doc = res.json()
    assert doc["robot"] == "planar2-tips" and doc["dof"] == 2
    assert doc["workspace"]["q_min"] == pytest.approx([-np.pi, -np.pi])
    assert doc["workspace"]["q_max"] == pytest.approx([np.pi, np.pi])
    for key in ("c_H", "zeta"):
        s = doc[key]
        assert set(s) >= {"lower", "upper", "argmax", "certified", "method"}
        assert s["certified"] is True and len(s["argmax"]) == 2
        assert s["lower"] <= TIPS + 1e-12 <= s["upper"] + 2e-12
        assert (s["upper"] - s["lower"]) / s["upper"] <= 0.01
    assert doc["H_eig"]["min"]["lower"] <= doc["H_eig"]["min"]["upper"]
    assert doc["H_eig"]["max"]["lower"] <= doc["H_eig"]["max"]["upper"]
    assert doc["H_eig"]["min"]["certified_side"] == "lower"
    assert doc["time_s"] > 0


def test_table_output_and_workspace_override(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "bounds", "--robot", "planar2-rods", "--q-min=-1", "--q-max=1")
    assert res.code == 0, res.stderr
    assert "c_H" in res.stdout and "zeta" in res.stdout and "certified" in res.stdout
    doc = run_inproc(
        capsys, "bounds", "--robot", "planar2-rods", "--q-min=-1", "--q-max=1", "--json"
    ).json()
    # On |q2| <= 1 the supremum is at q2 = 1: half the tip value scaled by sin(1).
    expected = TIPS / 2 * np.sin(1.0)
    assert doc["c_H"]["lower"] <= expected + 1e-12 <= doc["c_H"]["upper"] + 2e-12


def test_user_urdf_is_certified(capsys: pytest.CaptureFixture[str]) -> None:
    # A +-1 rad box converges in about 5 s of CPU; the full +-3 rad box needs ~30 s, which
    # is too close to a wall-clock budget on a loaded CI machine.
    res = run_inproc(
        capsys,
        "bounds",
        "--urdf",
        str(DATA / "serial_rpy.urdf"),
        "--q-min=-1",
        "--q-max=1",
        "--budget",
        "60",
        "--json",
    )
    assert res.code == 0, res.stderr
    doc = res.json()
    assert doc["dof"] == 3 and doc["certified"] is True


def test_budget_too_small_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "bounds", "--robot", "ur5", "--budget", "2", "--json")
    assert res.code == 1, res.stderr
    doc = res.json()
    assert doc["certified"] is False
    assert doc["guard_hit"] is True and doc["stopped"] == "time"
    assert doc["c_H"]["certified"] is True  # still a rigorous bound, only not within tol
    assert doc["c_H"]["upper"] >= doc["c_H"]["lower"]


def _write(tmp_path: Path, text: str) -> str:
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    return str(path)


_LINK = (
    '<link name="l1"><inertial><mass value="1"/>'
    '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'
)


@pytest.mark.parametrize(
    "args, contains",
    [
        (["--robot", "no-such-robot"], "unknown robot"),
        (["--urdf", "/nonexistent/arm.urdf"], "urdf"),
        (["--urdf", "MALFORMED"], "urdf"),
        (["--urdf", "FLOATING"], "floating"),
        (["--robot", "planar2", "--q-min=1", "--q-max=0"], "q_min"),
        (["--robot", "planar2", "--q-min=nan"], "not finite"),
        (["--robot", "planar2", "--q-max=inf"], "not finite"),
        (["--robot", "planar2", "--vmax=0"], "must be > 0"),
        (["--robot", "planar2", "--vmax=-2"], "must be > 0"),
        (["--robot", "planar2", "--tol=0"], "--tol"),
        (["--robot", "planar2", "--budget=-1"], "--budget"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, args: list[str], contains: str
) -> None:
    args = list(args)
    if "MALFORMED" in args:
        args[args.index("MALFORMED")] = _write(tmp_path, "<robot name='x'><link name=")
    if "FLOATING" in args:
        args[args.index("FLOATING")] = _write(
            tmp_path,
            f'<robot name="r"><link name="base"/>{_LINK}<joint name="j1" type="floating">'
            '<parent link="base"/><child link="l1"/></joint></robot>',
        )
    assert_one_line_error(run_inproc(capsys, "bounds", *args, "--json"), 2, contains)


def test_guard_hit_is_one_line_naming_the_flag(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "bounds", "--robot", "ur5", "--budget", "0.5")
    assert res.code == 1
    lines = [ln for ln in res.stdout.splitlines() if "guard" in ln]
    assert len(lines) == 1 and "--budget" in lines[0] and "raise --budget" in lines[0]


def test_work_budget_run_reports_no_guard(capsys: pytest.CaptureFixture[str]) -> None:
    res = run_inproc(capsys, "bounds", "--robot", "ur5", "--max-boxes", "40", "--json")
    doc = res.json()
    assert doc["guard_hit"] is False and doc["stopped"] == "boxes" and doc["boxes"] <= 40
    human = run_inproc(capsys, "bounds", "--robot", "ur5", "--max-boxes", "40")
    assert "guard" not in human.stdout


@pytest.mark.parametrize("command", ["bounds", "design", "verify"])
def test_defaults_are_work_budgets_with_a_long_guard(command: str) -> None:
    """The default result depends on work counts: the wall-clock guard defaults far beyond
    what any documented example takes (an hour), and bounds has a default box budget."""
    import importlib

    from vimcert.cli.commands import COMMANDS

    module, attr = COMMANDS[command]
    cmd = getattr(importlib.import_module(module), attr)
    params = {p.name: p for p in cmd.params}
    assert params["budget_s"].default >= 3600.0
    if command == "bounds":
        assert params["max_boxes"].default == DEFAULT_BOXES


@pytest.mark.slow
def test_every_quantity_is_branched_at_a_small_box_budget(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # rounds of 8192 boxes gave the whole of such a budget to min eig H, one box each else
    doc = run_inproc(capsys, "bounds", "--robot", "ur5", "--max-boxes", "600", "--json").json()
    boxes = [doc["c_H"]["boxes"], doc["zeta"]["boxes"]]
    boxes += [doc["H_eig"]["min"]["boxes"], doc["H_eig"]["max"]["boxes"]]
    assert all(b > 1 for b in boxes) and sum(boxes) == doc["boxes"] <= 600
