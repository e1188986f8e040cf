"""Pinocchio models built in code: joints out of depth-first order, armatures.

``pin.crba`` (the simulated plant, the mass-matrix check) and ``pin.computeCoriolisMatrix``
assume that each joint's subtree follows it directly. :func:`RobotModel.from_pinocchio`
refuses models that break it, with one line; the oracle of which models break it is
independent of the rule it checks: H from Pinocchio's RNEA, column by column, which makes
no ordering assumption (``tests/random_trees.py``), against ``pin.crba``'s H.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from random_trees import mass_matrix_by_rnea

from vimcert.errors import URDFError
from vimcert.robot import RobotModel, load_robot


def _any_order_tree(seed: int, n: int) -> pin.Model:
    """A random revolute tree whose joints attach to any earlier joint (any order)."""
    rng = np.random.default_rng(seed)
    model = pin.Model()
    for k in range(1, n + 1):
        axis = rng.normal(size=3)
        joint = pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis))
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.3)
        jid = model.addJoint(int(rng.integers(0, k)), joint, placement, f"j{k}")
        a = rng.normal(size=(3, 3))
        inertia = pin.Inertia(float(rng.uniform(0.1, 3.0)), rng.normal(size=3) * 0.2, a @ a.T)
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    return model


def _crba_is_right(model: pin.Model, seed: int) -> bool:
    q = np.random.default_rng(seed).uniform(-np.pi, np.pi, model.nq)  # all revolute: nq = nv
    H = pin.crba(model, model.createData(), q)
    H = np.triu(H) + np.triu(H, 1).T
    return bool(np.allclose(H, mass_matrix_by_rnea(model, q), rtol=1e-9, atol=1e-9))


@settings(max_examples=60, deadline=None, database=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 6))
def test_refused_exactly_when_pinocchio_gets_H_wrong(seed: int, n: int) -> None:
    model = _any_order_tree(seed, n)
    crba_right = _crba_is_right(model, seed)
    try:
        robot = RobotModel.from_pinocchio(model, name="tree", source=f"tree:{seed}")
    except URDFError as exc:
        assert not crba_right, f"refused a model crba handles: {exc}"
        assert "depth-first order" in exc.message and "\n" not in exc.message
    else:
        assert crba_right, "accepted a model whose crba H is wrong"
        assert robot.n == n


def test_the_hypothesis_counterexample_is_refused() -> None:
    # a child of j1 added after j2's branch: crba's H[0, 3] was 0 (seed 41408 of the old trees)
    model = pin.Model()
    for parent, name in ((0, "j1"), (1, "j2"), (2, "j3"), (1, "j4")):
        jid = model.addJoint(parent, pin.JointModelRZ(), pin.SE3.Random(), name)
        model.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
    RobotModel.from_pinocchio(model, name="ok", source="dfs")  # depth first: accepted
    model = pin.Model()
    for parent, name in ((0, "j1"), (1, "j2"), (1, "j3"), (2, "j4")):
        jid = model.addJoint(parent, pin.JointModelRZ(), pin.SE3.Random(), name)
        model.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(URDFError, match="'j4' \\(child of 'j2'\\) comes after 'j3'"):
        RobotModel.from_pinocchio(model, name="bad", source="not-dfs")


def test_armature_is_refused() -> None:
    model = pin.Model(load_robot("planar2").model)
    model.armature = np.array([0.0, 0.5])
    with pytest.raises(URDFError, match=r"joint 'joint2' has armature 0\.5"):
        RobotModel.from_pinocchio(model, name="arm", source="armature")
