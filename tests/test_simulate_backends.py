"""The compiled CasADi backend against the Pinocchio loop (the reference)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from vimcert.robot import load_robot
from vimcert.simulate import build_scenario, run_scenario, simulate
from vimcert.simulate.fast import fast_supported, frame_kinematics
from vimcert.simulate.rigid_body import RigidBody
from vimcert.simulate.scenarios import scenario_spec


def test_frame_jacobian_matches_pinocchio_on_ur5() -> None:
    robot = load_robot("ur5")
    body = RigidBody(robot.model.copy(), robot.to_pinocchio_q)
    frame = body.frame_id(robot.ee_frame)
    theta = ca.SX.sym("theta", robot.n)
    pos, J = frame_kinematics(robot, theta, frame)
    fn = ca.Function("fk", [theta], [pos, J])
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(-3, 3, robot.n)
        p_c, J_c = (np.array(v) for v in fn(q))
        assert np.allclose(p_c.ravel(), body.frame_position(q, frame), atol=1e-12)
        assert np.allclose(J_c, body.frame_jacobian(q, frame), atol=1e-12)


def _spec(**changes: object) -> dict[str, object]:
    spec = scenario_spec("park-choi-fig3")
    spec.update({"t_end": 0.3, "dt": 5e-4})
    spec.update(changes)
    return spec


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"policy": {"kind": "symmetrised", "epsilon": 0.1}},
        {"policy": {"kind": "constant"}, "controller": {"mass_scale": 1.3}},
        {"torque_source": {"kind": "observer", "gain": 30.0}},
        {"controller": {"law": "pd_gravity"}, "policy": {"kind": "constant"}},
    ],
)
def test_backends_agree(changes: dict[str, object]) -> None:
    fast = simulate(build_scenario(_spec(**changes)), backend="casadi")
    ref = simulate(build_scenario(_spec(**changes)), backend="pinocchio")
    assert fast.summary["backend"] == "casadi" and ref.summary["backend"] == "pinocchio"
    for name in ("q", "qdot", "K", "Kdot", "d", "d_used", "tau", "H", "Hdot", "V", "Vdot"):
        a, b = getattr(fast.log, name), getattr(ref.log, name)
        scale = max(1.0, float(np.abs(b).max()))
        assert np.abs(a - b).max() <= 1e-9 * scale, name


def test_mass_mismatch_changes_the_run() -> None:
    # The false variant of the agreement: a different controller model gives another motion.
    a = run_scenario(_spec(policy={"kind": "constant"}), backend="casadi").log.q
    b = run_scenario(
        _spec(policy={"kind": "constant"}, controller={"mass_scale": 1.3}), backend="casadi"
    ).log.q
    assert np.abs(a - b).max() > 1e-3


def test_safe_policy_and_adaptive_fall_back_to_pinocchio() -> None:
    assert not fast_supported(build_scenario(_spec(policy={"kind": "safe"})))
    assert not fast_supported(build_scenario(_spec(integrator="adaptive")))
    r = run_scenario(_spec(policy={"kind": "safe"}, t_end=0.05))
    assert r.summary["backend"] == "pinocchio"


def test_auto_uses_pinocchio_when_no_c_compiler(monkeypatch: pytest.MonkeyPatch) -> None:
    scenario = build_scenario(_spec(t_end=0.02))
    assert fast_supported(scenario)
    assert simulate(scenario).summary["backend"] == "casadi"
    monkeypatch.setattr("vimcert.cbuild.shutil.which", lambda name: None)
    assert simulate(scenario).summary["backend"] == "pinocchio"
