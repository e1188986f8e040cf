"""`design --wrench-max F,TAU --frame NAME`: a certified Jacobian bound maps a wrench to |d|."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest
from conftest import assert_one_line_error, run_inproc

from vimcert.design.wrench import parse_wrench, wrench_torque_bound
from vimcert.errors import FrameNotFound, InputError
from vimcert.robot import RobotModel, load_robot


def _jacobians(robot: RobotModel, frame: str, Q: np.ndarray) -> np.ndarray:
    """Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobians at each row of Q (the oracle)."""
    data = robot.model.createData()
    fid = robot.model.getFrameId(frame)
    out = [
        np.asarray(
            pin.computeFrameJacobian(
                robot.model, data, robot.to_pinocchio_q(q), fid, pin.LOCAL_WORLD_ALIGNED
            )
        ).reshape(6, robot.n)
        for q in Q
    ]
    return np.array(out)


def _worst_torque(J: np.ndarray, F: float, TAU: float, rng: np.random.Generator) -> float:
    """Largest |J^T w| over random wrenches on the bound's boundary (|f| = F, |m| = TAU)."""
    f = rng.normal(size=(len(J), 64, 3))
    m = rng.normal(size=(len(J), 64, 3))
    f *= F / np.linalg.norm(f, axis=-1, keepdims=True)
    m *= TAU / np.linalg.norm(m, axis=-1, keepdims=True)
    w = np.concatenate([f, m], axis=-1)
    return float(np.max(np.linalg.norm(np.einsum("kij,kwi->kwj", J, w), axis=-1)))


@pytest.mark.parametrize(
    ("name", "frame", "half"),
    [("planar2", "tool0", 1.0), ("planar2-rods", "joint2", 2.5), ("ur5", "tool0", 0.4)],
)
def test_bound_holds_against_pinocchio(name: str, frame: str, half: float) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(3)
    centre = rng.uniform(-1.0, 1.0, robot.n)
    lo, hi = centre - half, centre + half
    b = wrench_torque_bound(robot, lo, hi, frame, 7.0, 1.5)
    Q = rng.uniform(lo, hi, (400, robot.n))
    J = _jacobians(robot, frame, Q)
    jv = np.linalg.norm(J[:, :3], ord=2, axis=(-2, -1)).max()
    jw = np.linalg.norm(J[:, 3:], ord=2, axis=(-2, -1)).max()
    assert b.jv_norm >= jv and b.jw_norm >= jw
    assert b.jv_sampled <= b.jv_norm and b.jw_sampled <= b.jw_norm
    assert b.torque_max >= _worst_torque(J, 7.0, 1.5, rng)
    assert b.torque_max >= b.jv_norm * 7.0 + b.jw_norm * 1.5
    # the sampled side is a real value: no higher than the certified one, and the search
    # finds at least what 400 random configurations find (to 2 %)
    assert b.jv_sampled >= 0.98 * jv and b.jw_sampled >= 0.98 * jw


def test_a_bound_for_a_smaller_box_is_violated_outside_it() -> None:
    """The check can fail: the bound of a small box does not hold on the whole box."""
    robot = load_robot("planar2")
    small = wrench_torque_bound(robot, [-0.1, 1.4], [0.1, 1.6], "tool0", 10.0, 0.0)
    Q = np.random.default_rng(0).uniform(-np.pi, np.pi, (400, 2))
    J = _jacobians(robot, "tool0", Q)
    assert np.linalg.norm(J[:, :3], ord=2, axis=(-2, -1)).max() > small.jv_norm


def test_planar2_bound_is_tight() -> None:
    # both links 0.5 m: ||J_v|| peaks at q2 = 0 (sqrt(1.25)), J_w = [1, 1] (sqrt 2)
    b = wrench_torque_bound(load_robot("planar2"), [-1, -1], [1, 1], "tool0", 1.0, 1.0)
    assert np.sqrt(1.25) <= b.jv_norm <= np.sqrt(1.25) * 1.002
    assert np.sqrt(2.0) <= b.jw_norm <= np.sqrt(2.0) * (1 + 1e-9)


def test_parse_and_frame_errors() -> None:
    for text in ("1", "1,2,3", "a,1", "nan,1", "-1,1", "0,0", "1e9,1"):
        with pytest.raises(InputError):
            parse_wrench(text)
    with pytest.raises(FrameNotFound, match="nope"):
        wrench_torque_bound(load_robot("planar2"), [-1, -1], [1, 1], "nope", 1.0, 1.0)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (("--wrench-max", "3"), "give F,TAU"),
        (("--wrench-max", "inf,1"), "not a number in"),
        (("--wrench-max", "1,x"), "not a number"),
        (("--frame", "tool0"), "give --wrench-max"),
        (("--wrench-max", "1,1", "--frame", "nope"), "no frame named 'nope'"),
        (("--wrench-max", "1,1", "--condition", "paper-eq37"), "not designed to a requirement"),
    ],
)
def test_cli_refuses_bad_wrench_options(
    capsys: pytest.CaptureFixture[str], extra: tuple[str, ...], message: str
) -> None:
    res = run_inproc(capsys, "design", "--robot", "planar2", *extra)
    assert_one_line_error(res, 2, message)
    res = run_inproc(capsys, "design", "--robot", "planar2", "--json", *extra)
    assert res.code == 2 and json.loads(res.stdout)["error"]["message"]


def test_design_to_a_wrench(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    out = tmp_path / "g.yaml"
    args = ["design", "--robot", "planar2", "--vmax", "16", "--k-min", "30", "--x0-max", "0.2"]
    args += ["--wrench-max", "2,0.5", "--frame", "tool0", "--json", "-o", str(out)]
    res = run_inproc(capsys, *args)
    assert res.code == 0, res.stderr
    doc = res.json()
    w = doc["wrench"]
    assert w["frame"] == "tool0" and w["units"]["torque_max"] == "N m"
    assert w["torque_max"] >= w["jv_norm"] * 2 + w["jw_norm"] * 0.5
    assert doc["requirement"]["d_max"] == w["torque_max"]
    assert doc["region"]["d_max"] >= w["torque_max"]  # the certificate covers the wrench
    assert "wrench" in out.read_text()
    res = run_inproc(capsys, "verify", str(out), "--no-bisect", "--json")
    assert res.code == 0, res.stderr
    again = res.json()["wrench"]  # re-proved by verify, not read back
    assert again["covered"] is True and again["torque_max"] == w["torque_max"]
    text = out.read_text()
    bigger = tmp_path / "bigger.yaml"  # a wrench the certified region does not cover
    bigger.write_text(text.replace("force_max: 2.0", "force_max: 20.0"))
    res = run_inproc(capsys, "verify", str(bigger), "--no-bisect", "--json")
    assert res.json()["wrench"]["covered"] is False
    assert res.json()["wrench"]["torque_max"] > 10 * w["jv_norm"]
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("force_max: 2.0", "force_max: .nan"))
    assert_one_line_error(run_inproc(capsys, "verify", str(bad), "--no-bisect"), 2, "wrench")
