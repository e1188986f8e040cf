"""The mass matrix the bounds and the H(q) > 0 proof are about.

Two cases, each with its true and false variant:

- an inertia with a slightly negative principal moment passes the URDF check (its
  triangle inequalities have a relative slack of 1e-6), so the positivity proof must look
  beyond each joint's own body along its own motion, or it calls ``H(q) > 0`` proved while
  H is indefinite near one angle;
- inertia constants are not snapped to zero below an absolute threshold: a small robot
  (1e-9 kg links, 1 mm) keeps its rotational inertia, and its certified max eig H is at
  least the URDF's (Pinocchio's) at q = 0.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.random_trees import crba
from vimcert.bounds.workspace.driver import workspace_bounds
from vimcert.design.verify import verify_gains
from vimcert.dynamics import build_dynamics
from vimcert.dynamics.positivity import mass_matrix_positivity
from vimcert.robot import RobotModel, Workspace, load_urdf

_INDEFINITE_URDF = """<robot name="indef"><link name="base"/>
 <link name="l1"><inertial><mass value="1"/>
  <inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial></link>
 <link name="l2"><inertial><origin xyz="0 0 0" rpy="0 0 0.3"/><mass value="1"/>
  <inertia ixx="{ixx}" iyy="0.5" izz="0.5" ixy="0" ixz="0" iyz="0"/></inertial></link>
 <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="1 0 0"/>
  <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
 <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/>
  <limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>"""


def _two_bodies(eps: float, moment: float, yaw: float) -> RobotModel:
    # j1 about x carries eps about x; j2 about z at the same point carries a body whose
    # principal moments are (moment, 0.5, 0.5), turned by yaw about z: H_11 at q2 = -yaw
    # is eps + moment, every other entry of H there is 0 or 0.5
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(j1, pin.Inertia(1.0, np.zeros(3), np.eye(3) * eps), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3.Identity(), "j2")
    rot = pin.rpy.rpyToMatrix(0.0, 0.0, yaw)
    i_c = rot @ np.diag([moment, 0.5, 0.5]) @ rot.T
    body = pin.Inertia(1.0, np.zeros(3), np.eye(3))
    body.inertia = i_c  # the constructor refuses an indefinite tensor; the URDF parser does not
    model.appendBodyToJoint(j2, body, pin.SE3.Identity())
    return RobotModel.from_pinocchio(model, name="two", source="test")


def test_the_urdf_check_admits_the_indefinite_body_and_the_proof_refuses_it(
    tmp_path: Path,
) -> None:
    path = tmp_path / "indef.urdf"
    path.write_text(_INDEFINITE_URDF.format(ixx="-4e-7"))
    robot = load_urdf(path)  # loads: the triangle slack and the sampled H check both pass
    assert np.linalg.eigvalsh(crba(robot, np.array([0.0, -0.3])))[0] < -2e-7  # oracle
    proof = mass_matrix_positivity(robot)
    assert not proof.proved and proof.weakest_joint == "j2"
    assert "not positive semidefinite" in proof.statement
    # true variant: the same file with a positive moment is proved, and H > 0 there
    path.write_text(_INDEFINITE_URDF.format(ixx="4e-7"))
    good = load_urdf(path)
    assert mass_matrix_positivity(good).proved
    assert np.linalg.eigvalsh(crba(good, np.array([0.0, -0.3])))[0] > 0


@settings(max_examples=30, deadline=None)
@given(
    st.floats(1e-6, 1e-3),
    st.floats(-1.0, 1.0).filter(lambda x: abs(x) >= 0.01),
    st.floats(-1.0, 1.0),
)
def test_proved_only_where_no_body_is_indefinite(eps: float, ratio: float, yaw: float) -> None:
    # moment = ratio * 2 eps: negative ratios below -1/2 make H indefinite at q2 = -yaw
    # (|moment| >= 2e-8, far above the rounding of the turned tensor, ~1e-16)
    moment = ratio * 2.0 * eps
    robot = _two_bodies(eps, moment, yaw)
    proof = mass_matrix_positivity(robot)
    lam = np.linalg.eigvalsh(crba(robot, np.array([0.0, -yaw])))[0]
    assert proof.proved == (moment >= 0.0)
    if proof.proved:
        assert lam > 0
    if moment < -eps * (1 + 1e-6):  # the false variant: the old per-joint check passes
        assert lam < 0 and not proof.proved


_TINY_URDF = """<robot name="tiny"><link name="base"/>
 <link name="l1"><inertial><origin xyz="{c} 0 0"/><mass value="{m}"/>
  <inertia ixx="{i1}" iyy="{i2}" izz="{i2}" ixy="0" ixz="0" iyz="0"/></inertial></link>
 <link name="l2"><inertial><origin xyz="{c} 0 0"/><mass value="{m}"/>
  <inertia ixx="{i1}" iyy="{i2}" izz="{i2}" ixy="0" ixz="0" iyz="0"/></inertial></link>
 <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
  <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
 <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
  <origin xyz="{length} 0 0"/><axis xyz="0 0 1"/>
  <limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>"""


def _tiny_arm(tmp: Path, mass: float, length: float) -> RobotModel:
    i2 = mass * length**2 / 10
    text = _TINY_URDF.format(m=mass, c=length / 2, i1=i2 / 10, i2=i2, length=length)
    path = tmp / "tiny.urdf"
    path.write_text(text)
    return load_urdf(path)


@pytest.mark.parametrize(
    ("mass", "length"),
    [(1.0, 1.0), (1e-3, 1e-2), (1e-9, 1e-3), (1e-12, 1e-4)],
)
def test_small_robots_are_bounded_as_the_urdf_says(
    tmp_path: Path, mass: float, length: float
) -> None:
    robot = _tiny_arm(tmp_path, mass, length)
    wb = workspace_bounds(
        build_dynamics(robot), Workspace.from_robot(robot, vmax=1.0), max_boxes=40
    )
    rng = np.random.default_rng(1)
    qs = np.vstack([np.zeros(2), rng.uniform(-1.0, 1.0, (40, 2))])
    eig = np.array([np.linalg.eigvalsh(crba(robot, q)) for q in qs])
    top, bottom = float(eig[:, 1].max()), float(eig[:, 0].min())
    noise = 1e-12 * top
    assert wb.H_eig_max.upper >= top - noise
    assert wb.H_eig_min.lower <= bottom + noise
    # false variant: a certified side moved inwards by 1 % is beaten by the same samples
    assert wb.H_eig_max.upper * 0.99 < top or wb.H_eig_min.lower * 1.01 > bottom


@pytest.mark.parametrize(("ixx", "ok"), [("-4e-7", False), ("4e-7", True)])
def test_verify_is_not_ok_on_the_indefinite_body(tmp_path: Path, ixx: str, ok: bool) -> None:
    # end to end: on the base commit verify said ok (exit 0) with H indefinite at (0, -0.3)
    (tmp_path / "indef.urdf").write_text(_INDEFINITE_URDF.format(ixx=ixx))
    gains = tmp_path / "gains.yaml"
    gains.write_text(
        "urdf: indef.urdf\ncondition: [paper-eq37]\nalpha: 0.75\nmu: 0.0\n"
        "K0: [[10.0, 0.0], [0.0, 10.0]]\nD: [[5.0, 0.0], [0.0, 5.0]]\n"
    )
    res = verify_gains(gains, conditions=["paper-eq37"], vmax_probes=0)
    # the margin alone holds either way; the check's verdict carries the premise
    assert all(c.certificate.certified for c in res.checks)
    assert all(c.ok is ok for c in res.checks)
    assert res.ok is ok
    assert res.to_dict()["mass_matrix"]["positive_definite"] == ("proved" if ok else "sampled")


def test_no_check_reads_certified_without_the_premise(tmp_path: Path) -> None:
    (tmp_path / "indef.urdf").write_text(_INDEFINITE_URDF.format(ixx="-4e-7"))
    gains = tmp_path / "gains.yaml"
    gains.write_text(
        "urdf: indef.urdf\ncondition: [paper-eq37]\nalpha: 0.75\nmu: 0.0\n"
        "K0: [[10.0, 0.0], [0.0, 10.0]]\nD: [[5.0, 0.0], [0.0, 5.0]]\n"
    )
    doc = verify_gains(gains, conditions=["paper-eq37"], vmax_probes=0).to_dict()
    assert not doc["ok"]
    assert not any(c["certified"] for c in doc["checks"])
