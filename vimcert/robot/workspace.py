"""The workspace: a joint box and a joint speed bound, validated."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from vimcert.errors import WorkspaceError
from vimcert.robot.model import RobotModel

__all__ = ["Workspace"]

VectorLike = float | Sequence[float] | np.ndarray


def _vector(value: VectorLike, n: int, name: str, names: Sequence[str]) -> np.ndarray:
    """Broadcast a scalar or check a length-n list; reject NaN."""
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    elif arr.size != n:
        raise WorkspaceError(
            f"{name}: got {arr.size} values, expected 1 or {n} (joints: {', '.join(names)})"
        )
    for i, v in enumerate(arr):
        if math.isnan(v):
            raise WorkspaceError(f"{name}: value for joint {names[i]!r} is NaN")
    return arr


@dataclass(frozen=True, eq=False)
class Workspace:
    """A joint box ``q_min <= q <= q_max`` and a speed box ``|qdot_i| <= v_max_i``.

    Attributes
    ----------
    q_min, q_max
        Joint box corners, length n, finite, ``q_min <= q_max``.
    v_max
        Joint speed bounds, length n, finite and > 0.
    joint_names
        The robot's joint names, for messages and output.
    """

    q_min: np.ndarray
    q_max: np.ndarray
    v_max: np.ndarray
    joint_names: tuple[str, ...]

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q_min.size)

    @classmethod
    def from_robot(
        cls,
        robot: RobotModel,
        q_min: VectorLike | None = None,
        q_max: VectorLike | None = None,
        vmax: VectorLike | None = None,
    ) -> Workspace:
        """The robot's default workspace with optional overrides, validated.

        Parameters
        ----------
        robot
            The robot; its limits are the defaults.
        q_min, q_max
            Overrides: a scalar (every joint) or one value per joint.
        vmax
            Speed bound: a scalar or one value per joint; by default the robot's velocity
            limits.

        Raises
        ------
        WorkspaceError
            Wrong length, NaN or infinite values, ``q_min > q_max``, ``vmax <= 0``, or a
            default limit the robot does not give.
        NonPhysicalModel
            H is singular at a sampled configuration of a box given here (see
            :func:`vimcert.robot.selection.check_mass_matrix`).

        Examples
        --------
        >>> from vimcert.robot import Workspace, load_robot
        >>> ws = Workspace.from_robot(load_robot("planar2"), q_min=-1, vmax=[1, 2])
        >>> ws.q_min.tolist(), ws.v_max.tolist()
        ([-1.0, -1.0], [1.0, 2.0])
        """
        n, names = robot.n, robot.joint_names
        lo = robot.q_min.copy() if q_min is None else _vector(q_min, n, "q_min", names)
        hi = robot.q_max.copy() if q_max is None else _vector(q_max, n, "q_max", names)
        v = robot.v_max.copy() if vmax is None else _vector(vmax, n, "vmax", names)
        for label, arr, given in (("q_min", lo, q_min), ("q_max", hi, q_max), ("vmax", v, vmax)):
            bad = [names[i] for i in range(n) if not np.isfinite(arr[i])]
            if bad:
                if given is None:
                    flag = "--vmax" if label == "vmax" else f"--{label.replace('_', '-')}"
                    raise WorkspaceError(
                        f"{label}: {robot.name} gives no finite limit for joint(s) "
                        f"{', '.join(bad)}; pass {flag}"
                    )
                raise WorkspaceError(f"{label}: value for joint {bad[0]!r} is not finite")
        for i in range(n):
            if lo[i] > hi[i]:
                raise WorkspaceError(f"joint {names[i]!r}: q_min {lo[i]:g} > q_max {hi[i]:g}")
            if v[i] <= 0:
                raise WorkspaceError(f"vmax: value for joint {names[i]!r} is {v[i]:g}, must be > 0")
        if q_min is not None or q_max is not None:
            # the load checked H on the model's own limits; a box given here may reach a
            # configuration where H is singular (a stretched point-mass arm), which every
            # certificate's Lyapunov function excludes
            from vimcert.robot.selection import check_mass_matrix

            check_mass_matrix(robot.model, lo, hi, robot.source)
        return cls(q_min=lo, q_max=hi, v_max=v, joint_names=tuple(names))

    def contains(self, q: Sequence[float] | np.ndarray) -> bool:
        """Whether configuration ``q`` lies in the joint box."""
        qa = np.asarray(q, dtype=float)
        return bool(np.all(qa >= self.q_min) and np.all(qa <= self.q_max))

    def sample(self, count: int, rng: np.random.Generator | None = None) -> np.ndarray:
        """``count`` configurations drawn uniformly from the box, shape ``(count, n)``."""
        gen = rng if rng is not None else np.random.default_rng(0)
        return gen.uniform(self.q_min, self.q_max, size=(count, self.n))

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form: ``{"q_min": [...], "q_max": [...], "v_max": [...], ...}``."""
        return {
            "q_min": self.q_min.tolist(),
            "q_max": self.q_max.tolist(),
            "v_max": self.v_max.tolist(),
            "joint_names": list(self.joint_names),
        }
