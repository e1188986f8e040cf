"""The structural proof of H(q) > 0 against Pinocchio's H, and its use as every certificate's premise."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from random_trees import crba, random_revolute_tree

from vimcert.design import DesignSpec, design_gains
from vimcert.design.verify import verify_gains
from vimcert.dynamics.positivity import (
    MassMatrixPositivity,
    _inertia_along,
    mass_matrix_positivity,
)
from vimcert.robot import RobotModel


def _ancestors(model: pin.Model, jid: int) -> set[int]:
    out, j = set(), model.parents[jid]
    while j > 0:
        out.add(j)
        j = model.parents[j]
    return out


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 6), st.booleans())
def test_kinetic_energy_bound_behind_the_proof(seed: int, n: int, prismatic: bool) -> None:
    # The proof's inequality, checked on its own: with no moving ancestor, joint j alone
    # gives qdot^T H qdot >= qdot_j^2 s_j; the s_j of this module must make it hold.
    robot = random_revolute_tree(seed, n, prismatic=prismatic)
    proof = mass_matrix_positivity(robot)
    assert proof.proved  # random bodies have positive definite inertias
    rng = np.random.default_rng(seed)
    s = [float(_inertia_along(robot, j)) for j in range(n)]
    for _ in range(4):
        q = rng.uniform(-np.pi, np.pi, n)
        qd = rng.normal(size=n) * (rng.uniform(size=n) < 0.6)
        if not np.any(qd):
            continue
        H = crba(robot, q)
        energy = float(qd @ H @ qd)
        moving = {j + 1 for j in range(n) if qd[j] != 0}
        roots = [j for j in moving if not (_ancestors(robot.model, j) & moving)]
        for j in roots:
            assert energy >= qd[j - 1] ** 2 * s[j - 1] * (1 - 1e-9) - 1e-12
        assert np.linalg.eigvalsh(H)[0] > 0


def _point_mass_on_axis_chain(on_axis: bool) -> RobotModel:
    # two revolute joints about z; the second body is a point mass at (0, 0, 0.3) (on its
    # own axis: no inertia along its motion) or at (0.3, 0, 0) (off it)
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(
        j1, pin.Inertia(1.0, np.array([0.5, 0, 0]), np.eye(3) * 0.01), pin.SE3.Identity()
    )
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([1.0, 0, 0])), "j2")
    lever = np.array([0, 0, 0.3]) if on_axis else np.array([0.3, 0, 0])
    model.appendBodyToJoint(j2, pin.Inertia(1.0, lever, np.zeros((3, 3))), pin.SE3.Identity())
    return RobotModel.from_pinocchio(model, name="pm", source="test")


def test_a_point_mass_on_its_own_axis_is_not_proved_and_h_is_singular_there() -> None:
    on, off = (_point_mass_on_axis_chain(v) for v in (True, False))
    assert mass_matrix_positivity(off).proved
    proof = mass_matrix_positivity(on)
    assert not proof.proved and proof.weakest_joint == "j2" and proof.weakest_inertia == 0.0
    assert "not proved" in proof.statement and proof.to_dict()["positive_definite"] == "sampled"
    # the oracle agrees that nothing else holds H up: qdot = e_2 moves no mass
    assert np.linalg.eigvalsh(crba(on, np.zeros(2)))[0] == pytest.approx(0.0, abs=1e-12)


def test_design_is_not_certified_without_the_proof(monkeypatch: pytest.MonkeyPatch) -> None:
    spec = DesignSpec("paper-eq37", k_min=(180.0, 120.0), tol=1e-3, budget_s=60.0)
    proved = design_gains(spec, robot="planar2")
    assert proved.certified and proved.mass_matrix["positive_definite"] == "proved"
    unproved = MassMatrixPositivity(False, "joint2", 0.0, "H(q) > 0 is not proved: test")
    monkeypatch.setattr("vimcert.design.result.mass_matrix_positivity", lambda robot: unproved)
    res = design_gains(spec, robot="planar2")
    assert not res.certified and res.status.startswith("not certified: H(q) > 0 is not proved")


def test_verify_is_not_ok_without_the_proof(monkeypatch: pytest.MonkeyPatch) -> None:
    example = Path(__file__).resolve().parents[1] / "examples" / "park-choi-2link.yaml"
    kwargs = {"conditions": ["paper-eq37"], "vmax_probes": 0}
    assert verify_gains(example, **kwargs).ok
    unproved = MassMatrixPositivity(False, "joint2", 0.0, "H(q) > 0 is not proved: test")
    monkeypatch.setattr("vimcert.design.verify.mass_matrix_positivity", lambda robot: unproved)
    res = verify_gains(example, **kwargs)
    # the margins hold, but no check (and not the file) reads certified without the premise
    assert all(c.certificate.certified and not c.ok for c in res.checks) and not res.ok
    assert not any(c["certified"] for c in res.to_dict()["checks"])
    assert res.to_dict()["mass_matrix"]["positive_definite"] == "sampled"
