"""Scenarios: the paper's two (named) and user scenarios from YAML, validated strictly.

A scenario is a plain mapping (the YAML document); :func:`build_scenario` validates it
(unknown keys, bad numbers, unreachable targets, missing frames all raise
:class:`~vimcert.errors.ScenarioError`) and assembles the closed loop.

YAML schema (every key except ``robot``/``urdf``, ``t_end``, ``K0``, ``D`` and ``targets``
is optional)::

    name: my-run
    robot: planar2            # or  urdf: arm.urdf
    t_end: 2.0                # s
    dt: 1.0e-3                # s, > 0 (RK4 step, or output spacing when adaptive)
    integrator: rk4           # rk4 | adaptive
    rtol: 1.0e-8              # adaptive only
    atol: 1.0e-10
    alpha: 0.75
    K0: [180, 120]            # scalar (x I), diagonal list, or matrix (list of rows)
    D: 20
    q0: [0, 0]                # initial joint angles (default 0), qdot0 likewise
    targets:                  # piecewise-constant set-points
      - {t: 0, position: [0.0, 0.2], seed: [0.5, 1.5]}   # Cartesian, via IK from seed
      - {t: 1, q: [0.1, 0.2]}                            # or joint angles
    force:                    # a wrench (fx, fy, fz, mx, my, mz), world axes, at a frame
      frame: tool0
      square_wave: {wrench: [50, 0, 0, 0, 0, 0], half_period: 0.25}
      # or  pieces: [{t: 0, wrench: [...]}, ...]
    joint_torque: {pieces: [{t: 0, tau: [0, 1]}]}
    policy: {kind: paper26, epsilon: 0.1}   # constant | paper26 | symmetrised | safe
                                            # safe also takes k_min, k_max, mu
    torque_source: {kind: true}             # true | observer (with gain: 50)
    controller: {mass_scale: 1.0, law: eq6} # controller's model masses x this; law eq6 or
                                            # pd_gravity (tau = g - D qdot - K e)
    iss_eps: 0.1              # eps of the corrected certificate's Q
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vimcert.errors import ScenarioError, VimcertError
from vimcert.inputs import MAX_LOG_BYTES, gain_matrix, load_document
from vimcert.inputs.numeric import ALPHA, REAL, check_number
from vimcert.robot import JointSelection, load_robot
from vimcert.simulate.closed_loop import ClosedLoop
from vimcert.simulate.ik import solve_position_ik
from vimcert.simulate.inputs import ExternalInput, PiecewiseConstant, square_wave
from vimcert.simulate.integrate import INTEGRATORS
from vimcert.simulate.named_scenarios import NAMED_SCENARIOS
from vimcert.simulate.policies import (
    POLICY_NAMES,
    ConstantStiffness,
    PaperUpdateRule,
    SafeEnvelope,
    StiffnessPolicy,
    Symmetrised,
)
from vimcert.simulate.rigid_body import RigidBody, RobotLike, scaled_model

__all__ = [
    "NAMED_SCENARIOS",
    "Scenario",
    "build_scenario",
    "load_scenario",
    "log_bytes_estimate",
    "scenario_spec",
]

_TOP = {
    "name",
    "description",
    "notes",
    "robot",
    "urdf",
    "t_end",
    "dt",
    "integrator",
    "rtol",
    "atol",
    "alpha",
    "K0",
    "D",
    "q0",
    "qdot0",
    "targets",
    "force",
    "joint_torque",
    "policy",
    "torque_source",
    "controller",
    "iss_eps",
}


def _keys(where: str, value: Any, allowed: set[str], required: Sequence[str] = ()) -> None:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{where} must be a mapping, got {type(value).__name__}")
    unknown = sorted(set(map(str, value)) - allowed)
    if unknown:
        raise ScenarioError(
            f"unknown key {unknown[0]!r} in {where}; allowed: {', '.join(sorted(allowed))}"
        )
    for key in required:
        if key not in value:
            raise ScenarioError(f"{where} is missing the key {key!r}")


def _number(where: str, value: Any, *, positive: bool = False, open01: bool = False) -> float:
    # type, finiteness and magnitude through the input layer; the scenario's own rules after
    x = check_number(value, where, REAL, error=ScenarioError)
    if positive and x <= 0:
        raise ScenarioError(f"{where} must be > 0, got {value!r}")
    if positive and x < 1e-15:  # numerically zero: dividing by it overflows downstream
        raise ScenarioError(f"{where} must be at least 1e-15, got {value!r}")
    if open01 and not 0 < x < 1:
        raise ScenarioError(f"{where} must lie in (0, 1), got {value!r}")
    if open01:
        check_number(x, where, ALPHA, error=ScenarioError)
    return x


def _vector(where: str, value: Any, n: int) -> np.ndarray:
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != n:
        raise ScenarioError(f"{where} must be a list of {n} numbers, got {value!r}")
    return np.array([_number(f"{where}[{i}]", v) for i, v in enumerate(value)])


def _matrix(where: str, value: Any, n: int) -> np.ndarray:
    """Scalar -> s I, list of n -> diag, list of n rows -> matrix; symmetric PD, physical range."""
    return gain_matrix(value, where, n, scalar_ok=True, error=ScenarioError)


def log_bytes_estimate(n: int, t_end: float, dt: float) -> float:
    """Peak bytes a run of ``t_end / dt`` samples of an ``n``-joint arm needs (an over-estimate).

    Per sample the log keeps about ``10 n`` vectors' entries, four ``n x n`` matrices, and its
    margins build ``2n x 2n`` blocks; 32 + 16 n + 20 n^2 doubles covers them (measured: a 6-DoF
    run peaks at about 750 doubles per sample).

    Examples
    --------
    >>> f"{log_bytes_estimate(6, 20.0, 1e-4) / 1e9:.2f} GB"
    '1.36 GB'
    """
    samples = t_end / dt + 1.0
    return samples * 8.0 * (32 + 16 * n + 20 * n * n)


def _check_log_size(n: int, t_end: float, dt: float) -> None:
    need = log_bytes_estimate(n, t_end, dt)
    if need > MAX_LOG_BYTES:
        raise ScenarioError(
            f"t_end={t_end:g} s at dt={dt:g} s is {t_end / dt:.3g} steps, whose log would need "
            f"about {need / 1e9:.3g} GB (limit {MAX_LOG_BYTES / 1e9:.2g} GB); shorten t_end or "
            "raise dt"
        )


def scenario_spec(name_or_path: str | Path) -> dict[str, Any]:
    """The raw scenario mapping: a named scenario, or a YAML file.

    Parameters
    ----------
    name_or_path
        A key of :data:`NAMED_SCENARIOS` or the path of a YAML file.
    """
    key = str(name_or_path)
    if key in NAMED_SCENARIOS:
        return copy.deepcopy(NAMED_SCENARIOS[key])
    path = Path(key)
    if not path.exists():
        raise ScenarioError(
            f"no scenario named {key!r} and no such file; named scenarios: "
            f"{', '.join(NAMED_SCENARIOS)}"
        )
    data = load_document(path, "scenario", error=ScenarioError)  # size, type, UTF-8, budget
    if not isinstance(data, Mapping):
        raise ScenarioError(f"scenario {path}: the document must be a mapping")
    data = dict(data)
    data.setdefault("name", path.stem)
    return data


@dataclass(frozen=True)
class Scenario:
    """A validated, assembled scenario.

    Attributes
    ----------
    name
        The scenario's name.
    spec
        The mapping it was built from (after overrides).
    robot
        The robot.
    loop
        The closed loop.
    x0
        Initial state.
    t_end, dt
        Horizon and step.
    integrator
        ``rk4`` or ``adaptive``.
    rtol, atol
        Adaptive tolerances.
    alpha
        Park–Choi's alpha.
    iss_eps
        eps of the corrected certificate.
    targets_q
        The set-points in joint space, one per piece.
    """

    name: str
    spec: dict[str, Any]
    robot: RobotLike
    loop: ClosedLoop
    x0: np.ndarray
    t_end: float
    dt: float
    integrator: str
    rtol: float
    atol: float
    alpha: float
    iss_eps: float
    targets_q: np.ndarray


def _policy(spec: Any, alpha: float, K0: np.ndarray, iss_eps: float) -> StiffnessPolicy:
    spec = {"kind": "constant"} if spec is None else spec
    _keys("policy", spec, {"kind", "epsilon", "k_min", "k_max", "mu"}, ["kind"])
    kind = spec["kind"]
    if kind not in POLICY_NAMES:
        raise ScenarioError(f"unknown policy {kind!r}; choose one of {', '.join(POLICY_NAMES)}")
    if kind == "constant":
        return ConstantStiffness()
    rule = PaperUpdateRule(
        alpha, _number("policy.epsilon", spec.get("epsilon", 0.1), positive=True)
    )
    if kind == "paper26":
        return rule
    if kind == "symmetrised":
        return Symmetrised(rule)
    eig = np.linalg.eigvalsh(K0)
    k_min = _number("policy.k_min", spec.get("k_min", 0.5 * eig[0]), positive=True)
    k_max = _number("policy.k_max", spec.get("k_max", 2.0 * eig[-1]), positive=True)
    if not (k_min <= eig[0] and eig[-1] <= k_max):
        raise ScenarioError(f"K0 must lie in the safe envelope [{k_min}, {k_max}]")
    mu = _number("policy.mu", spec.get("mu", 0.5 * iss_eps), positive=True)
    return SafeEnvelope(rule, k_min, k_max, mu)


def _external(spec: Mapping[str, Any], n: int, t_end: float, body: RigidBody) -> ExternalInput:
    wrench = None
    frame = ""
    if spec.get("force") is not None:
        f = spec["force"]
        _keys("force", f, {"frame", "pieces", "square_wave"}, ["frame"])
        frame = str(f["frame"])
        body.frame_id(frame)  # raises ScenarioError naming the missing frame
        if ("pieces" in f) == ("square_wave" in f):
            raise ScenarioError("force needs exactly one of 'pieces' or 'square_wave'")
        if "square_wave" in f:
            sw = f["square_wave"]
            _keys("force.square_wave", sw, {"wrench", "half_period"}, ["wrench", "half_period"])
            if (
                t_end / _number("force.square_wave.half_period", sw["half_period"], positive=True)
                > 1e6
            ):
                raise ScenarioError("force.square_wave.half_period: over 1e6 switches before t_end")
            wrench = square_wave(
                _vector("force.square_wave.wrench", sw["wrench"], 6),
                _number("force.square_wave.half_period", sw["half_period"], positive=True),
                t_end,
            )
        else:
            pieces = []
            for i, p in enumerate(f["pieces"] or []):
                _keys(f"force.pieces[{i}]", p, {"t", "wrench"}, ["t", "wrench"])
                pieces.append(
                    (
                        _number(f"force.pieces[{i}].t", p["t"]),
                        _vector(f"force.pieces[{i}].wrench", p["wrench"], 6),
                    )
                )
            wrench = PiecewiseConstant.from_pieces(pieces)
    torque = None
    if spec.get("joint_torque") is not None:
        jt = spec["joint_torque"]
        _keys("joint_torque", jt, {"pieces"}, ["pieces"])
        pieces = []
        for i, p in enumerate(jt["pieces"] or []):
            _keys(f"joint_torque.pieces[{i}]", p, {"t", "tau"}, ["t", "tau"])
            pieces.append(
                (
                    _number(f"joint_torque.pieces[{i}].t", p["t"]),
                    _vector(f"joint_torque.pieces[{i}].tau", p["tau"], n),
                )
            )
        torque = PiecewiseConstant.from_pieces(pieces)
    return ExternalInput(wrench=wrench, frame=frame, joint_torque=torque)


def _targets(spec: Any, n: int, body: RigidBody, ee: int, q0: np.ndarray) -> PiecewiseConstant:
    if not isinstance(spec, Sequence) or isinstance(spec, str) or not spec:
        raise ScenarioError("targets must be a non-empty list of {t, q} or {t, position} pieces")
    pieces = []
    for i, p in enumerate(spec):
        where = f"targets[{i}]"
        _keys(where, p, {"t", "q", "position", "seed"}, ["t"])
        t = _number(f"{where}.t", p["t"])
        if ("q" in p) == ("position" in p):
            raise ScenarioError(f"{where} needs exactly one of 'q' or 'position'")
        if "q" in p:
            q = _vector(f"{where}.q", p["q"], n)
        else:
            pos = p["position"]
            if not isinstance(pos, Sequence) or isinstance(pos, str) or len(pos) not in (2, 3):
                raise ScenarioError(f"{where}.position must be a list of 2 or 3 numbers")
            target = np.array([_number(f"{where}.position[{k}]", v) for k, v in enumerate(pos)])
            seed = _vector(f"{where}.seed", p["seed"], n) if "seed" in p else q0
            q = solve_position_ik(body, ee, target, seed)
        pieces.append((t, q))
    return PiecewiseConstant.from_pieces(pieces)


def _apply_overrides(
    data: dict[str, Any], dt: float | None, policy: str | None, t_end: float | None
) -> None:
    """Write the command line's ``--dt``, ``--policy`` and ``--t-end`` into the scenario."""
    if dt is not None:
        data["dt"] = dt
    if t_end is not None:
        data["t_end"] = t_end
    if policy is not None:
        data["policy"] = {**(data.get("policy") or {}), "kind": policy}
        if policy == "constant":
            data["policy"] = {"kind": "constant"}


def _scenario_robot(spec: Mapping[str, Any], select: JointSelection | None) -> Any:
    """The scenario's ``robot`` (a built-in name, default ``planar2``) or ``urdf``."""
    if ("robot" in spec) and ("urdf" in spec):
        raise ScenarioError("give either 'robot' or 'urdf', not both")
    for key in ("robot", "urdf"):
        if key in spec and not isinstance(spec[key], str):
            raise ScenarioError(f"{key}: {spec[key]!r} is not a robot name or a URDF path")
    try:
        return (
            load_robot(urdf=spec["urdf"], select=select)
            if "urdf" in spec
            else load_robot(spec.get("robot", "planar2"), select=select)
        )
    except ScenarioError:
        raise
    except VimcertError as exc:
        raise ScenarioError(f"scenario robot: {exc.message}") from exc


def _controller_law(spec: Mapping[str, Any]) -> tuple[str, float]:
    """The ``controller`` block: its law and the scale of its model's masses."""
    ctrl = spec.get("controller") or {}
    _keys("controller", ctrl, {"mass_scale", "law"})
    law = str(ctrl.get("law", "eq6"))
    if law not in ("eq6", "pd_gravity"):
        raise ScenarioError(f"controller.law must be 'eq6' or 'pd_gravity', got {law!r}")
    scale = _number("controller.mass_scale", ctrl.get("mass_scale", 1.0), positive=True)
    return law, scale


def _torque_source(spec: Mapping[str, Any]) -> tuple[str, float]:
    """The ``torque_source`` block: ``true`` or ``observer``, and the observer's gain."""
    src = spec.get("torque_source") or {"kind": "true"}
    _keys("torque_source", src, {"kind", "gain"}, ["kind"])
    kind = str(src["kind"]).lower()
    if kind not in ("true", "observer"):
        raise ScenarioError(f"torque_source.kind must be 'true' or 'observer', got {src['kind']!r}")
    gain = _number("torque_source.gain", src.get("gain", 50.0), positive=True)
    return kind, gain


def build_scenario(
    spec: Mapping[str, Any],
    *,
    dt: float | None = None,
    policy: str | None = None,
    t_end: float | None = None,
    select: JointSelection | None = None,
) -> Scenario:
    """Validate a scenario mapping and assemble its closed loop.

    Parameters
    ----------
    spec
        The scenario (see the module docstring for the schema).
    dt, policy, t_end
        Overrides of the scenario's step, policy kind and horizon.
    select
        Joints to lock or keep in the scenario's robot (``--lock``, ``--joints``).

    Examples
    --------
    >>> sc = build_scenario(scenario_spec("park-choi-fig3"), t_end=0.01)
    >>> sc.robot.name, sc.loop.policy.name, sc.dt
    ('planar2-tips', 'paper26', 0.001)
    """
    spec = data = copy.deepcopy(dict(spec))
    _keys("scenario", data, _TOP, ["t_end", "K0", "D", "targets"])
    notes = data.get("notes", [])
    if not isinstance(notes, list) or not all(isinstance(x, str) for x in notes):
        raise ScenarioError("notes must be a list of strings")
    _apply_overrides(data, dt, policy, t_end)
    robot = _scenario_robot(spec, select)
    n = robot.n
    T = _number("t_end", spec["t_end"], positive=True)
    step = _number("dt", spec.get("dt", 1e-3), positive=True)
    if step > T:
        raise ScenarioError(f"dt={step} is longer than t_end={T}")
    _check_log_size(n, T, step)  # before anything proportional to t_end / dt is allocated
    integrator = str(spec.get("integrator", "rk4"))
    if integrator not in INTEGRATORS:
        raise ScenarioError(
            f"unknown integrator {integrator!r}; choose one of {', '.join(INTEGRATORS)}"
        )
    alpha = _number("alpha", spec.get("alpha", 0.75), open01=True)
    K0 = _matrix("K0", spec["K0"], n)
    D = _matrix("D", spec["D"], n)
    q0 = _vector("q0", spec.get("q0", [0.0] * n), n)
    v0 = _vector("qdot0", spec.get("qdot0", [0.0] * n), n)
    law, scale = _controller_law(spec)
    plant = RigidBody(robot.model.copy(), robot.to_pinocchio_q)
    controller = RigidBody(scaled_model(robot.model, scale), robot.to_pinocchio_q)
    ee = plant.frame_id(robot.ee_frame)
    setpoints = _targets(spec["targets"], n, plant, ee, q0)
    external = _external(spec, n, T, plant)
    # eps of the corrected Q: half the bound lambda_min(D) / lambda_max(H) at q0 (docs/certificate.md).
    default_eps = 0.5 * np.linalg.eigvalsh(D)[0] / np.linalg.eigvalsh(plant.mass(q0))[-1]
    iss_eps = _number("iss_eps", spec.get("iss_eps", default_eps), positive=True)
    pol = _policy(spec.get("policy"), alpha, K0, iss_eps)
    kind, gain = _torque_source(spec)
    loop = ClosedLoop(plant, controller, D, K0, pol, setpoints, external, kind, gain, law)
    return Scenario(
        name=str(spec.get("name", "scenario")),
        spec=data,
        robot=robot,
        loop=loop,
        x0=loop.initial_state(q0, v0),
        t_end=T,
        dt=step,
        integrator=integrator,
        rtol=_number("rtol", spec.get("rtol", 1e-8), positive=True),
        atol=_number("atol", spec.get("atol", 1e-10), positive=True),
        alpha=alpha,
        iss_eps=iss_eps,
        targets_q=setpoints.values,
    )


def load_scenario(name_or_path: str | Path, **overrides: Any) -> Scenario:
    """:func:`scenario_spec` then :func:`build_scenario` (overrides: dt, policy, t_end)."""
    return build_scenario(scenario_spec(name_or_path), **overrides)
