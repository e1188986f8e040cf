"""Refusing non-physical URDF models, element by element, before Pinocchio sees them.

Pinocchio's parser accepts a negative or NaN mass, an indefinite inertia and a zero joint
axis, and keeps them; every bound computed from such a model would be meaningless. The rules
checked here, each failure one :class:`~vimcert.errors.NonPhysicalModel` naming the element:

- Every number vimcert reads (origins, axes, masses, inertias, limits) is a finite number
  spelled as :func:`~vimcert.inputs.numeric.parse_real` accepts, of magnitude at most
  :data:`MAX_URDF_MAGNITUDE`, with the right count of components; an ``<inertia>`` has all
  six entries.
- A joint axis is not the zero vector; a revolute or prismatic joint has ``lower <= upper``
  and non-negative velocity and effort limits.
- A mass is ``>= 0``. A link with mass has an inertia that is the second moment of a
  non-negative mass density: its principal moments satisfy the triangle inequalities
  ``I1 + I2 >= I3`` (and permutations), which also makes them non-negative. Degenerate
  bodies that meet them with equality (point masses, thin rods, plates) are accepted: they
  are limits of real bodies, and the textbook arms are built from them.
- A link moved directly by a movable joint (its ``child``, unless the joint is locked) must
  have ``<inertial>`` data with a mass > 0. A link without inertial data, or with zero mass,
  is accepted only where it is a pure frame: the base, or a link attached by a fixed joint
  (a tool frame, a flange, a sensor frame). Pinocchio merges such a link into the body it is
  fixed to, so it adds nothing and removes nothing. On a moved link the same omission is
  an authoring error, since the URDF would then claim a joint that moves no mass of its own;
  vimcert refuses it rather than guess.

Whether the whole model still has a positive-definite mass matrix (a joint that moves only
massless frames would not) is checked numerically after the build, by
:func:`vimcert.robot.selection.check_mass_matrix`.

Examples
--------
>>> import xml.etree.ElementTree as ET
>>> from vimcert.robot.physical import check_physical
>>> root = ET.fromstring(
...     '<robot name="r"><link name="base"/><link name="arm"><inertial>'
...     '<mass value="-1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'
...     '</inertial></link>'
...     '<joint name="j" type="continuous"><parent link="base"/><child link="arm"/>'
...     '</joint></robot>'
... )
>>> try:
...     check_physical(root, "r.urdf")
... except Exception as exc:
...     print(exc)
r.urdf: link 'arm': mass -1 is negative
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Collection

import numpy as np

from vimcert.errors import InputError, NonPhysicalModel
from vimcert.inputs.numeric import MAX_ENTRY, parse_real

__all__ = ["MAX_URDF_MAGNITUDE", "TRIANGLE_RTOL", "check_physical", "parse_floats"]

#: Largest magnitude of any number read from a URDF (the bound of every other input file):
#: 1e300 m, kg or rad is a typo or an attack, and products of such numbers overflow.
MAX_URDF_MAGNITUDE = MAX_ENTRY

#: Relative slack of the triangle inequalities, for inertias rounded to a few digits.
TRIANGLE_RTOL = 1e-6

_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def parse_floats(
    text: str | None,
    count: int,
    source: str,
    element: str,
    what: str,
    bound: float = MAX_URDF_MAGNITUDE,
) -> list[float] | None:
    """``count`` finite floats from a whitespace-separated attribute (None when absent).

    ``bound`` is the largest magnitude accepted (joint limits take any finite number: URDFs
    write "no limit" as 1e16).

    Raises
    ------
    NonPhysicalModel
        Wrong count, not a number, NaN, inf or beyond ``bound``.
    """
    if text is None:
        return None
    parts = text.split()
    if len(parts) != count:
        raise NonPhysicalModel(
            source, element, f"{what} {text!r} has {len(parts)} values, expected {count}"
        )
    values: list[float] = []
    for part in parts:
        try:
            value = parse_real(part, what)
        except InputError as exc:
            reason = exc.message.split(": ", 1)[-1]
            raise NonPhysicalModel(source, element, f"{what} {reason}") from exc
        if abs(value) > bound:
            raise NonPhysicalModel(source, element, f"{what} {part} is beyond +-{bound:g}")
        values.append(value)
    return values


def _scalar(
    el: ET.Element | None,
    attr: str,
    source: str,
    element: str,
    what: str,
    bound: float = MAX_URDF_MAGNITUDE,
) -> float | None:
    if el is None:
        return None
    got = parse_floats(el.get(attr), 1, source, element, what, bound)
    return None if got is None else got[0]


def _check_origin(el: ET.Element, source: str, element: str) -> None:
    origin = el.find("origin")
    if origin is not None:
        parse_floats(origin.get("xyz"), 3, source, element, "origin xyz")
        parse_floats(origin.get("rpy"), 3, source, element, "origin rpy")


def _check_inertial(link: ET.Element, source: str) -> float | None:
    """Validate a link's ``<inertial>``; return its mass (None without inertial data)."""
    name = f"link {link.get('name', '?')!r}"
    inertial = link.find("inertial")
    if inertial is None:
        return None
    _check_origin(inertial, source, name)
    mass_el = inertial.find("mass")
    if mass_el is None or mass_el.get("value") is None:
        raise NonPhysicalModel(source, name, "<inertial> has no <mass value=...>")
    mass = _scalar(mass_el, "value", source, name, "mass")
    assert mass is not None
    if mass < 0:
        raise NonPhysicalModel(source, name, f"mass {mass:g} is negative")
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise NonPhysicalModel(source, name, "<inertial> has no <inertia>")
    values = {}
    for key in _INERTIA_KEYS:
        got = parse_floats(inertia_el.get(key), 1, source, name, f"inertia {key}")
        if got is None:
            raise NonPhysicalModel(source, name, f"<inertia> has no {key} (URDF needs all six)")
        values[key] = got[0]
    tensor = np.array(
        [
            [values["ixx"], values["ixy"], values["ixz"]],
            [values["ixy"], values["iyy"], values["iyz"]],
            [values["ixz"], values["iyz"], values["izz"]],
        ]
    )
    if mass == 0.0:
        if np.any(tensor != 0.0):
            raise NonPhysicalModel(source, name, "mass is 0 but the inertia is not")
        return mass
    moments = np.linalg.eigvalsh(tensor)
    slack = TRIANGLE_RTOL * max(float(np.max(np.abs(moments))), 1e-300)
    for k in range(3):
        others = float(moments.sum() - moments[k])
        if others < moments[k] - slack:
            raise NonPhysicalModel(
                source,
                name,
                "inertia violates the triangle inequality of principal moments "
                f"({', '.join(f'{m:.4g}' for m in moments)} kg m^2): no real body has it",
            )
    return mass


def _check_joint(joint: ET.Element, source: str) -> None:
    name = f"joint {joint.get('name', '?')!r}"
    kind = joint.get("type", "")
    _check_origin(joint, source, name)
    if kind in ("revolute", "continuous", "prismatic"):
        axis_el = joint.find("axis")
        axis = parse_floats(
            axis_el.get("xyz") if axis_el is not None else None, 3, source, name, "axis"
        )
        if axis is not None and not any(axis):
            raise NonPhysicalModel(source, name, "axis is the zero vector")
    limit = joint.find("limit")
    if limit is not None:
        lower = _scalar(limit, "lower", source, name, "limit lower", math.inf)
        upper = _scalar(limit, "upper", source, name, "limit upper", math.inf)
        for attr in ("velocity", "effort"):
            value = _scalar(limit, attr, source, name, f"limit {attr}", math.inf)
            if value is not None and value < 0:
                raise NonPhysicalModel(source, name, f"limit {attr} {value:g} is negative")
        bounded = kind in ("revolute", "prismatic")
        if bounded and lower is not None and upper is not None and lower > upper:
            raise NonPhysicalModel(source, name, f"limit lower {lower:g} > upper {upper:g}")
    mimic = joint.find("mimic")
    if mimic is not None:
        _scalar(mimic, "multiplier", source, name, "mimic multiplier")
        _scalar(mimic, "offset", source, name, "mimic offset")


def check_physical(root: ET.Element, source: str, locked: Collection[str] = ()) -> None:
    """Refuse a URDF model that no physical robot has (see the module docstring).

    Parameters
    ----------
    root
        The ``<robot>`` element (extension elements already dropped).
    source
        The file, for messages.
    locked
        Names of the joints that will be locked: their child links count as fixed frames.

    Raises
    ------
    NonPhysicalModel
        The first offending element, named, with what is wrong.
    """
    for joint in root.findall("joint"):
        _check_joint(joint, source)
    masses = {link.get("name", "?"): _check_inertial(link, source) for link in root.findall("link")}
    for joint in root.findall("joint"):
        kind = joint.get("type", "")
        if kind == "fixed" or joint.get("name") in locked:
            continue
        child_el = joint.find("child")
        child = child_el.get("link", "?") if child_el is not None else "?"
        if child not in masses:
            continue  # the parser reports the dangling reference
        mass = masses[child]
        jname = joint.get("name", "?")
        if mass is None:
            raise NonPhysicalModel(
                source,
                f"link {child!r}",
                f"is moved by joint {jname!r} but has no <inertial> data "
                "(only fixed frames may be massless)",
            )
        if mass == 0.0:
            raise NonPhysicalModel(
                source,
                f"link {child!r}",
                f"is moved by joint {jname!r} but has mass 0 (only fixed frames may be massless)",
            )
