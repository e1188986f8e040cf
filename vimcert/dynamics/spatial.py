"""Rigid-body algebra on CasADi SX scalars, written to keep expression graphs small.

Vectors are lists of 3 entries and matrices lists of 3 rows; each entry is either a Python
float (a constant) or an SX scalar. The helpers fold constants and skip multiplications by
0 and 1 *before* CasADi sees them, so a rotation about a frame axis or a zero translation
adds no instructions. The bounds engine evaluates these graphs on intervals, where every
avoided operation also means a tighter enclosure.

A spatial inertia is ``(m, h, I)``: mass, first moment ``h = m c`` and rotational inertia
about the frame origin, ``I = I_c - m [c]x^2``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeAlias

import casadi as ca
import numpy as np

__all__ = [
    "Inertia",
    "Mat3",
    "Num",
    "Vec3",
    "add",
    "cross",
    "dot",
    "inertia_apply",
    "inertia_from_pinocchio",
    "inertia_rotate",
    "inertia_translate",
    "mat_t_vec",
    "mat_vec",
    "mul",
    "neg",
    "rodrigues",
    "sub",
]

Num: TypeAlias = float | ca.SX
Vec3: TypeAlias = list[Num]
Mat3: TypeAlias = list[list[Num]]
Inertia: TypeAlias = tuple[Num, Vec3, Mat3]

#: Constants smaller than this are treated as exact zeros (float noise such as cos(pi/2)).
ZERO_TOL = 1e-14


def _is_const(x: Num) -> bool:
    return isinstance(x, float | int)


def clean(x: float) -> float:
    """Snap float noise to exact 0 so later products can be skipped."""
    return 0.0 if abs(x) < ZERO_TOL else float(x)


def mul(a: Num, b: Num) -> Num:
    """``a * b`` without emitting products by the constants 0, 1 or -1."""
    if _is_const(a) and _is_const(b):
        return float(a) * float(b)
    if _is_const(b):
        a, b = b, a
    if _is_const(a):
        if a == 0.0:
            return 0.0
        if a == 1.0:
            return b
        if a == -1.0:
            return -b
    return a * b


def add(a: Num, b: Num) -> Num:
    """``a + b`` without emitting additions of the constant 0."""
    if _is_const(a) and _is_const(b):
        return float(a) + float(b)
    if _is_const(a) and a == 0.0:
        return b
    if _is_const(b) and b == 0.0:
        return a
    return a + b


def neg(a: Num) -> Num:
    """``-a``."""
    return -float(a) if _is_const(a) else -a


def sub(a: Num, b: Num) -> Num:
    """``a - b`` without emitting subtractions of the constant 0."""
    if _is_const(b) and b == 0.0:
        return a
    if _is_const(a) and a == 0.0:
        return neg(b)
    if _is_const(a) and _is_const(b):
        return float(a) - float(b)
    return a - b


def dot(u: Sequence[Num], v: Sequence[Num]) -> Num:
    """Inner product, skipping zero terms."""
    out: Num = 0.0
    for a, b in zip(u, v, strict=True):
        out = add(out, mul(a, b))
    return out


def cross(u: Sequence[Num], v: Sequence[Num]) -> Vec3:
    """Cross product ``u x v``."""
    return [
        sub(mul(u[1], v[2]), mul(u[2], v[1])),
        sub(mul(u[2], v[0]), mul(u[0], v[2])),
        sub(mul(u[0], v[1]), mul(u[1], v[0])),
    ]


def mat_vec(r: Mat3, v: Sequence[Num]) -> Vec3:
    """``R v``."""
    return [dot(r[i], v) for i in range(3)]


def mat_t_vec(r: Mat3, v: Sequence[Num]) -> Vec3:
    """``R^T v``."""
    return [dot([r[0][i], r[1][i], r[2][i]], v) for i in range(3)]


def const_mat(a: np.ndarray) -> Mat3:
    """A numpy 3x3 as cleaned constants."""
    return [[clean(float(a[i, j])) for j in range(3)] for i in range(3)]


def const_vec(a: np.ndarray) -> Vec3:
    """A numpy 3-vector as cleaned constants."""
    return [clean(float(a[i])) for i in range(3)]


def is_identity(r: Mat3) -> bool:
    """Whether ``r`` is the constant identity."""
    return all(_is_const(r[i][j]) and r[i][j] == float(i == j) for i in range(3) for j in range(3))


def is_zero(v: Sequence[Num]) -> bool:
    """Whether ``v`` is the constant zero vector."""
    return all(_is_const(x) and x == 0.0 for x in v)


def rodrigues(axis: np.ndarray, c: ca.SX, s: ca.SX) -> Mat3:
    """Rotation by the angle with cosine ``c`` and sine ``s`` about the unit ``axis``.

    ``R = I + s K + (1 - c) K^2`` with constant ``K = [axis]x``, grouped as
    ``(I + K^2) - c K^2 + s K`` so each entry is at most three terms and an axis-aligned
    joint gives the familiar ``[[c, -s, 0], [s, c, 0], [0, 0, 1]]``.
    """
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    k2 = k @ k
    out: Mat3 = []
    for i in range(3):
        row: list[Num] = []
        for j in range(3):
            const = clean(float(i == j) + k2[i, j])
            entry = add(const, add(mul(clean(-k2[i, j]), c), mul(clean(k[i, j]), s)))
            row.append(entry)
        out.append(row)
    return out


def inertia_from_pinocchio(inertia: object) -> Inertia:
    """``(m, h, I_origin)`` constants of a ``pinocchio.Inertia``.

    Not snapped to zero by :data:`ZERO_TOL`: that threshold is absolute, and a link of a
    small robot (1e-9 kg, 1 mm: inertias near 1e-16 kg m^2) lost its whole rotational
    inertia to it, so the bounds were of another robot (its certified max eig H below the
    URDF's at q = 0). Only exact zeros are skipped by :func:`mul` and :func:`add`.

    Examples
    --------
    >>> import numpy as np, pinocchio as pin
    >>> m, h, i_o = inertia_from_pinocchio(pin.Inertia(1e-9, np.zeros(3), np.eye(3) * 1e-16))
    >>> i_o[2][2]
    1e-16
    """
    m = float(inertia.mass)  # type: ignore[attr-defined]
    c: np.ndarray = np.array(inertia.lever, dtype=np.float64)  # type: ignore[attr-defined]
    i_c: np.ndarray = np.array(inertia.inertia, dtype=np.float64)  # type: ignore[attr-defined]
    i_o = i_c + m * (float(c @ c) * np.eye(3) - np.outer(c, c))
    h = m * c
    return m, [float(x) for x in h], [[float(i_o[i, j]) for j in range(3)] for i in range(3)]


def _sym(upper: dict[tuple[int, int], Num]) -> Mat3:
    return [[upper[(min(i, j), max(i, j))] for j in range(3)] for i in range(3)]


def inertia_rotate(r: Mat3, y: Inertia) -> Inertia:
    """Express an inertia in a frame rotated by ``r`` (child to parent): ``R I R^T``."""
    if is_identity(r):
        return y
    m, h, i_o = y
    # T = I R^T, then only the upper triangle of R T: the result is symmetric.
    t = [[dot(i_o[a], r[b]) for b in range(3)] for a in range(3)]
    upper = {(a, b): dot(r[a], [t[0][b], t[1][b], t[2][b]]) for a in range(3) for b in range(a, 3)}
    return m, mat_vec(r, h), _sym(upper)


def inertia_translate(p: Sequence[Num], y: Inertia) -> Inertia:
    """Move an inertia's reference point: the frame origin shifts by ``-p`` (child at ``p``).

    ``h' = h + m p`` and ``I' = I - (p h^T + h p^T) + 2 (h.p) 1 - m (p p^T - |p|^2 1)``.
    """
    if is_zero(p):
        return y
    m, h, i_o = y
    hp = dot(h, p)
    pp = dot(p, p)
    upper: dict[tuple[int, int], Num] = {}
    for a in range(3):
        for b in range(a, 3):
            v = sub(i_o[a][b], add(mul(p[a], h[b]), mul(h[a], p[b])))
            v = sub(v, mul(m, mul(p[a], p[b])))
            if a == b:
                v = add(v, add(mul(2.0, hp), mul(m, pp)))
            upper[(a, b)] = v
    return m, [add(h[k], mul(m, p[k])) for k in range(3)], _sym(upper)


def inertia_apply(r: Mat3, p: Sequence[Num], y: Inertia) -> Inertia:
    """Transport an inertia through the rigid map ``x -> R x + p`` (child to parent)."""
    return inertia_translate(p, inertia_rotate(r, y))


def inertia_add(a: Inertia, b: Inertia) -> Inertia:
    """Sum of two inertias in the same frame."""
    return (
        add(a[0], b[0]),
        [add(a[1][k], b[1][k]) for k in range(3)],
        [[add(a[2][i][j], b[2][i][j]) for j in range(3)] for i in range(3)],
    )


def force_apply(r: Mat3, p: Sequence[Num], f: Vec3, n: Vec3) -> tuple[Vec3, Vec3]:
    """Transport a wrench (force ``f``, moment ``n`` about the origin) through ``x -> R x + p``."""
    if not is_identity(r):
        f, n = mat_vec(r, f), mat_vec(r, n)
    if not is_zero(p):
        pf = cross(p, f)
        n = [add(n[k], pf[k]) for k in range(3)]
    return f, n
