"""A proof that the mass matrix is positive definite at every configuration.

Every Lyapunov certificate of vimcert uses ``V >= 1/2 qdot^T H(q) qdot`` as a positive
definite term, so ``H(q) > 0`` over the box is a premise of each "certified". For a tree of
rigid bodies it follows from the model's constants alone:

    ``qdot^T H(q) qdot = 2 T``, the kinetic energy ``T = sum_b 1/2 v_b^T I_b v_b``. Given
    ``qdot != 0``, pick a joint ``j`` with ``qdot_j != 0`` none of whose ancestors moves.
    Its parent body is at rest, so its own body moves with the spatial velocity
    ``v_j = S_j qdot_j`` and ``2 T >= qdot_j^2 S_j^T I_j S_j``, since no body's kinetic
    energy is negative when every body's spatial inertia is positive semidefinite (mass
    ``m >= 0``, rotational inertia ``I_C`` about the centre of mass PSD). Hence
    ``H(q) > 0`` at every ``q`` whenever that holds and ``s_j = S_j^T I_j S_j > 0`` for
    every joint ``j``.

Both premises are checked. The first is not implied by the URDF check: it admits principal
moments that miss the triangle inequalities by a relative ``1e-6`` (inertias rounded to a
few digits), so a slightly negative moment reaches the model, and a body spinning about
that axis has negative kinetic energy (two joints about x and z, the second body with
``I_C = diag(-4e-7, 0.5, 0.5)`` turned by 0.3 rad, the first with ``1e-7`` about x: every
``s_j > 0``, yet ``H`` is indefinite near ``q_2 = -0.3``, where no load-time sample falls).

``s_j`` is ``a^T I_O a`` for a revolute joint (the body's moment of inertia about the joint
axis ``a``: ``I_O = I_C + m (|c|^2 1 - c c^T)``) and ``m |a|^2`` for a prismatic one. It is
computed here in exact rational arithmetic from the very floats the dynamics are built
from (Pinocchio's ``model.inertias`` and the cleaned joint axes of
:mod:`vimcert.dynamics.crba`), so the proof is about the model vimcert bounds. It fails
only where a joint's own body is a point mass on its axis (or has no mass): then
``H > 0`` can still hold through the bodies further out, but only the sampled check at load
(:func:`vimcert.robot.selection.check_mass_matrix`) speaks for it, and no certificate
relying on it is reported certified.

Examples
--------
>>> from vimcert.robot import load_robot
>>> proof = mass_matrix_positivity(load_robot("planar2"))
>>> proof.proved, proof.weakest_joint
(True, 'joint1')
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from vimcert.dynamics.spatial import clean
from vimcert.robot.model import RobotModel

__all__ = ["MassMatrixPositivity", "mass_matrix_positivity"]


@dataclass(frozen=True)
class MassMatrixPositivity:
    """Whether ``H(q) > 0`` at every ``q`` is proved, and by how much each joint carries it.

    Attributes
    ----------
    proved
        True when every joint's own body has ``s_j > 0`` (exact).
    weakest_joint
        The joint with the smallest ``s_j``.
    weakest_inertia
        That ``s_j`` rounded to a float: kg m^2 for a revolute joint, kg for a prismatic one.
    statement
        What was shown, in words.
    """

    proved: bool
    weakest_joint: str
    weakest_inertia: float
    statement: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe form."""
        return {
            "positive_definite": "proved" if self.proved else "sampled",
            "weakest_joint": self.weakest_joint,
            "weakest_inertia": self.weakest_inertia,
            "statement": self.statement,
        }


def _exact(x: float) -> Fraction:
    return Fraction(float(x))


def _inertia_along(robot: RobotModel, j: int) -> Fraction:
    """``s_j = S_j^T I_j S_j`` of coordinate ``j`` (0-based), exactly."""
    inertia = robot.model.inertias[j + 1]
    m = _exact(inertia.mass)
    c = [_exact(x) for x in np.asarray(inertia.lever, dtype=float)]
    i_c = np.asarray(inertia.inertia, dtype=float)
    a = [_exact(clean(float(x))) for x in robot.joint_axes[j]]
    a2 = sum(x * x for x in a)
    if robot.joint_kinds[j] == "prismatic":
        return m * a2
    c2 = sum(x * x for x in c)
    ca = sum(x * y for x, y in zip(c, a, strict=True))
    a_ic_a = sum(a[r] * _exact(i_c[r, s]) * a[s] for r in range(3) for s in range(3))
    return a_ic_a + m * (c2 * a2 - ca * ca)


def _psd3(m: list[list[Fraction]]) -> bool:
    """Whether a symmetric 3x3 matrix is positive semidefinite: every principal minor >= 0."""
    minors = [m[i][i] for i in range(3)]
    minors += [m[i][i] * m[k][k] - m[i][k] * m[k][i] for i in range(3) for k in range(i + 1, 3)]
    det = (
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    )
    return all(x >= 0 for x in minors) and det >= 0


def _indefinite_body(robot: RobotModel) -> int | None:
    """The first coordinate whose body has ``m < 0`` or ``I_C`` not PSD, exactly (else None)."""
    for j in range(robot.n):
        inertia = robot.model.inertias[j + 1]
        i_c = np.asarray(inertia.inertia, dtype=float)
        tensor = [[_exact(i_c[r, s]) for s in range(3)] for r in range(3)]
        symmetric = all(tensor[r][s] == tensor[s][r] for r in range(3) for s in range(3))
        if _exact(inertia.mass) < 0 or not symmetric or not _psd3(tensor):
            return j
    return None


def mass_matrix_positivity(robot: RobotModel) -> MassMatrixPositivity:
    """Prove ``H(q) > 0`` for every ``q`` from the model's constants, or say why not.

    Parameters
    ----------
    robot
        The model (a reduced chain too: locked bodies are already merged into the inertia
        of the joint that carries them).

    Returns
    -------
    MassMatrixPositivity
        The exact check's outcome.
    """
    if robot.model.njoints - 1 != robot.n:  # one body per coordinate is what the proof uses
        raise ValueError(
            f"{robot.name}: {robot.model.njoints - 1} joints for {robot.n} coordinates"
        )
    values = [_inertia_along(robot, j) for j in range(robot.n)]
    k = min(range(robot.n), key=lambda j: values[j])
    name, weakest = robot.joint_names[k], values[k]
    unit = "kg" if robot.joint_kinds[k] == "prismatic" else "kg m^2"
    bad = _indefinite_body(robot)
    if bad is not None:
        statement = (
            f"H(q) > 0 is not proved: the body moved by joint {robot.joint_names[bad]!r} has "
            "a negative mass or a rotational inertia that is not positive semidefinite "
            "(negative kinetic energy); it was only sampled"
        )
        return MassMatrixPositivity(False, robot.joint_names[bad], float(values[bad]), statement)
    if weakest > 0:
        statement = (
            "H(q) is positive definite at every q: each joint's own body has positive "
            f"inertia along the joint's motion (smallest {float(weakest):.4g} {unit}, at "
            f"{name!r}; exact rational check)"
        )
    else:
        statement = (
            f"H(q) > 0 is not proved: joint {name!r} moves a body with no inertia along its "
            "own motion (a point mass on its axis, or no mass); it was only sampled"
        )
    return MassMatrixPositivity(weakest > 0, name, float(weakest), statement)
