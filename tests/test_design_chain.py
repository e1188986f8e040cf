"""`--lock`/`--joints` on design, verify and simulate: the gains file records the chain."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import assert_one_line_error, run_inproc

from vimcert.cli import main
from vimcert.design import gains_from_dict, load_gains
from vimcert.design.chain import ChainRecord
from vimcert.design.context import gains_context
from vimcert.errors import GainsError
from vimcert.robot import JointSelection, load_robot

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def locked_design(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A paper-eq34 design of the UR5 with joints 1 and 3 free, joint 2 locked at 0.3."""
    out = tmp_path_factory.mktemp("chain") / "g.yaml"
    with pytest.raises(SystemExit) as stop:
        main(
            [
                "design",
                "--robot",
                "ur5",
                "--lock",
                "joint2=0.3",
                "--joints",
                "joint1,joint3",
                "--condition",
                "paper-eq34",
                "--alpha",
                "0.5",
                "--k-min",
                "10",
                "--budget",
                "30",
                "--json",
                "-o",
                str(out),
            ]
        )
    assert stop.value.code == 0
    return out


def test_design_records_the_chain(locked_design: Path) -> None:
    doc = yaml.safe_load(locked_design.read_text())
    sel = doc["selection"]
    assert sel["robot"] == "ur5" and sel["source"] == "builtin:ur5"
    assert sel["joints"] == ["joint1", "joint3"]
    assert sel["locked"] == {"joint2": 0.3, "joint4": 0.0, "joint5": 0.0, "joint6": 0.0}
    assert len(doc["K0"]) == 2 and len(doc["workspace"]["q_min"]) == 2


def test_locked_design_round_trips_through_verify(
    locked_design: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ctx = gains_context(load_gains(locked_design))
    assert ctx.robot.joint_names == ("joint1", "joint3")
    assert dict(ctx.robot.locked)["joint2"] == 0.3
    # the rebuilt H is the full robot's (joint1, joint3) block at the locked values

    full = load_robot("ur5")
    q = np.array([0.1, 0.3, -0.2, 0.0, 0.0, 0.0])
    H_full = pin.crba(full.model, full.model.createData(), full.to_pinocchio_q(q))
    H_red = pin.crba(
        ctx.robot.model, ctx.robot.model.createData(), ctx.robot.to_pinocchio_q(q[[0, 2]])
    )
    assert np.allclose(np.triu(H_red), np.triu(H_full[np.ix_([0, 2], [0, 2])]))
    res = run_inproc(capsys, "verify", str(locked_design), "--no-bisect", "--json")
    assert res.code == 0, res.stderr
    assert res.json()["checks"][0]["certified"] is True


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.replace("joints: [joint1, joint3]", "joints: [joint1, joint4]"), "both free"),
        (lambda s: s.replace("joint5: 0.0, ", ""), "does not match"),
        (lambda s: s.replace("source: builtin:ur5", "source: builtin:ur10"), "does not match"),
        (lambda s: s.replace("joint2: 0.3", "joint2: .nan"), "not finite"),
        (lambda s: s.replace("joint2: 0.3", "joint2: 9.3"), "outside its limits"),
        (lambda s: s.replace("joint2: 0.3", "nojoint: 0.3"), "no joint named"),
    ],
)
def test_tampered_selection_is_refused(
    locked_design: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], edit, message: str
) -> None:
    text = locked_design.read_text()
    tampered = edit(text)
    assert tampered != text
    bad = tmp_path / "bad.yaml"
    bad.write_text(tampered)
    res = run_inproc(capsys, "verify", str(bad), "--no-bisect")
    assert_one_line_error(res, 2, message)
    res = run_inproc(capsys, "verify", str(bad), "--no-bisect", "--simulate", "--json")
    assert res.code == 2 and res.json()["error"]["message"]


def test_old_files_without_selection_keep_working() -> None:
    gf = load_gains(ROOT / "examples" / "park-choi-2link.yaml")
    assert gf.selection is None
    assert gains_context(gf).robot.n == 2
    assert "selection" not in gf.to_dict()


def test_record_validation() -> None:
    arm = load_robot("ur5", select=JointSelection.parse(["joint6=0.5"]))
    rec = ChainRecord.from_robot(arm)
    assert ChainRecord.from_dict(rec.to_dict()) == rec
    for bad in (
        [],
        {**rec.to_dict(), "extra": 1},
        {**rec.to_dict(), "joints": []},
        {**rec.to_dict(), "joints": ["joint1", "joint1"]},
        {**rec.to_dict(), "locked": {"joint6": "x"}},
        {**rec.to_dict(), "locked": {"joint6": True}},
        {**rec.to_dict(), "robot": 3},
    ):
        with pytest.raises(GainsError):
            ChainRecord.from_dict(bad)
    rec.check(arm)
    with pytest.raises(GainsError, match="does not match"):
        rec.check(load_robot("ur5"))
    doc = {"robot": "ur5", "K0": [[1.0]], "D": [[1.0]], "selection": rec.to_dict()}
    with pytest.raises(GainsError):  # 5 free joints recorded, K0 is 1x1
        gains_from_dict(doc)


def test_design_and_simulate_refuse_bad_selections(capsys: pytest.CaptureFixture[str]) -> None:
    for args, message in (
        (("design", "--robot", "planar2", "--lock", "nope=1"), "no joint named"),
        (("design", "--robot", "planar2", "--lock", "joint1"), "not NAME=VALUE"),
        (("design", "--robot", "planar2", "--lock", "joint1=inf"), "not finite"),
        (("design", "--robot", "planar2", "--joints", ","), "empty"),
        (("simulate", "--scenario", "park-choi-fig3", "--lock", "nope=0"), "no joint named"),
        (("simulate", "--scenario", "park-choi-fig3", "--lock", "joint2=0.1"), "K0"),
    ):
        res = run_inproc(capsys, *args)
        assert_one_line_error(res, 2, message)


def test_urdf_chain_round_trips_from_another_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A URDF design saved in a sub-folder records a path verify can follow, and the chain."""
    monkeypatch.chdir(ROOT / "tests" / "data")
    out = tmp_path / "sub" / "g.yaml"
    out.parent.mkdir()
    args = ["design", "--urdf", "tree_mixed.urdf", "--lock", "side=0.2", "--lock", "slide=0.1"]
    args += ["--vmax", "2", "--condition", "paper-eq34", "--alpha", "0.5", "--k-min", "10"]
    res = run_inproc(capsys, *args, "--budget", "30", "--json", "-o", str(out))
    assert res.code == 0, res.stderr
    doc = yaml.safe_load(out.read_text())
    assert doc["selection"]["source"] == "tree_mixed.urdf"
    assert doc["selection"]["joints"] == ["yaw", "elbow"]
    monkeypatch.chdir(tmp_path)
    res = run_inproc(capsys, "verify", str(out), "--no-bisect", "--json")
    assert res.code == 0, res.stderr
    assert res.json()["selection"]["locked"] == {"side": 0.2, "slide": 0.1}
