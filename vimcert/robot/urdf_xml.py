"""Reading a URDF file safely: size cap, no DTD or entities, extension elements dropped.

A URDF is untrusted input. The file is read only when it is at most :data:`MAX_URDF_BYTES`
long, and refused when it declares a document type, because entity declarations are the
only way to make XML expand (the "billion laughs") or pull in other files; a URDF never
needs one. The remaining text is parsed with the standard library's expat parser, which
then has nothing to expand.

ROS descriptions carry elements that are not part of the kinematic model: ``<transmission>``
(whose ``<joint name=...>`` children name actuated joints, they are not joints),
``<gazebo>``, ``<ros2_control>`` and others. Only the direct ``<link>``, ``<joint>`` and
``<material>`` children of ``<robot>`` describe the robot, so :func:`read_urdf` keeps only
those and hands Pinocchio exactly the tree vimcert validated.

Examples
--------
>>> from vimcert.robot.urdf_xml import parse_urdf_text
>>> doc = parse_urdf_text(
...     '<robot name="r"><link name="a"/><transmission name="t">'
...     '<joint name="j"/></transmission></robot>', "example"
... )
>>> doc.name, doc.ignored, [ln.get("name") for ln in doc.root.findall("link")]
('r', ('transmission',), ['a'])
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from xml.parsers import expat

from vimcert.errors import URDFError

__all__ = [
    "MAX_URDF_BYTES",
    "MAX_URDF_DEPTH",
    "MAX_URDF_PARTS",
    "MODEL_ELEMENTS",
    "URDFDocument",
    "parse_urdf_text",
    "read_urdf",
]

#: Largest URDF file vimcert reads (16 MiB; the largest example-robot-data URDF is ~0.3 MB).
MAX_URDF_BYTES = 16 * 1024 * 1024
#: Deepest element nesting (a URDF needs 5: robot/link/visual/geometry/mesh); the standard
#: library serialises recursively, so 200 000 nested elements would overflow its stack.
MAX_URDF_DEPTH = 64
#: Most ``<link>`` (and, separately, ``<joint>``) elements: Pinocchio's build time grows
#: faster than linearly (0.6 s for 4000 fixed frames, minutes for 50 000); a humanoid with
#: hands has about 100.
MAX_URDF_PARTS = 4096

#: Direct children of ``<robot>`` that describe the model; every other element is dropped.
MODEL_ELEMENTS = frozenset({"link", "joint", "material"})


@dataclass(frozen=True)
class URDFDocument:
    """A parsed, cleaned URDF.

    Attributes
    ----------
    root
        The ``<robot>`` element with only :data:`MODEL_ELEMENTS` children left.
    text
        ``root`` serialised: what Pinocchio parses.
    name
        The robot's name attribute (empty when absent).
    ignored
        Tags of the dropped top-level elements, sorted and without repeats.
    """

    root: ET.Element
    text: str
    name: str
    ignored: tuple[str, ...]


class _DoctypeFound(Exception):
    pass


def _refuse_doctype(*_args: object) -> None:
    raise _DoctypeFound


class _TooBig(Exception):
    pass


def _reject_dtd(text: str, source: str) -> None:
    """Scan ``text`` with expat, stopping at any DOCTYPE or entity declaration, at nesting
    deeper than :data:`MAX_URDF_DEPTH` and at more than :data:`MAX_URDF_PARTS` links or
    joints."""
    scanner = expat.ParserCreate()
    scanner.StartDoctypeDeclHandler = _refuse_doctype
    scanner.EntityDeclHandler = _refuse_doctype
    depth = [0]
    parts = {"link": 0, "joint": 0}

    def start(tag: str, _attrs: object) -> None:
        depth[0] += 1
        if depth[0] > MAX_URDF_DEPTH:
            raise _TooBig(f"elements nested deeper than {MAX_URDF_DEPTH} levels")
        if depth[0] == 2 and tag in parts:
            parts[tag] += 1
            if parts[tag] > MAX_URDF_PARTS:
                raise _TooBig(f"more than {MAX_URDF_PARTS} <{tag}> elements")

    def end(_tag: str) -> None:
        depth[0] -= 1

    scanner.StartElementHandler = start
    scanner.EndElementHandler = end
    try:
        scanner.Parse(text, True)
    except _DoctypeFound as exc:
        raise URDFError(
            source, "declares a DOCTYPE (entities and DTDs are refused in URDF files)"
        ) from exc
    except _TooBig as exc:
        raise URDFError(source, f"{exc}; refusing to parse it") from exc
    except expat.ExpatError as exc:
        raise URDFError(
            source, f"not well-formed XML ({expat.ErrorString(exc.code)}, line {exc.lineno})"
        ) from exc


def parse_urdf_text(text: str, source: str) -> URDFDocument:
    """Parse URDF text: refuse DTDs and a wrong root, drop non-model elements.

    Parameters
    ----------
    text
        The file's content.
    source
        Where it came from, for messages.

    Raises
    ------
    URDFError
        Malformed XML, a DOCTYPE, or a root other than ``<robot>``.
    """
    _reject_dtd(text, source)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:  # pragma: no cover - expat accepted it above
        raise URDFError(source, f"not well-formed XML ({exc})") from exc
    if root.tag != "robot":
        raise URDFError(source, f"root element is <{root.tag}>, expected <robot>")
    ignored = sorted({child.tag for child in root if child.tag not in MODEL_ELEMENTS})
    for child in [c for c in root if c.tag not in MODEL_ELEMENTS]:
        root.remove(child)
    return URDFDocument(
        root=root,
        text=ET.tostring(root, encoding="unicode"),
        name=root.get("name", "") or "",
        ignored=tuple(str(t) for t in ignored),
    )


def read_urdf(path: Path) -> URDFDocument:
    """Read and parse the URDF file ``path`` (see :func:`parse_urdf_text`).

    Raises
    ------
    URDFError
        Missing, not a regular file, larger than :data:`MAX_URDF_BYTES`, unreadable, not
        UTF-8, or rejected by :func:`parse_urdf_text`.
    """
    source = str(path)
    if not path.exists():
        raise URDFError(source, "no such file")
    if not path.is_file():
        raise URDFError(source, "not a regular file")
    try:
        with path.open("rb") as handle:
            data = handle.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise URDFError(source, f"cannot read ({exc.strerror or exc})") from exc
    if len(data) > MAX_URDF_BYTES:
        raise URDFError(
            source, f"larger than {MAX_URDF_BYTES // (1024 * 1024)} MiB; refusing to parse it"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise URDFError(source, f"not UTF-8 text (byte {exc.start})") from exc
    return parse_urdf_text(text, source)
