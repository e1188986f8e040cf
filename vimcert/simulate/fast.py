"""Compiled closed loop: the same equations as :mod:`.closed_loop`, as one JIT-compiled RK4 step.

The plant is still the full rigid-body dynamics, ``qddot = H(q)^-1 (tau + d - C(q, qdot) qdot
- g(q))``, with H, C (Christoffel form, so ``Hdot = C + C^T``) and g from vimcert's CasADi port
of the composite-rigid-body algorithm (:mod:`vimcert.dynamics`, tested against Pinocchio), and
the end-effector Jacobian from a CasADi forward-kinematics chain over the Pinocchio model. The
controller (6) uses the same expressions scaled by the controller's mass factor. One RK4 step
is a CasADi Function, generated as C, compiled with gcc and iterated by a C loop
(:mod:`.native`), so the hot loop never
returns to Python. The Pinocchio backend (:mod:`.integrate`) is the reference; the tests hold
the two to agree.

Supported: fixed-step RK4, policies constant / paper26 / symmetrised, either torque source,
both controller laws. The safe policy (generalised eigenvalues) and the adaptive integrator
run on the Pinocchio backend.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from vimcert.errors import SolverError
from vimcert.progress import ProgressFn, report_progress
from vimcert.simulate.integrate import rk4_step
from vimcert.simulate.native import NativeLoop, compile_loop
from vimcert.simulate.policies import PaperUpdateRule, Symmetrised
from vimcert.simulate.scenarios import Scenario

__all__ = ["fast_supported", "frame_kinematics", "integrate_fast"]


def fast_supported(scenario: Scenario) -> bool:
    """Whether the compiled backend can run ``scenario`` (else use the Pinocchio loop)."""
    policy = scenario.loop.policy
    ok_policy = not policy.varying or isinstance(policy, PaperUpdateRule | Symmetrised)
    return scenario.integrator == "rk4" and ok_policy


def _rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rodrigues' rotation about a unit ``axis`` by ``angle``."""
    k = ca.DM(axis)
    Kx = ca.DM([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return ca.DM.eye(3) + ca.sin(angle) * Kx + (1 - ca.cos(angle)) * (k @ k.T - ca.DM.eye(3))


def frame_kinematics(robot: Any, theta: ca.SX, frame: int) -> tuple[ca.SX, ca.SX]:
    """World position and 6 x n world-aligned Jacobian (linear rows first) of a frame.

    Parameters
    ----------
    robot
        A :class:`vimcert.robot.RobotModel` (its Pinocchio model, joint kinds and axes).
    theta
        n x 1 joint coordinates.
    frame
        Pinocchio frame index.
    """
    model: pin.Model = robot.model
    n = robot.n
    R: dict[int, Any] = {0: ca.DM.eye(3)}
    p: dict[int, Any] = {0: ca.DM.zeros(3, 1)}
    omega_cols: dict[int, Any] = {}
    for j in range(1, model.njoints):
        parent = model.parents[j]
        M = model.jointPlacements[j]
        Rj = R[parent] @ ca.DM(np.asarray(M.rotation))
        pj = p[parent] + R[parent] @ ca.DM(np.asarray(M.translation))
        idx = model.joints[j].idx_v
        axis = np.asarray(robot.joint_axes[idx], dtype=float)
        if robot.joint_kinds[idx] == "prismatic":
            pj = pj + Rj @ ca.DM(axis) * theta[idx]
            omega_cols[idx] = ca.DM.zeros(3, 1)
        else:
            omega_cols[idx] = Rj @ ca.DM(axis)
            Rj = Rj @ _rotation(axis, theta[idx])
        R[j], p[j] = Rj, pj
    f = model.frames[frame]
    pos = p[f.parentJoint] + R[f.parentJoint] @ ca.DM(np.asarray(f.placement.translation))
    # Angular velocity columns: joint axes of the frame's ancestors.
    ancestors = set()
    j = f.parentJoint
    while j > 0:
        ancestors.add(model.joints[j].idx_v)
        j = model.parents[j]
    ang = ca.horzcat(*[omega_cols[i] if i in ancestors else ca.DM.zeros(3, 1) for i in range(n)])
    return pos, ca.vertcat(ca.jacobian(pos, theta), ang)


def _spd_solve(H: ca.SX, b: ca.SX) -> ca.SX:
    """Solve ``H x = b`` for symmetric positive definite H by an explicit Cholesky factor.

    Far fewer operations than CasADi's symbolic QR for the small n of a robot arm.
    """
    n = H.shape[0]
    L = [[ca.SX(0) for _ in range(n)] for _ in range(n)]
    for j in range(n):
        s = H[j, j] - sum((L[j][k] * L[j][k] for k in range(j)), ca.SX(0))
        L[j][j] = ca.sqrt(s)
        for i in range(j + 1, n):
            t = H[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))
            L[i][j] = t / L[j][j]
    y = [ca.SX(0)] * n
    for i in range(n):
        y[i] = (b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))) / L[i][i]
    x = [ca.SX(0)] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))) / L[i][i]
    return ca.vertcat(*x)


@dataclass(frozen=True)
class _Compiled:
    loop: NativeLoop
    ny: int


_CACHE: dict[tuple[Any, ...], _Compiled] = {}

#: gcc flags for the generated step (compiled once per model and policy, then cached on disk;
#: the cache key includes the CPU, so a -march=native library never runs on another one).
#: The step is straight-line floating-point code, what -O3 -march=native speed up over -O2.
FLAGS = ("-O3", "-march=native")


def _rigid_body_terms(scenario: Scenario) -> ca.Function:
    """``(theta, v) -> (H, Hdot, g, 1/2 grad_q(v^T H v), J)`` of the plant, symbolic."""
    from vimcert.dynamics import build_dynamics

    loop = scenario.loop
    robot = scenario.robot
    n = loop.n
    dyn = build_dynamics(robot)  # type: ignore[arg-type]
    frame = loop.frame if loop.frame >= 0 else loop.plant.frame_id(robot.ee_frame)
    theta_s, v_s = ca.SX.sym("theta", n), ca.SX.sym("v", n)
    _, J_s = frame_kinematics(robot, theta_s, frame)
    H_s = dyn.H_fn(theta_s)
    dH = ca.horzsplit(dyn.dH_fn(theta_s), n)  # [dH/dq_0, ..., dH/dq_{n-1}]
    # Christoffel C from the partials of H: Hdot = sum_i dH/dq_i v_i, and
    # C v = Hdot v - 1/2 grad_q(v^T H v), C^T v = 1/2 grad_q(v^T H v), where
    # grad_q(v^T H v)_i = v^T dH/dq_i v; cheaper than forming the n^3-term matrix C.
    Hdot_s = sum((dH[i] * v_s[i] for i in range(n)), ca.SX.zeros(n, n))
    half_grad_s = ca.vertcat(*[0.5 * ca.bilin(dH[i], v_s, v_s) for i in range(n)])
    return ca.Function("rigid", [theta_s, v_s], [H_s, Hdot_s, dyn.g_fn(theta_s), half_grad_s, J_s])


def _build(scenario: Scenario) -> _Compiled:
    """The scenario's closed loop as one compiled RK4 step and its per-sample values.

    The closed loop's terms (``parts``) are one expression graph that both the step and the
    values read, so they stay in one function; the plant's rigid-body terms are built apart.
    """
    loop = scenario.loop
    n = loop.n
    policy = loop.policy
    varying = policy.varying
    observer = loop.use_observer
    size = loop.size
    x = ca.SX.sym("x", size)
    # Held inputs: q_d, wrench, joint torque; then parameters (D, K0, alpha, eps, scale, ko, dt).
    u = ca.SX.sym("u", n + 6 + n)
    prm = ca.SX.sym("prm", 2 * n * n + 5)
    q_d, wrench, tau_ext = u[:n], u[n : n + 6], u[n + 6 :]
    D = ca.reshape(prm[: n * n], n, n)
    K0 = ca.reshape(prm[n * n : 2 * n * n], n, n)
    alpha, eps, scale, ko, dt = (prm[2 * n * n + i] for i in range(5))
    rigid = _rigid_body_terms(scenario)

    def parts(xs: ca.SX) -> dict[str, ca.SX]:
        theta, v = xs[:n], xs[n : 2 * n]
        off = 2 * n
        if varying:
            K = ca.reshape(xs[off : off + n * n], n, n)
            off += n * n
        else:
            K = K0
        H, Hdot, g, half_grad, J = rigid(theta, v)
        Cv = Hdot @ v - half_grad
        e = theta - q_d
        feedforward = Cv + g if loop.law == "eq6" else g  # Eq. (6), or PD plus gravity
        tau = scale * feedforward - D @ v - K @ e
        d = J.T @ wrench + tau_ext
        qdd = _spd_solve(H, tau + d - Cv - g)
        out = {"theta": theta, "v": v, "K": K, "e": e, "tau": tau, "d": d, "qdd": qdd}
        out["H"], out["Hdot"] = H, Hdot
        d_used = d
        if observer:
            z = xs[off : off + n]
            r = ko * (scale * H @ v - z)
            out["zdot"] = tau + scale * half_grad - scale * g + r
            d_used = r
        out["d_used"] = d_used
        if varying:
            Hdot_c = scale * Hdot
            sq = ca.dot(v, v)
            rate = 2.0 / (alpha * ca.fmax(sq, eps**2)) * (v @ d_used.T) + Hdot_c / alpha
            Kdot = ca.if_else(sq >= eps**2, rate, ca.SX.zeros(n, n))
            if isinstance(policy, Symmetrised):
                Kdot = 0.5 * (Kdot + Kdot.T)
        else:
            Kdot = ca.SX.zeros(n, n)
        out["Kdot"] = Kdot
        return out

    def rhs(xs: ca.SX) -> ca.SX:
        s = parts(xs)
        pieces = [s["v"], s["qdd"]]
        if varying:
            pieces.append(ca.vec(s["Kdot"]))
        if observer:
            pieces.append(s["zdot"])
        return ca.vertcat(*pieces)

    x_next = rk4_step(lambda _t, xs: rhs(xs), 0.0, x, dt)
    s = parts(x)
    outputs = [s["tau"], s["d"], s["d_used"], s["qdd"], ca.vec(s["Kdot"]), ca.vec(s["H"])]
    outputs.append(ca.vec(s["Hdot"]))
    # Dense outputs: the C driver strides by numel, so no structural zero may be dropped.
    # cse merges the subexpressions the four RK4 stages and the outputs share.
    step = ca.Function("step", [x, u, prm], [ca.cse(ca.densify(x_next))])
    values = ca.Function("values", [x, u, prm], [ca.cse(ca.densify(ca.vertcat(*outputs)))])
    return _Compiled(compile_loop(step, values, FLAGS), int(values.numel_out(0)))


def _key(scenario: Scenario) -> tuple[Any, ...]:
    loop = scenario.loop
    return (
        scenario.robot.name,
        getattr(scenario.robot, "source", ""),
        loop.policy.name,
        loop.law,
        loop.use_observer,
        loop.frame,
        loop.n,
    )


def _params(scenario: Scenario) -> np.ndarray:
    loop = scenario.loop
    policy = loop.policy
    rule = policy.inner if isinstance(policy, Symmetrised) else policy
    eps = float(rule.epsilon) if isinstance(rule, PaperUpdateRule) else 1.0
    scale = float((scenario.spec.get("controller") or {}).get("mass_scale", 1.0))
    return np.concatenate(
        [
            loop.D.ravel(order="F"),
            loop.K0.ravel(order="F"),
            [scenario.alpha, eps, scale, loop.observer_gain, scenario.dt],
        ]
    )


def integrate_fast(
    scenario: Scenario, progress: ProgressFn | None = None
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], float]:
    """Integrate ``scenario`` with the compiled RK4 step and evaluate the per-sample values.

    Parameters
    ----------
    scenario
        A scenario :func:`fast_supported` accepts.
    progress
        Progress callback.

    Returns
    -------
    times, states, cols, wall_s
        The grid, the states (row-major vectorisation of K, as the Pinocchio backend), the
        per-sample values for :func:`vimcert.simulate.log.build_log`, and the wall time of
        the integration loop alone.
    """
    key = _key(scenario)
    if key not in _CACHE:
        report_progress(progress, 0, 1, "compiling the closed loop")
        try:
            _CACHE[key] = _build(scenario)
        except RuntimeError as exc:
            raise SolverError(
                "casadi", str(exc).splitlines()[0], "building the closed loop"
            ) from exc
    compiled = _CACHE[key]
    loop = scenario.loop
    n = loop.n
    steps = round(scenario.t_end / scenario.dt)
    times = np.arange(steps + 1) * scenario.dt
    mid = times[:-1] + 0.5 * scenario.dt
    ext = loop.external
    U = np.zeros((steps, 2 * n + 6))
    U[:, :n] = loop.setpoints.sample(mid)
    if ext.wrench is not None:
        U[:, n : n + 6] = ext.wrench.sample(mid)
    if ext.joint_torque is not None:
        U[:, n + 6 :] = ext.joint_torque.sample(mid)
    prm = _params(scenario)
    # CasADi vectorises K column-major; the Pinocchio backend's state is row-major.
    x0 = _to_casadi(scenario.x0, loop)
    report_progress(progress, 0, 1, "simulating (compiled)")
    started = time.perf_counter()
    X = compiled.loop.chain(x0, U, prm)
    wall = time.perf_counter() - started
    Xc = np.vstack([x0[None, :], X])
    bad = ~np.all(np.isfinite(Xc), axis=1)
    if bad.any():
        Xc[int(np.argmax(bad)) :] = np.nan
    # Values per sample: the last sample reuses the last step's held inputs, as the log does.
    Us = np.vstack([U, U[-1:]])
    ok = np.all(np.isfinite(Xc), axis=1)
    N = times.size
    Y = compiled.loop.values(np.nan_to_num(Xc), Us, prm)
    sizes = [n, n, n, n, n * n, n * n, n * n]
    tau, d, d_used, qdd, Kdot, H, Hdot = np.split(Y, np.cumsum(sizes)[:-1], axis=1)
    states = _from_casadi(Xc, loop)
    theta, v = states[:, :n], states[:, n : 2 * n]
    if loop.policy.varying:
        K = np.nan_to_num(states[:, 2 * n : 2 * n + n * n]).reshape(N, n, n)
    else:
        K = np.broadcast_to(loop.K0, (N, n, n)).copy()
    cols = {
        "q": theta,
        "qdot": v,
        "q_d": Us[:, :n],
        "e": theta - Us[:, :n],
        "d": d,
        "d_used": d_used,
        "tau": tau,
        "qdd": qdd,
        "f_ext": Us[:, n : n + 6],
        "K": K,
        "Kdot": Kdot.reshape(N, n, n).transpose(0, 2, 1),
        "H": H.reshape(N, n, n).transpose(0, 2, 1),
        "Hdot": Hdot.reshape(N, n, n).transpose(0, 2, 1),
    }
    states[~ok] = np.nan
    report_progress(progress, 1, 1, "simulated")
    return times, states, cols, wall


def _to_casadi(x: np.ndarray, loop: Any) -> np.ndarray:
    """Row-major K (Pinocchio backend) to CasADi's column-major vectorisation."""
    y = np.array(x, dtype=float)
    if loop.policy.varying:
        n = loop.n
        y[..., 2 * n : 2 * n + n * n] = np.swapaxes(
            x[..., 2 * n : 2 * n + n * n].reshape(*x.shape[:-1], n, n), -1, -2
        ).reshape(*x.shape[:-1], n * n)
    return y


def _from_casadi(x: np.ndarray, loop: Any) -> np.ndarray:
    """The inverse of :func:`_to_casadi` (a transpose, so the same operation)."""
    return _to_casadi(x, loop)
