"""Choosing the certified chain: locked joints, selected joints, mimic joints, and H > 0.

A gripper's finger joints, a humanoid's legs or a mobile base's wheels are not part of the
arm whose impedance controller is being certified. ``--lock NAME=VALUE`` fixes a joint at a
value (rad or m) and ``--joints NAME,...`` keeps only the listed joints movable; the rest
are locked at their ``--lock`` value or, when none is given, at 0 (refused when 0 lies
outside the joint's limits). Locking is Pinocchio's ``buildReducedModel``: the locked
joint becomes a fixed joint at that value and its bodies merge into their parent.

Mimic joints (a finger that follows another) are not independent coordinates, and vimcert's
dynamics have no coupling for them, so every mimic joint must end up locked: locking its
leader locks it too, at ``multiplier * value + offset``; locking it alone, with its leader
free, would cut the coupling and is refused.

Examples
--------
>>> from vimcert.robot.selection import JointSelection
>>> sel = JointSelection.parse(["finger=0.02"], "j1,j2")
>>> sel.lock, sel.joints
((('finger', 0.02),), ('j1', 'j2'))
>>> plan = sel.resolve(["j1", "j2", "j3", "finger"], {})
>>> sorted(plan.values.items()), sorted(plan.defaulted)
([('finger', 0.02), ('j3', 0.0)], ['j3'])
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from vimcert.errors import InputError, JointNotFound, JointNotSupported, NonPhysicalModel
from vimcert.inputs.numeric import JOINT_POSITION, parse_number
from vimcert.robot.model import RobotModel, classify_joints

__all__ = [
    "JointSelection",
    "LockPlan",
    "Mimic",
    "apply_locks",
    "check_mass_matrix",
    "select_robot",
]

#: Relative size of the smallest eigenvalue of H below which H counts as singular.
SINGULAR_RTOL = 1e-10


@dataclass(frozen=True)
class Mimic:
    """A mimic joint's coupling ``q_follower = multiplier * q_leader + offset``."""

    leader: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class LockPlan:
    """Joints to lock and their values.

    Attributes
    ----------
    values
        Joint name to value (rad or m).
    defaulted
        Joints locked at 0 only because ``--joints`` left them out.
    """

    values: dict[str, float] = field(default_factory=dict)
    defaulted: frozenset[str] = frozenset()


@dataclass(frozen=True)
class JointSelection:
    """What ``--lock`` and ``--joints`` asked for.

    Attributes
    ----------
    lock
        ``(name, value)`` pairs, in the order given.
    joints
        The joints to keep movable, or None for every joint not locked.
    """

    lock: tuple[tuple[str, float], ...] = ()
    joints: tuple[str, ...] | None = None

    @property
    def empty(self) -> bool:
        """Whether nothing was selected or locked."""
        return not self.lock and self.joints is None

    @classmethod
    def parse(cls, lock: Sequence[str] = (), joints: str | None = None) -> JointSelection:
        """Parse ``NAME=VALUE`` items and a ``NAME,NAME`` list (the CLI's strings).

        Raises
        ------
        InputError
            A malformed item, a value that is not a finite number, a name given twice.
        """
        pairs: list[tuple[str, float]] = []
        for item in lock:
            name, sep, text = item.partition("=")
            name = name.strip()
            if not sep or not name:
                raise InputError(f"--lock: {item!r} is not NAME=VALUE")
            # a position like any other: beyond 1000 rad or m nothing is physical
            value = parse_number(text, f"--lock {name}", JOINT_POSITION)
            if any(name == other for other, _ in pairs):
                raise InputError(f"--lock: joint {name!r} given twice")
            pairs.append((name, value))
        chosen: tuple[str, ...] | None = None
        if joints is not None:
            names = [part.strip() for part in joints.split(",")]
            if not any(names):
                raise InputError("--joints: empty list")
            if not all(names):
                raise InputError(f"--joints: an empty name in {joints!r}")
            if len(set(names)) != len(names):
                raise InputError(f"--joints: a joint is listed twice in {joints!r}")
            chosen = tuple(names)
        return cls(lock=tuple(pairs), joints=chosen)

    def resolve(self, joints: Sequence[str], mimic: Mapping[str, Mimic]) -> LockPlan:
        """Which of ``joints`` (the model's movable joints) to lock, at which values.

        Parameters
        ----------
        joints
            The model's movable joint names.
        mimic
            The mimic joints among them, by follower name.

        Raises
        ------
        JointNotFound
            A name that is not one of ``joints``.
        InputError
            A joint both selected and locked.
        JointNotSupported
            A mimic joint left movable, or locked while its leader is free.
        """
        known = list(joints)
        for name, _ in self.lock:
            if name not in known:
                raise JointNotFound(name, known)
        for name in self.joints or ():
            if name not in known:
                raise JointNotFound(name, known)
        values = dict(self.lock)
        defaulted: set[str] = set()
        if self.joints is not None:
            both = [n for n in self.joints if n in values]
            if both:
                raise InputError(f"joint {both[0]!r} is both in --joints and locked by --lock")
            for name in known:
                if name not in self.joints and name not in values and name not in mimic:
                    values[name] = 0.0
                    defaulted.add(name)
        explicit = dict(self.lock)
        # Followers take their leader's value; repeat for mimics of mimics.
        for _ in range(len(mimic) + 1):
            for follower, rule in mimic.items():
                if rule.leader in values:
                    implied = rule.multiplier * values[rule.leader] + rule.offset
                    given = explicit.get(follower)
                    if given is not None and abs(given - implied) > 1e-9 * max(1.0, abs(implied)):
                        raise InputError(
                            f"--lock {follower}={given:g} contradicts its mimic rule: it "
                            f"follows {rule.leader!r}, so it is {implied:g}"
                        )
                    values[follower] = implied
        for follower, rule in mimic.items():
            if follower not in known:
                continue
            kind = f"mimic of {rule.leader!r} (vimcert has no mimic coupling)"
            hint = [
                "revolute, continuous, prismatic, fixed, or lock the leader with "
                f"--lock {rule.leader}=VALUE and {follower} follows"
            ]
            if rule.leader not in known:
                kind = f"mimic of {rule.leader!r}, which is not a movable joint of the model"
                hint = [
                    f"revolute, continuous, prismatic, fixed, or lock it: --lock {follower}=VALUE"
                ]
            if follower not in values or follower in (self.joints or ()):
                raise JointNotSupported(follower, kind, hint)
            if rule.leader in known and rule.leader not in values:
                raise JointNotSupported(follower, kind + ", locked while its leader is free", hint)
        return LockPlan(values=values, defaulted=frozenset(defaulted))


def apply_locks(model: pin.Model, plan: LockPlan, source: str) -> pin.Model:
    """Pinocchio's reduced model with ``plan``'s joints fixed at their values.

    Raises
    ------
    InputError
        A value outside the joint's limits (for a defaulted joint, with the ``--lock`` hint).
    """
    if not plan.values:
        return model
    q_ref = pin.neutral(model)
    ids = []
    for name, value in plan.values.items():
        jid = model.getJointId(name)
        joint = model.joints[jid]
        lo = float(model.lowerPositionLimit[joint.idx_q])
        hi = float(model.upperPositionLimit[joint.idx_q])
        if joint.nq == 2:  # continuous: (cos, sin)
            q_ref[joint.idx_q] = math.cos(value)
            q_ref[joint.idx_q + 1] = math.sin(value)
        else:
            if not lo - 1e-12 <= value <= hi + 1e-12:
                if name in plan.defaulted:
                    raise InputError(
                        f"{source}: joint {name!r} is not in --joints, and 0 lies outside its "
                        f"limits [{lo:g}, {hi:g}]; give --lock {name}=VALUE"
                    )
                raise InputError(
                    f"{source}: --lock {name}={value:g} lies outside its limits [{lo:g}, {hi:g}]"
                )
            q_ref[joint.idx_q] = value
        ids.append(jid)
    try:
        return pin.buildReducedModel(model, sorted(ids), q_ref)
    except (RuntimeError, ValueError) as exc:  # pragma: no cover - defensive
        raise InputError(f"{source}: cannot lock joints ({exc})") from exc


def check_mass_matrix(
    model: pin.Model, q_min: np.ndarray, q_max: np.ndarray, source: str, samples: int = 12
) -> None:
    """Refuse a model whose mass matrix is singular at sampled configurations.

    A joint that moves only massless frames, or moves a point mass along its own axis,
    leaves H singular; no controller gain can fix that, and the certificates would divide
    by its smallest eigenvalue. Configurations: the box centre, ``samples`` seeded uniform
    draws (``[-pi, pi]`` where a limit is infinite), and ``2 * samples`` seeded draws whose
    coordinates are each, with probability 1/2, one of the special angles ``0, +-pi/2,
    +-pi`` or a box end inside the box: point-mass arms are singular exactly on such sets
    (a two-link arm whose only mass is at the tip is singular at ``q2 = 0``, a set no
    uniform draw hits). The check is reproducible; it is still sampling, and the certified
    bounds never rely on it (``vimcert bounds`` reports the certified lower end of
    ``lambda_min(H)``, and a singular H keeps it at or below 0).

    Raises
    ------
    NonPhysicalModel
        Naming the joint that dominates the null direction.
    """
    lo = np.where(np.isfinite(q_min), q_min, -np.pi)
    hi = np.where(np.isfinite(q_max), q_max, np.pi)
    rng = np.random.default_rng(0)
    uniform = rng.uniform(lo, hi, (3 * samples, lo.size))
    special = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi, -np.pi])
    mixed = uniform[samples:].copy()
    for i in range(lo.size):
        choices = np.concatenate([special[(special >= lo[i]) & (special <= hi[i])], [lo[i], hi[i]]])
        pick = np.asarray(rng.uniform(size=mixed.shape[0]) < 0.5)
        mixed[pick, i] = rng.choice(choices, size=int(pick.sum()))
    thetas = np.vstack([(lo + hi) / 2.0, uniform[:samples], mixed])
    kinds, _ = classify_joints(model, source)
    data = model.createData()
    for theta in thetas:
        q = pin.neutral(model)
        for jid, kind, value in zip(range(1, model.njoints), kinds, theta, strict=True):
            iq = model.joints[jid].idx_q
            if kind == "continuous":
                q[iq], q[iq + 1] = math.cos(value), math.sin(value)
            else:
                q[iq] = value
        H = pin.crba(model, data, q)
        H = np.triu(H) + np.triu(H, 1).T
        eig, vec = np.linalg.eigh(H)
        top = max(float(eig[-1]), 0.0)
        if not np.all(np.isfinite(eig)) or eig[0] <= SINGULAR_RTOL * top:
            jid = int(np.argmax(np.abs(vec[:, 0]))) + 1
            where = "[" + ", ".join(f"{v:.3g}" for v in theta) + "]"
            raise NonPhysicalModel(
                source,
                f"joint {model.names[jid]!r}",
                f"the mass matrix H is singular at q = {where} (smallest eigenvalue "
                f"{eig[0]:.3g}, largest {top:.3g}): a motion led by this joint moves no mass there",
            )


def select_robot(robot: RobotModel, selection: JointSelection) -> RobotModel:
    """``robot`` with ``selection`` applied (a built-in robot; URDFs lock while loading).

    Examples
    --------
    >>> from vimcert.robot import load_robot
    >>> from vimcert.robot.selection import JointSelection, select_robot
    >>> arm = select_robot(load_robot("ur5"), JointSelection.parse(["joint6=0.5"]))
    >>> arm.n, arm.locked
    (5, (('joint6', 0.5),))
    """
    if selection.empty:
        return robot
    plan = selection.resolve(robot.joint_names, {})
    model = apply_locks(robot.model, plan, robot.source)
    model.name = robot.model.name
    frame = robot.ee_frame if model.existFrame(robot.ee_frame) else None
    return RobotModel.from_pinocchio(
        model,
        name=robot.name,
        source=robot.source,
        ee_frame=frame,
        description=robot.description,
        locked=sorted(plan.values.items()),
    )
