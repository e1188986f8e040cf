"""The :class:`RobotModel`: a Pinocchio model plus what vimcert needs to know about its joints.

vimcert analyses fixed-base manipulators whose joints each have one degree of freedom:
revolute, continuous (unbounded revolute) and prismatic, with any axis. Fixed joints never
reach this layer: Pinocchio's URDF parser merges them into bodies and frames.

Coordinates. vimcert works with one coordinate per joint, ``theta`` (length ``n``): the
angle of a revolute or continuous joint, the displacement of a prismatic one. Pinocchio
stores a continuous joint as the pair ``(cos theta, sin theta)``, so its configuration
vector has ``model.nq >= n`` entries; :meth:`RobotModel.to_pinocchio_q` and
:meth:`RobotModel.from_pinocchio_q` convert. Velocities agree (``model.nv == n``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from vimcert.errors import FloatingBaseError, JointNotSupported

__all__ = ["SUPPORTED_JOINTS", "JointKind", "RobotModel", "check_model_layout", "classify_joints"]

JointKind = Literal["revolute", "continuous", "prismatic"]

#: Pinocchio joint model short names vimcert supports, by kind.
SUPPORTED_JOINTS: dict[str, JointKind] = {
    "JointModelRX": "revolute",
    "JointModelRY": "revolute",
    "JointModelRZ": "revolute",
    "JointModelRevoluteUnaligned": "revolute",
    "JointModelRUBX": "continuous",
    "JointModelRUBY": "continuous",
    "JointModelRUBZ": "continuous",
    "JointModelRevoluteUnboundedUnaligned": "continuous",
    "JointModelPX": "prismatic",
    "JointModelPY": "prismatic",
    "JointModelPZ": "prismatic",
    "JointModelPrismaticUnaligned": "prismatic",
}

_FLOATING = {"JointModelFreeFlyer"}


def _supported_names() -> list[str]:
    return ["revolute", "continuous", "prismatic", "fixed"]


def classify_joints(model: pin.Model, source: str) -> tuple[tuple[JointKind, ...], np.ndarray]:
    """Kind and unit axis (in the joint's own frame) of every joint of ``model``.

    Parameters
    ----------
    model
        A Pinocchio model.
    source
        Where the model came from, for error messages.

    Returns
    -------
    kinds, axes
        One kind per joint (Pinocchio order, universe excluded) and an ``(n, 3)`` array of
        axes.

    Raises
    ------
    FloatingBaseError
        The model has a free-flyer joint.
    JointNotSupported
        A joint is neither revolute, continuous nor prismatic.
    """
    kinds: list[JointKind] = []
    axes: list[np.ndarray] = []
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        short = joint.shortname()
        if short in _FLOATING:
            raise FloatingBaseError(source)
        kind = SUPPORTED_JOINTS.get(short)
        if kind is None:
            pretty = short.removeprefix("JointModel")
            raise JointNotSupported(model.names[jid], pretty, _supported_names())
        # The motion subspace S = (linear; angular) is constant for these joints, so one
        # evaluation at the neutral configuration gives the axis whatever the joint class.
        data = joint.createData()
        joint.calc(data, pin.neutral(model))
        s = np.asarray(data.S, dtype=float).reshape(6)
        axis = s[3:] if kind != "prismatic" else s[:3]
        axes.append(axis / np.linalg.norm(axis))
        kinds.append(kind)
    return tuple(kinds), np.array(axes, dtype=float).reshape(len(kinds), 3)


def check_model_layout(model: pin.Model, source: str) -> None:
    """Refuse a Pinocchio model that Pinocchio's own algorithms get wrong, or vimcert's differ on.

    Depth-first order: ``pin.crba`` and ``pin.computeCoriolisMatrix`` fill the block of each
    joint's subtree as the index range that starts at the joint, so they assume every
    joint's descendants directly follow it. A model built in code can break that (a child
    of joint 1 added after joint 2's branch), and then Pinocchio's H has a zero where it
    should not (``H[0, 3] = 0``); vimcert's own CRBA (:mod:`vimcert.dynamics.crba`) is
    right, but the simulated plant and the mass-matrix check use Pinocchio's. The test: the
    parent of each joint ``j > 1`` is joint ``j - 1`` or one of its ancestors. URDF models
    and reduced models are depth-first already.

    Armature: Pinocchio adds ``model.armature`` to the diagonal of H; vimcert's dynamics
    are built from the bodies' inertias alone, so a nonzero armature would make the
    certified H and the simulated one differ.

    Raises
    ------
    URDFError
        Naming the first joint out of order, or the joint with an armature.

    Examples
    --------
    >>> import pinocchio as pin
    >>> m = pin.Model()
    >>> j1 = m.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    >>> j2 = m.addJoint(j1, pin.JointModelRZ(), pin.SE3.Identity(), "j2")
    >>> j3 = m.addJoint(j1, pin.JointModelRZ(), pin.SE3.Identity(), "j3")
    >>> check_model_layout(m, "tree")  # j3 branches off an ancestor of j2: depth first
    >>> j4 = m.addJoint(j2, pin.JointModelRZ(), pin.SE3.Identity(), "j4")
    >>> try:
    ...     check_model_layout(m, "tree")
    ... except Exception as exc:
    ...     print(exc)
    URDF tree: joints are not in depth-first order: 'j4' (child of 'j2') comes after 'j3', which is not in the branch of 'j2'; add each joint's whole subtree before its next sibling (Pinocchio's CRBA assumes it)
    """
    from vimcert.errors import URDFError

    parents = [int(p) for p in model.parents]
    for j in range(2, model.njoints):
        ancestor = j - 1
        while ancestor != 0 and ancestor != parents[j]:
            ancestor = parents[ancestor]
        if ancestor != parents[j]:
            raise URDFError(
                source,
                f"joints are not in depth-first order: {model.names[j]!r} (child of "
                f"{model.names[parents[j]]!r}) comes after {model.names[j - 1]!r}, which is "
                f"not in the branch of {model.names[parents[j]]!r}; add each joint's whole "
                "subtree before its next sibling (Pinocchio's CRBA assumes it)",
            )
    armature = np.asarray(model.armature, dtype=float).reshape(-1)
    if armature.size and np.any(armature != 0.0):
        k = int(np.flatnonzero(armature)[0])
        jid = max(j for j in range(1, model.njoints) if model.joints[j].idx_v <= k)
        raise URDFError(
            source,
            f"joint {model.names[jid]!r} has armature {armature[k]:g}; vimcert's dynamics "
            "have no rotor inertia term (fold it into the link inertia instead)",
        )


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A fixed-base robot: a Pinocchio model and its joint metadata.

    Build one with :func:`vimcert.robot.load_robot` rather than directly.

    Attributes
    ----------
    name
        Short name (``"planar2-tips"``, ``"ur5"``, or the URDF's robot name).
    model
        The Pinocchio model; Pinocchio is the numeric reference for the dynamics.
    joint_names
        One name per coordinate, in Pinocchio's joint order.
    joint_kinds
        ``"revolute"``, ``"continuous"`` or ``"prismatic"`` per coordinate.
    joint_axes
        ``(n, 3)`` unit joint axes, each in its joint's frame.
    q_min, q_max
        Default joint box from the model's limits (``+-pi`` for continuous joints); an
        entry is ``-inf``/``inf`` when the source gives no finite limit.
    v_max
        Velocity limits from the model (``inf`` where none is given).
    ee_frame
        Name of the end-effector frame in ``model.frames``.
    source
        Where the model came from (``"builtin:ur5"``, a URDF path...).
    description
        One sentence about the model.
    locked
        ``(joint, value)`` for each joint locked out of the chain (``--lock``, ``--joints``).
    """

    name: str
    model: pin.Model
    joint_names: tuple[str, ...]
    joint_kinds: tuple[JointKind, ...]
    joint_axes: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    v_max: np.ndarray
    ee_frame: str
    source: str
    description: str = ""
    _idx_q: tuple[int, ...] = field(default=(), repr=False)
    locked: tuple[tuple[str, float], ...] = ()

    @classmethod
    def from_pinocchio(
        cls,
        model: pin.Model,
        *,
        name: str,
        source: str,
        ee_frame: str | None = None,
        description: str = "",
        locked: Sequence[tuple[str, float]] = (),
    ) -> RobotModel:
        """Wrap a Pinocchio model, checking its joints and reading its limits.

        Parameters
        ----------
        model
            A fixed-base Pinocchio model with revolute, continuous or prismatic joints.
        name
            The robot's short name.
        source
            Where the model came from, for messages.
        ee_frame
            End-effector frame; by default the last frame attached to the deepest joint
            (a joint frame is added to ``model`` when that joint has none).
        description
            One sentence about the model.
        locked
            The joints locked out of ``model`` and their values, for the record.

        Raises
        ------
        FloatingBaseError, JointNotSupported
            See :func:`classify_joints`.
        URDFError
            No movable joint, joints not in depth-first order, or an armature (see
            :func:`check_model_layout`).
        """
        from vimcert.errors import URDFError

        kinds, axes = classify_joints(model, source)
        if not kinds:
            raise URDFError(source, "the model has no movable joint")
        check_model_layout(model, source)
        lo = np.array(model.lowerPositionLimit, dtype=float)
        hi = np.array(model.upperPositionLimit, dtype=float)
        vel = np.array(model.velocityLimit, dtype=float)
        q_min, q_max, v_max, idx_q = [], [], [], []
        for jid, kind in zip(range(1, model.njoints), kinds, strict=True):
            joint = model.joints[jid]
            idx_q.append(joint.idx_q)
            if kind == "continuous":
                q_min.append(-np.pi)
                q_max.append(np.pi)
            else:
                q_min.append(lo[joint.idx_q])
                q_max.append(hi[joint.idx_q])
            v = vel[joint.idx_v]
            # URDF parsers store "no limit" as 0 or a huge number; both mean unknown.
            v_max.append(v if np.isfinite(v) and 0 < v < 1e10 else np.inf)
        q_min_a = np.array(q_min, dtype=float)
        q_max_a = np.array(q_max, dtype=float)
        q_min_a[q_min_a < -1e10] = -np.inf
        q_max_a[q_max_a > 1e10] = np.inf
        frame = ee_frame if ee_frame is not None else _default_ee_frame(model)
        if not model.existFrame(frame):
            raise URDFError(source, f"no frame named {frame!r} for the end effector")
        return cls(
            name=name,
            model=model,
            joint_names=tuple(model.names[j] for j in range(1, model.njoints)),
            joint_kinds=kinds,
            joint_axes=axes,
            q_min=q_min_a,
            q_max=q_max_a,
            v_max=np.array(v_max, dtype=float),
            ee_frame=frame,
            source=source,
            description=description,
            _idx_q=tuple(idx_q),
            locked=tuple((str(n), float(v)) for n, v in locked),
        )

    @property
    def n(self) -> int:
        """Number of coordinates (one per joint)."""
        return len(self.joint_kinds)

    @property
    def continuous(self) -> np.ndarray:
        """Boolean mask of the continuous joints."""
        return np.array([k == "continuous" for k in self.joint_kinds])

    def to_pinocchio_q(self, theta: Sequence[float] | np.ndarray) -> np.ndarray:
        """Pinocchio configuration(s) of joint coordinates ``theta``.

        Parameters
        ----------
        theta
            Shape ``(n,)`` or ``(N, n)``.

        Returns
        -------
        np.ndarray
            Shape ``(model.nq,)`` or ``(N, model.nq)``; continuous joints become
            ``(cos, sin)``.

        Examples
        --------
        >>> from vimcert.robot import load_robot
        >>> load_robot("planar2").to_pinocchio_q([0.1, 0.2]).shape
        (2,)
        """
        th = np.asarray(theta, dtype=float)
        single = th.ndim == 1
        th2 = np.atleast_2d(th)
        if th2.shape[-1] != self.n:
            raise ValueError(f"expected {self.n} joint coordinates, got {th2.shape[-1]}")
        out = np.empty((th2.shape[0], self.model.nq))
        for i, (kind, iq) in enumerate(zip(self.joint_kinds, self._idx_q, strict=True)):
            if kind == "continuous":
                out[:, iq] = np.cos(th2[:, i])
                out[:, iq + 1] = np.sin(th2[:, i])
            else:
                out[:, iq] = th2[:, i]
        return out[0] if single else out

    def from_pinocchio_q(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """Joint coordinates of Pinocchio configuration(s) ``q`` (inverse of
        :meth:`to_pinocchio_q`; continuous angles come back in ``(-pi, pi]``)."""
        qa = np.asarray(q, dtype=float)
        single = qa.ndim == 1
        q2 = np.atleast_2d(qa)
        out = np.empty((q2.shape[0], self.n))
        for i, (kind, iq) in enumerate(zip(self.joint_kinds, self._idx_q, strict=True)):
            if kind == "continuous":
                out[:, i] = np.arctan2(q2[:, iq + 1], q2[:, iq])
            else:
                out[:, i] = q2[:, iq]
        return out[0] if single else out

    def to_pinocchio_v(self, v: Sequence[float] | np.ndarray) -> np.ndarray:
        """Pinocchio velocity of joint velocities ``v`` (the identity for these joints)."""
        return np.array(v, dtype=float)

    def from_pinocchio_v(self, v: Sequence[float] | np.ndarray) -> np.ndarray:
        """Joint velocities of a Pinocchio velocity (the identity for these joints)."""
        return np.array(v, dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe summary (the Pinocchio model itself is not serialised)."""
        from vimcert.io import to_jsonable

        return {
            "name": self.name,
            "source": self.source,
            "dof": self.n,
            "joint_names": list(self.joint_names),
            "joint_kinds": list(self.joint_kinds),
            "q_min": to_jsonable(self.q_min),
            "q_max": to_jsonable(self.q_max),
            "v_max": to_jsonable(self.v_max),
            "ee_frame": self.ee_frame,
            "description": self.description,
            "locked": {name: value for name, value in self.locked},
        }


def _default_ee_frame(model: pin.Model) -> str:
    """The last frame hanging off the deepest joint (a URDF's tool frame, typically)."""
    depth = [0] * model.njoints
    for j in range(1, model.njoints):
        depth[j] = depth[model.parents[j]] + 1
    deepest = max(range(1, model.njoints), key=lambda j: (depth[j], j))
    names = [f.name for f in model.frames if f.parentJoint == deepest]
    if not names:
        # A model built in code may have no frames at all; give the deepest joint one.
        model.addJointFrame(deepest)
        return str(model.names[deepest])
    return str(names[-1])
