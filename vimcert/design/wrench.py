"""A wrench bound at a named frame, as a certified joint-torque disturbance bound.

A wrench ``w = (f, m)`` (force [N], moment [N m], world axes, applied at the origin of a
frame of the robot) acts on the joints as ``d = J(q)^T w = J_v(q)^T f + J_w(q)^T m``
(:mod:`vimcert.dynamics.jacobian`). With the force and the moment bounded separately in
the Euclidean norm, ``|f| <= F`` and ``|m| <= TAU``, the triangle inequality gives

    ``|d|_2 <= ||J_v(q)^T||_2 F + ||J_w(q)^T||_2 TAU``
    ``      <= sqrt(max_q lambda_max(J_v J_v^T)) F + sqrt(max_q lambda_max(J_w J_w^T)) TAU``

for every ``q`` in the joint box. The two maxima are certified upper bounds over the box
(:func:`vimcert.bounds.lambda_min.certified_lambda_min` of ``-J J^T``, 3 x 3), the square roots and
the sum rounded upwards, so the joint-torque bound is rigorous. ``J_w``'s columns are unit
joint axes (or 0), so ``||J_w^T||_2 <= ||J_w||_F = sqrt(k)`` for the k rotating joints on
the frame's path, exactly; the smaller of the two bounds is used. The result is what a
design to ``--wrench-max F,TAU --frame NAME`` requires as ``|d|``. ``||J_v^T||_2`` is in m (per
rad; dimensionless for a prismatic joint), ``||J_w^T||_2`` is dimensionless.

The work is counted: each maximum gets :data:`JACOBIAN_BOXES` boxes (the bound is still
certified, only looser, when they run out); wall-clock time is only a guard.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from vimcert.bounds.lambda_min import certified_lambda_min
from vimcert.errors import CheckFailed, GainsError, InputError
from vimcert.inputs.numeric import parse_real
from vimcert.io import to_jsonable

__all__ = [
    "JACOBIAN_BOXES",
    "WrenchBound",
    "parse_wrench",
    "restated_wrench",
    "wrench_torque_bound",
]

#: Work budget (boxes) of each certified Jacobian-norm maximum.
JACOBIAN_BOXES = 20_000


def _up(x: float) -> float:
    """The next float above ``x``: an upper bound of a correctly rounded result."""
    return math.nextafter(x, math.inf)


def parse_wrench(text: str) -> tuple[float, float]:
    """Parse ``--wrench-max F,TAU`` (force [N], moment [N m]).

    Examples
    --------
    >>> parse_wrench("20, 2")
    (20.0, 2.0)
    >>> parse_wrench("20")
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: --wrench-max: give F,TAU (force [N], moment [N m]), got '20'
    """
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2:
        raise InputError(f"--wrench-max: give F,TAU (force [N], moment [N m]), got {text!r}")
    values = []
    for part, what in zip(parts, ("force F [N]", "moment TAU [N m]"), strict=True):
        try:
            v = parse_real(part, what)
        except InputError as exc:
            raise InputError(f"--wrench-max: {what} {part!r} is not a number in [0, 1e8]") from exc
        if v < 0.0 or v > 1e8:
            raise InputError(f"--wrench-max: {what} {part!r} is not a number in [0, 1e8]")
        values.append(v)
    if values[0] == 0.0 and values[1] == 0.0:
        raise InputError("--wrench-max: F and TAU are both 0; give a bound > 0")
    return values[0], values[1]


@dataclass(frozen=True)
class WrenchBound:
    """A wrench bound at a frame and the joint-torque bound it implies over the box.

    Attributes
    ----------
    frame
        The frame the wrench acts at (its origin, world axes).
    force_max, moment_max
        ``|f| <= force_max`` [N], ``|m| <= moment_max`` [N m] (Euclidean norms).
    jv_norm, jw_norm
        Certified upper bounds of ``||J_v(q)^T||_2`` [m] and ``||J_w(q)^T||_2`` [1] over the
        joint box.
    jv_sampled, jw_sampled
        The largest values found at sampled configurations (the bounds' other side).
    torque_max
        Certified ``|d|_2 <= torque_max`` [N m] for every such wrench and every ``q``.
    q_min, q_max
        The joint box the bounds cover.
    boxes
        Boxes bounded for both maxima.
    """

    frame: str
    force_max: float
    moment_max: float
    jv_norm: float
    jw_norm: float
    jv_sampled: float
    jw_sampled: float
    torque_max: float
    q_min: list[float]
    q_max: list[float]
    boxes: int

    @property
    def covers(self) -> str:
        """What the bound covers, in words with units."""
        return (
            f"every wrench at frame {self.frame!r} (origin, world axes) with |f| <= "
            f"{self.force_max:g} N and |m| <= {self.moment_max:g} N m, at every q in the "
            "joint box: |J^T w| <= ||J_v^T|| F + ||J_w^T|| TAU"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form with units."""
        return to_jsonable(
            {
                "frame": self.frame,
                "force_max": self.force_max,
                "moment_max": self.moment_max,
                "jv_norm": self.jv_norm,
                "jw_norm": self.jw_norm,
                "jv_sampled": self.jv_sampled,
                "jw_sampled": self.jw_sampled,
                "torque_max": self.torque_max,
                "q_min": self.q_min,
                "q_max": self.q_max,
                "boxes": self.boxes,
                "covers": self.covers,
                "units": {
                    "force_max": "N",
                    "moment_max": "N m",
                    "jv_norm": "m (per rad; 1 for a prismatic joint)",
                    "jw_norm": "1",
                    "torque_max": "N m",
                },
            }
        )


def _norm_bound(
    block: ca.SX, q: ca.SX, lo: np.ndarray, hi: np.ndarray, *, tol: float, budget_s: float
) -> tuple[float, float, int]:
    """Certified upper bound and sampled maximum of ``||block^T||_2`` over the box, boxes."""
    gram = ca.Function("minus_JJt", [q], [-(block @ block.T)])
    res = certified_lambda_min(
        gram, lo, hi, tol=tol, budget_s=budget_s, max_boxes=JACOBIAN_BOXES, label="||J^T||"
    )
    if not res.certified or not math.isfinite(res.lower):
        raise CheckFailed("the Jacobian's norm over the joint box could not be certified")
    top = max(-res.lower, 0.0)
    return _up(math.sqrt(top)), math.sqrt(max(-res.sampled_min, 0.0)), int(res.boxes)


def wrench_torque_bound(
    robot: Any,
    q_min: Any,
    q_max: Any,
    frame: str,
    force_max: float,
    moment_max: float,
    *,
    tol: float = 1e-3,
    budget_s: float = 60.0,
) -> WrenchBound:
    """The certified joint-torque bound of a wrench bound at ``frame`` over a joint box.

    Parameters
    ----------
    robot
        A :class:`vimcert.robot.RobotModel`.
    q_min, q_max
        The joint box.
    frame
        A frame of the robot's model.
    force_max, moment_max
        ``|f| <= force_max`` [N] and ``|m| <= moment_max`` [N m].
    tol, budget_s
        Relative gap at which each maximum stops; wall-clock guard of each.

    Raises
    ------
    FrameNotFound
        ``frame`` is not a frame of the model.
    CheckFailed
        A norm bound could not be certified (a non-finite enclosure).

    Examples
    --------
    >>> from vimcert.robot import load_robot
    >>> b = wrench_torque_bound(load_robot("planar2"), [-1, -1], [1, 1], "tool0", 10.0, 1.0)
    >>> 1.118 < b.jv_norm < 1.12, b.jw_norm > 1.414, b.torque_max > 11.18 + 1.41
    (True, True, True)
    """
    from vimcert.dynamics.jacobian import frame_jacobian_expressions

    # rows in the first path joint's axes: the same norms, one coordinate fewer to enclose
    jac = frame_jacobian_expressions(robot, frame, axes="root")
    lo, hi = np.asarray(q_min, dtype=float), np.asarray(q_max, dtype=float)
    jv, jv_s, b1 = _norm_bound(jac.Jv, jac.q, lo, hi, tol=tol, budget_s=budget_s)
    jw, jw_s, b2 = _norm_bound(jac.Jw, jac.q, lo, hi, tol=tol, budget_s=budget_s)
    # unit axes up to rounding (classify_joints normalises them): 1e-12 covers it
    jw = min(jw, _up(math.sqrt(jac.rotating) * (1.0 + 1e-12)))
    torque = _up(_up(jv * force_max) + _up(jw * moment_max))
    return WrenchBound(
        frame=frame,
        force_max=force_max,
        moment_max=moment_max,
        jv_norm=jv,
        jw_norm=jw,
        jv_sampled=jv_s,
        jw_sampled=jw_s,
        torque_max=torque,
        q_min=lo.tolist(),
        q_max=hi.tolist(),
        boxes=b1 + b2,
    )


def restated_wrench(stated: Any, ctx: Any, *, tol: float, budget_s: float) -> WrenchBound | None:
    """A gains file's ``wrench`` block proved again over ``ctx``'s joint box (None: no block).

    Nothing the block says is trusted but the frame and the two limits, read with the same
    ranges as ``--wrench-max``; a malformed block is a :class:`GainsError` naming the key.
    """
    if stated is None:
        return None
    if not isinstance(stated, dict) or not isinstance(stated.get("frame"), str):
        raise GainsError("wrench: give a mapping with frame, force_max and moment_max")
    values = []
    for key in ("force_max", "moment_max"):
        value = stated.get(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise GainsError(f"wrench.{key}: {value!r} is not a number")
        values.append(float(value))
    try:
        force, moment = parse_wrench(f"{values[0]!r},{values[1]!r}")
    except InputError as exc:
        raise GainsError(f"wrench: {exc.message.split(': ', 1)[-1]}") from exc
    return wrench_torque_bound(
        ctx.robot,
        ctx.ws.q_min,
        ctx.ws.q_max,
        stated["frame"],
        force,
        moment,
        tol=tol,
        budget_s=budget_s,
    )
