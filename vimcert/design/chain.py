"""The certified chain a gains file records: which joints are free, which are locked where.

A design on a reduced robot (``--lock NAME=VALUE``, ``--joints NAME,...``) certifies gains
for that reduced chain only: its K0 and D have one row per free joint, and its dynamics
are those of the arm with the locked joints fixed at their values. The gains file must
therefore say which chain it is for, so ``vimcert verify`` and ``verify --simulate``
rebuild exactly that robot, and refuse a file whose record does not match the robot the
record rebuilds (a tampered or stale file).

The record (gains-file key ``selection``)::

    selection:
      robot: ur5                 # the model's name
      source: builtin:ur5        # builtin:NAME, or the URDF's file name
      joints: [joint1, ..., joint5]   # the free joints, in the gains' row order
      locked: {joint6: 0.5}      # every locked joint and its value (rad or m)

The robot is rebuilt by locking every recorded joint at its recorded value; the rebuilt
chain's name, source and free joints must equal the record.

Examples
--------
>>> from vimcert.robot import JointSelection, load_robot
>>> arm = load_robot("ur5", select=JointSelection.parse(["joint6=0.5"]))
>>> rec = ChainRecord.from_robot(arm)
>>> rec.to_dict()["locked"], len(rec.joints)
({'joint6': 0.5}, 5)
>>> rec.check(load_robot("ur5", select=rec.selection()))
>>> ChainRecord.from_dict(rec.to_dict()) == rec
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import PurePath
from typing import TYPE_CHECKING, Any

from vimcert.errors import GainsError

if TYPE_CHECKING:  # vimcert.robot imports Pinocchio; reading a gains file must not
    from vimcert.robot import JointSelection, RobotModel

__all__ = ["ChainRecord", "robot_source"]


def robot_source(robot: RobotModel) -> str:
    """The robot's source as recorded: ``builtin:NAME``, or the URDF's file name.

    A path would tie the gains file to one directory; the file name and the free joint
    list identify the chain well enough to catch a gains file used on the wrong robot.
    """
    if robot.source.startswith("builtin:"):
        return robot.source
    return PurePath(robot.source).name


@dataclass(frozen=True)
class ChainRecord:
    """A gains file's record of the certified chain (see the module docstring).

    Attributes
    ----------
    robot
        The model's name.
    source
        :func:`robot_source` of the model.
    joints
        The free joints, in the gains' row order.
    locked
        ``(joint, value)`` for every locked joint, sorted by name.
    """

    robot: str
    source: str
    joints: tuple[str, ...]
    locked: tuple[tuple[str, float], ...]

    @classmethod
    def from_robot(cls, robot: RobotModel) -> ChainRecord:
        """The record of a loaded (possibly reduced) robot."""
        return cls(
            robot=robot.name,
            source=robot_source(robot),
            joints=tuple(robot.joint_names),
            locked=tuple(sorted((str(n), float(v)) for n, v in robot.locked)),
        )

    @classmethod
    def from_dict(cls, data: Any) -> ChainRecord:
        """Validate the gains file's ``selection`` mapping.

        Raises
        ------
        GainsError
            Not a mapping of the four keys, a name that is not a string, a value that is
            not a finite number, a joint both free and locked.
        """
        keys = {"robot", "source", "joints", "locked"}
        if not isinstance(data, dict) or set(data) != keys:
            raise GainsError(f"selection: give a mapping with exactly {', '.join(sorted(keys))}")
        for key in ("robot", "source"):
            if not isinstance(data[key], str) or not data[key]:
                raise GainsError(f"selection.{key}: {data[key]!r} is not a name")
        joints = data["joints"]
        if (
            not isinstance(joints, list)
            or not joints
            or not all(isinstance(j, str) for j in joints)
        ):
            raise GainsError("selection.joints: give the list of free joint names")
        if len(set(joints)) != len(joints):
            raise GainsError("selection.joints: a joint is listed twice")
        locked = data["locked"]
        if not isinstance(locked, dict) or not locked:
            raise GainsError("selection.locked: give a mapping of joint names to values")
        pairs = []
        for name, value in locked.items():
            if not isinstance(name, str):
                raise GainsError(f"selection.locked: {name!r} is not a joint name")
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise GainsError(f"selection.locked.{name}: {value!r} is not a number")
            if not math.isfinite(float(value)):
                raise GainsError(f"selection.locked.{name}: {value} is not finite")
            if name in joints:
                raise GainsError(f"selection: joint {name!r} is both free and locked")
            pairs.append((name, float(value)))
        return cls(
            robot=data["robot"],
            source=data["source"],
            joints=tuple(joints),
            locked=tuple(sorted(pairs)),
        )

    def to_dict(self) -> dict[str, Any]:
        """The gains file's ``selection`` mapping."""
        return {
            "robot": self.robot,
            "source": self.source,
            "joints": list(self.joints),
            "locked": dict(self.locked),
        }

    def selection(self) -> JointSelection:
        """The joint selection that rebuilds the chain: every recorded joint locked."""
        from vimcert.robot import JointSelection

        return JointSelection(lock=self.locked)

    def check(self, robot: RobotModel) -> None:
        """Refuse ``robot`` unless it is the recorded chain.

        Raises
        ------
        GainsError
            One line naming the first difference.
        """
        rebuilt = ChainRecord.from_robot(robot)
        for what, mine, theirs in (
            ("robot", self.robot, rebuilt.robot),
            ("source", self.source, rebuilt.source),
            ("free joints", list(self.joints), list(rebuilt.joints)),
            ("locked joints", dict(self.locked), dict(rebuilt.locked)),
        ):
            if mine != theirs:
                raise GainsError(
                    f"selection does not match the robot: the file records {what} {mine}, "
                    f"the robot rebuilt from it has {theirs}"
                )
