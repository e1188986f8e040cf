"""Random URDF robots for the red-team tests: the adversary's generator.

Unlike :mod:`tests.random_trees` (Pinocchio models of revolute joints), these are URDF
*texts*, so they go through vimcert's whole input path (``--urdf``). A seed fixes the robot.
They mix revolute, continuous and prismatic joints with unnormalised, unaligned axes, fixed
joints in between, origin offsets and rotations, tiny to large (physical) masses and
inertias, links with the COM at the joint, narrow, wide, asymmetric and one-sided limits,
and branch into trees.

The oracle :func:`mass_matrix_and_derivatives` is Pinocchio's RNEA and its analytic
derivatives, not vimcert's CasADi port: ``H e_j = rnea(q, 0, e_j)`` (gravity off) and
``dH/dq_i e_j = d rnea(q, 0, e_j) / dq_i`` (``computeRNEADerivatives``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["RandomUrdf", "mass_matrix_and_derivatives", "pin_q", "random_urdf"]


@dataclass(frozen=True)
class RandomUrdf:
    """A generated URDF: its text, its movable joints' names and kinds, and their limits."""

    text: str
    joints: tuple[str, ...]
    kinds: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]


def _fmt(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in values)


def _inertial(rng: np.random.Generator, scale: float, zero_com: bool) -> str:
    """A physical inertial block: triangle-inequality principal moments, rotated."""
    mass = scale * float(rng.uniform(0.2, 3.0))
    # principal moments a, b, c with a + b >= c etc.: from three positive "second moments"
    s = rng.uniform(0.01, 1.0, size=3) * scale * float(rng.choice([1e-4, 1e-2, 1.0, 10.0]))
    moments = np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    com = np.zeros(3) if zero_com else rng.normal(size=3) * 0.2
    rpy = rng.uniform(-np.pi, np.pi, size=3)
    return (
        f'<inertial><origin xyz="{_fmt(com)}" rpy="{_fmt(rpy)}"/><mass value="{mass!r}"/>'
        f'<inertia ixx="{float(moments[0])!r}" ixy="0" ixz="0" iyy="{float(moments[1])!r}" iyz="0" '
        f'izz="{float(moments[2])!r}"/></inertial>'
    )


def _limits(rng: np.random.Generator, kind: str) -> tuple[float, float]:
    style = int(rng.integers(5))
    if kind == "prismatic":
        lo, hi = [(-0.5, 0.5), (0.0, 0.3), (-0.01, 0.02), (-1.5, 0.2), (0.1, 0.4)][style]
    else:
        lo, hi = [(-3.1, 3.1), (0.0, 1.2), (-0.05, 0.03), (-2.9, -0.4), (0.3, 2.5)][style]
    return lo, hi


def random_urdf(
    seed: int,
    n: int,
    *,
    kinds: tuple[str, ...] = ("revolute", "continuous", "prismatic"),
    p_branch: float = 0.3,
    p_fixed: float = 0.3,
    scale_range: tuple[float, float] = (1e-3, 1e2),
) -> RandomUrdf:
    """A random fixed-base URDF with ``n`` movable joints (and some fixed ones between)."""
    rng = np.random.default_rng(seed)
    links = ['<link name="base"/>']
    joints_xml: list[str] = []
    names: list[str] = []
    kinds_out: list[str] = []
    lower: list[float] = []
    upper: list[float] = []
    parents = ["base"]
    counter = 0

    def new_link(zero_com: bool) -> str:
        nonlocal counter
        counter += 1
        name = f"l{counter}"
        scale = float(np.exp(rng.uniform(np.log(scale_range[0]), np.log(scale_range[1]))))
        links.append(f'<link name="{name}">{_inertial(rng, scale, zero_com)}</link>')
        return name

    def origin() -> str:
        xyz = rng.normal(size=3) * float(rng.choice([0.0, 0.1, 0.5]))
        rpy = rng.uniform(-np.pi, np.pi, size=3) * float(rng.choice([0.0, 1.0]))
        return f'<origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/>'

    for k in range(n):
        parent = (
            parents[-1] if rng.uniform() > p_branch else parents[int(rng.integers(len(parents)))]
        )
        if rng.uniform() < p_fixed:
            mid = new_link(bool(rng.uniform() < 0.3))
            joints_xml.append(
                f'<joint name="f{k}" type="fixed"><parent link="{parent}"/>'
                f'<child link="{mid}"/>{origin()}</joint>'
            )
            parent = mid
        kind = kinds[int(rng.integers(len(kinds)))]
        child = new_link(bool(rng.uniform() < 0.3))
        axis = rng.normal(size=3) * float(rng.choice([0.3, 1.0, 7.0]))
        if rng.uniform() < 0.3:
            axis = np.eye(3)[int(rng.integers(3))] * float(rng.choice([1.0, -1.0, 2.5]))
        lo, hi = _limits(rng, kind)
        lim = (
            ""
            if kind == "continuous"
            else f'<limit lower="{lo!r}" upper="{hi!r}" effort="10" velocity="2"/>'
        )
        name = f"j{k}"
        joints_xml.append(
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/>{origin()}<axis xyz="{_fmt(axis)}"/>{lim}</joint>'
        )
        names.append(name)
        kinds_out.append(kind)
        lower.append(lo if kind != "continuous" else -np.pi)
        upper.append(hi if kind != "continuous" else np.pi)
        parents.append(child)
    text = '<robot name="rand">' + "".join(links) + "".join(joints_xml) + "</robot>"
    return RandomUrdf(text, tuple(names), tuple(kinds_out), tuple(lower), tuple(upper))


def pin_q(model: pin.Model, names: tuple[str, ...], q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration vector for joint values ``q`` (ordered as ``names``)."""
    qp = pin.neutral(model)
    for name, value in zip(names, q, strict=True):
        joint = model.joints[model.getJointId(name)]
        if joint.nq == 2:  # continuous: (cos, sin)
            qp[joint.idx_q : joint.idx_q + 2] = [np.cos(value), np.sin(value)]
        else:
            qp[joint.idx_q] = value
    return qp


def mass_matrix_and_derivatives(
    model: pin.Model, names: tuple[str, ...], q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``H(q)`` and ``dH/dq_i(q)`` (shape ``(n, n, n)``, first index i) in ``names`` order."""
    model = pin.Model(model)
    model.gravity.setZero()
    data = model.createData()
    qp = pin_q(model, names, q)
    cols = [model.joints[model.getJointId(nm)].idx_v for nm in names]
    nv = model.nv
    zero = np.zeros(nv)
    h = np.zeros((len(names), len(names)))
    dh = np.zeros((len(names), len(names), len(names)))
    for j, cj in enumerate(cols):
        a = np.zeros(nv)
        a[cj] = 1.0
        tau = pin.rnea(model, data, qp, zero, a)
        dtau_dq, _, _ = pin.computeRNEADerivatives(model, data, qp, zero, a)
        h[:, j] = tau[cols]
        for i, ci in enumerate(cols):
            dh[i, :, j] = dtau_dq[cols, ci]
    return h, dh
